"""How many threads planning may use: torch's, and the native libraries' beside it.

``torch.set_num_threads`` bounds torch's own thread pool only. A plan also runs numpy's BLAS
(OpenBLAS) and pykdtree's queries, which bring OpenMP runtimes of their own (pykdtree's wheel
bundles its libgomp), each sized to every core by default; ``threadpoolctl`` finds the
runtimes loaded in the process and bounds them. Those two get one thread whatever torch
gets: their calls in a plan are small (a (N P, S) product, a query of a few thousand
points), and torch's pool keeps spinning on its cores for a while after each of its calls,
so a second thread of theirs waits for a core instead of helping. Measured with 2 torch
threads on the 2-core EPYC, rounds interleaved, the medians of five rounds over the 20 10-part
samples of ``benchmarks/bench_planning_time.py`` (a one-off script, the dated record of
2026-12-24, session 30): one view 39 ms either way, two views 151 -> 66 ms, eight views
269 -> 211 ms a plan.
Like ``torch.set_num_threads`` the bound acts on the whole process, so two planners in one
process share the last bound set.
"""

from __future__ import annotations

import torch
from threadpoolctl import threadpool_limits

import planner.nearest  # noqa: F401  (pykdtree's OpenMP runtime is loaded before it is bounded)
from planner.plan import check_count


def limit_threads(threads: int) -> None:
    """Bound torch to ``threads`` (an integer >= 1) threads, and BLAS and every other loaded
    OpenMP runtime to one."""
    threads = check_count(threads, "threads", 1)
    threadpool_limits(limits=1)  # torch's own OpenMP runtime too, until the next line
    torch.set_num_threads(threads)
