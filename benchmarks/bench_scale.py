"""Inputs in other units: the reference extent of the data, and planners on scaled inputs.
    python benchmarks/bench_scale.py [--cache runs/cache3000 | --train-instances 200] \
        [--bench-num 100] [--planners gpat,tf | ""] [--scales 0.001,0.5,1,2,1000] [--samples 48]

First the reference extent ``r`` of :mod:`planner.scale` (the largest extent of a part along
its frame's axes) over the training samples (those of a trainer's ``--cache`` directory, or
``--train-instances`` training instances generated, the categories in turn, each exact and
non-exact, as a trainer's cache) and over the benchmark's samples (``gpat bench --num
BENCH_NUM --seed 0``), against ``planner.scale.REFERENCE_RANGE``. Then each planner on the fixed validation samples
(training categories) with target and parts scaled by each factor (the plan's translations
scaled back, so the metrics are those of the sample as made), with ``rescale`` on (the
default) and off: segmentation accuracy, PA and SR.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from tqdm import tqdm

from gpat_env.data.categories import TRAIN_CATEGORIES
from gpat_env.data.dataset import dataset_specs, make_sample, sample_files
from gpat_env.data.prepare import Scenario
from gpat_env.data.sample import load_sample
from gpat_env.evaluation.benchmark import SCENARIOS, scenario_specs
from planner.gpat.train import validation_items
from planner.plan import Plan
from planner.registry import load_planner
from planner.scale import REFERENCE_RANGE, reference_extent
from planner.scoring import evaluate_plan
from planner.threads import limit_threads


class ScaledInput:
    """A planner that gets its input scaled by ``factor``, its plan scaled back."""

    def __init__(self, planner: object, factor: float) -> None:
        self.planner, self.factor = planner, factor
        self.needs_ground_truth = getattr(planner, "needs_ground_truth", False)

    def plan(self, target_points: np.ndarray, part_points: np.ndarray, **kwargs: object) -> Plan:
        plan = self.planner.plan(target_points * self.factor, part_points * self.factor, **kwargs)
        poses = plan.poses.copy()
        poses[:, :3, 3] /= self.factor
        return Plan(poses, plan.used, plan.labels, plan.info)


def _training_references(cache: str | None, instances: int) -> np.ndarray:
    if cache is not None:
        paths = [p for folder in ("exact", "nonexact") for p in sample_files(Path(cache) / folder)]
        return np.array([reference_extent(load_sample(p).part_points) for p in tqdm(paths)])
    specs = [
        spec
        for non_exact in (False, True)
        for spec in dataset_specs(
            "train", TRAIN_CATEGORIES, instances, 0, Scenario(False, non_exact)
        )
    ]
    return np.array([reference_extent(make_sample(s).part_points) for s in tqdm(specs)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cache", help="a trainer's sample cache (with exact/ and nonexact/)")
    parser.add_argument("--train-instances", type=int, default=200)
    parser.add_argument("--bench-num", type=int, default=100)
    parser.add_argument("--planners", default="gpat,tf")
    parser.add_argument("--scales", default="0.001,0.5,1,2,1000")
    parser.add_argument("--samples", type=int, default=48)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    for flag, value, least in (("--train-instances", args.train_instances, 1),
                               ("--bench-num", args.bench_num, 0), ("--samples", args.samples, 1),
                               ("--threads", args.threads, 1)):  # fmt: skip
        if value < least:
            parser.error(f"{flag} {value}: expected at least {least}")
    if args.cache is not None and not (Path(args.cache) / "exact").is_dir():
        parser.error(f"--cache {args.cache}: no exact/ folder of samples in it")
    try:
        scales = [float(s) for s in args.scales.split(",")]
    except ValueError:
        parser.error(f"--scales {args.scales}: expected comma-separated numbers")
    if not all(np.isfinite(s) and s > 0 for s in scales):
        parser.error(f"--scales {args.scales}: expected finite factors > 0")
    names = [n.strip() for n in args.planners.split(",") if n.strip()]
    planners = {}
    for name in names:
        try:
            planners[name] = {r: load_planner(name, rescale=r) for r in (True, False)}
        except (KeyError, TypeError, ValueError) as error:
            parser.error(f"--planners {args.planners}: {name}: {error}")
    limit_threads(args.threads)

    low, high = REFERENCE_RANGE
    print(f"reference extent r (REFERENCE_RANGE {low:g}-{high:g})\n")
    print("| samples | count | min r | 1 % | median | 99 % | max r | outside the range |")
    print("|---|---|---|---|---|---|---|---|")
    groups = [("training", _training_references(args.cache, args.train_instances))]
    for scenario in SCENARIOS if args.bench_num else ():
        specs = scenario_specs(scenario, args.bench_num, 0)
        groups.append(
            (scenario, np.array([reference_extent(make_sample(s).part_points) for s in specs]))
        )
    for group, references in groups:
        q = np.percentile(references, [0, 1, 50, 99, 100])
        outside = int(np.count_nonzero((references < low) | (references > high)))
        print(f"| {group} | {len(references)} | " + " | ".join(f"{v:.3f}" for v in q)
              + f" | {outside} |")  # fmt: skip

    if not planners:  # --planners "": the reference table only
        return
    samples = validation_items(args.samples)
    print(f"\n{len(samples)} validation samples, target and parts scaled\n")
    print("| planner | scale | rescale | segmentation % | PA % | SR % |")
    print("|---|---|---|---|---|---|")
    for name, by_rescale in planners.items():
        for scale in scales:
            for rescale, planner in by_rescale.items():
                records = [evaluate_plan(ScaledInput(planner, scale), s)[0] for s in samples]
                segs = [r["seg_acc"] for r in records if r["seg_acc"] is not None]
                seg = f"{100 * np.mean(segs):.1f}" if segs else "-"
                pa = 100 * np.mean([r["pa"] for r in records])
                sr = 100 * np.mean([r["success"] for r in records])
                print(f"| {name} | {scale:g} | {'on' if rescale else 'off'} | {seg} "
                      f"| {pa:.2f} | {sr:.1f} |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
