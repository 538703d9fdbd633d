"""Planning time per assembly (median over samples with exactly 10 parts).

    python benchmarks/bench_planning_time.py [--planners oracle,icp,opt] [--samples 20] [--threads 1] \
        [--rounds 1] [--option gpat.refine_steps=0]

Samples are test-split samples of every category (canonical pose, exact parts) that have 10
parts; each planner plans each once per round after one warm-up call. With several rounds the
planners take turns, round by round, so that a machine whose speed drifts (shared or
throttled cores) slows them alike; the table then also gives the range of the rounds' medians.
Prints a markdown table.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

from gpat_env.cli import parse_planner_options
from gpat_env.data.categories import BENCHMARK_CATEGORIES
from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.sample import AssemblySample
from planner.plan import Planner
from planner.registry import load_planner
from planner.threads import limit_threads


def ten_part_samples(count: int) -> list[AssemblySample]:
    """The first ``count`` test samples with exactly 10 parts, the categories taking turns."""
    samples, instance = [], 0
    while len(samples) < count:
        for category in BENCHMARK_CATEGORIES:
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
    parser.add_argument("--rounds", type=int, default=1, help="turns of every planner")
    parser.add_argument("--option", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                        help="planner option, as for gpat bench (repeatable)")  # fmt: skip
    args = parser.parse_args()
    for flag, value in (("--samples", args.samples), ("--threads", args.threads),
                        ("--rounds", args.rounds)):  # fmt: skip
        if value < 1:
            parser.error(f"{flag} {value}: expected at least 1")
    names = args.planners.split(",")
    try:
        options = parse_planner_options(args.option, names)
    except ValueError as error:
        parser.error(str(error))
    limit_threads(args.threads)
    try:  # before the samples are made: a bad option value is refused at once
        planners = {name: load_planner(name, **options.get(name, {})) for name in names}
    except ValueError as error:
        parser.error(str(error))
    samples = ten_part_samples(args.samples)
    rounds: dict[str, list[list[float]]] = {name: [] for name in names}
    for name in tqdm(names * args.rounds, desc="planner turns", leave=False):
        rounds[name].append(_plan_times(planners[name], samples))
    print(f"{len(samples)} samples with 10 parts, {args.threads} torch thread(s), "
          f"{args.rounds} round(s)")  # fmt: skip
    spread = args.rounds > 1
    print("| planner | median ms | p90 ms |" + (" round medians ms |" if spread else ""))
    print("|---|---|---|" + ("---|" if spread else ""))
    for name in names:
        times = np.concatenate(rounds[name])
        given = ", ".join(f"{k}={v}" for k, v in options.get(name, {}).items())
        label = f"{name} ({given})" if given else name
        row = f"| {label} | {np.median(times):.1f} | {np.percentile(times, 90):.1f} |"
        if spread:
            medians = [np.median(r) for r in rounds[name]]
            row += f" {min(medians):.1f}-{max(medians):.1f} |"
        print(row)


def _plan_times(planner: Planner, samples: list[AssemblySample]) -> list[float]:
    """Milliseconds of each sample's plan, after one warm-up plan."""
    times = []
    for k, sample in enumerate([samples[0], *samples]):
        truth = getattr(planner, "needs_ground_truth", False)
        kwargs = {"target_labels": sample.target_labels} if truth else {}
        start = time.perf_counter()
        planner.plan(sample.target_points, sample.part_points, **kwargs)
        if k > 0:  # the first call warms up
            times.append((time.perf_counter() - start) * 1000)
    return times


if __name__ == "__main__":
    main()
