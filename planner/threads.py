"""How many threads planning may use: torch's, and the native libraries' beside it.

``torch.set_num_threads`` bounds torch's own thread pool only. A plan also runs numpy's BLAS
(OpenBLAS) and pykdtree's queries, which bring OpenMP runtimes of their own (pykdtree's wheel
bundles its libgomp), each sized to every core by default; ``threadpoolctl`` finds the
runtimes loaded in the process and bounds them all. Like ``torch.set_num_threads`` it acts on
the whole process, so two planners in one process share the last bound set.
"""

from __future__ import annotations

import torch
from threadpoolctl import threadpool_limits

import planner.nearest  # noqa: F401  (pykdtree's OpenMP runtime is loaded before it is bounded)
from planner.plan import check_count


def limit_threads(threads: int) -> None:
    """Bound torch, BLAS and every loaded OpenMP runtime to ``threads`` (an integer >= 1)
    threads each."""
    threads = check_count(threads, "threads", 1)
    torch.set_num_threads(threads)
    threadpool_limits(limits=threads)
