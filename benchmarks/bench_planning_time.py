"""Planning time per assembly (median over samples with exactly 10 parts).

    python benchmarks/bench_planning_time.py [--planners oracle,icp,opt] [--samples 20] [--threads 1] \
        [--option gpat.refine_steps=0]

Samples are test-split samples of every category (canonical pose, exact parts) that have 10
parts; each planner plans each once after one warm-up call. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from gpat_env.categories import CATEGORIES
from gpat_env.cli import parse_planner_options
from gpat_env.dataset import SampleSpec, make_sample
from planner.registry import load_planner


def ten_part_samples(count: int) -> list:
    samples, instance = [], 0
    while len(samples) < count:
        for category in CATEGORIES:
            sample = make_sample(SampleSpec(category, "test", instance))
            if sample.num_parts == 10 and len(samples) < count:
                samples.append(sample)
        instance += 1
    return samples


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--planners", default="oracle,icp,opt")
    parser.add_argument("--samples", type=int, default=20)
    parser.add_argument("--threads", type=int, default=1, help="torch threads (learned planners)")
    parser.add_argument("--option", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                        help="planner option, as for gpat bench (repeatable)")  # fmt: skip
    args = parser.parse_args()
    import torch

    torch.set_num_threads(args.threads)
    samples = ten_part_samples(args.samples)
    print(f"{len(samples)} samples with 10 parts, {args.threads} torch thread(s)")
    print("| planner | median ms | p90 ms |")
    print("|---|---|---|")
    options = parse_planner_options(args.option)
    names = args.planners.split(",")
    unknown = sorted(set(options) - set(names))
    if unknown:
        parser.error(f"--option for {', '.join(unknown)}, which --planners ({args.planners}) lacks")
    for name in names:
        planner = load_planner(name, **options.get(name, {}))
        times = []
        for k, sample in enumerate([samples[0], *samples]):
            kwargs = {"target_labels": sample.target_labels} if planner.needs_ground_truth else {}
            start = time.perf_counter()
            planner.plan(sample.target_points, sample.part_points, **kwargs)
            if k > 0:  # the first call warms up
                times.append((time.perf_counter() - start) * 1000)
        given = ", ".join(f"{k}={v}" for k, v in options.get(name, {}).items())
        label = f"{name} ({given})" if given else name
        print(f"| {label} | {np.median(times):.1f} | {np.percentile(times, 90):.1f} |")


if __name__ == "__main__":
    main()
