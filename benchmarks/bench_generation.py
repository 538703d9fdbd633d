"""Samples generated per second on one core, for every category and scenario.

    python benchmarks/bench_generation.py [--num 20]

Runs in one process (one core); prints a markdown table of samples/s and the median ms.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from gpat_env.data.categories import CATEGORIES
from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.prepare import Scenario

SCENARIOS = [Scenario(p, e) for p in (False, True) for e in (False, True)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--num", type=int, default=20, help="samples per cell")
    args = parser.parse_args()
    if args.num < 1:
        parser.error(f"--num {args.num}: expected at least 1")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, 1 used")
    print("| category | " + " | ".join(s.name for s in SCENARIOS) + " | parts (mean) |")
    print("|---|" + "---|" * (len(SCENARIOS) + 1))
    totals = []
    for category in CATEGORIES:
        cells, parts = [], []
        for scenario in SCENARIOS:
            times = []
            for i in range(args.num):
                start = time.perf_counter()
                sample = make_sample(SampleSpec(category, "test", i, scenario))
                times.append(time.perf_counter() - start)
                parts.append(sample.num_parts)
            rate = len(times) / sum(times)
            totals.append(rate)
            cells.append(f"{rate:.1f}/s ({np.median(times) * 1000:.0f} ms)")
        print(f"| {category} | " + " | ".join(cells) + f" | {np.mean(parts):.1f} |")
    print(f"\nslowest cell: {min(totals):.1f} samples/s; mean over cells: {np.mean(totals):.1f}")


if __name__ == "__main__":
    main()
