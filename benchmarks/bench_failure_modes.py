"""Where a segmenting planner fails: its segments' shapes, or which part each segment went to.

    python benchmarks/bench_failure_modes.py [--planner gpat] \
        [--scenario unseen_category_random_nonexact] [--num 40] [--seed 0] [--threads 2] \
        [--option gpat.views=8] [--data DIR]

For each test sample of the scenario (the samples of ``gpat bench``), or each sample file of
``--data DIR`` (e.g. a PartNet category written by ``gpat dataset partnet``; ``--num`` then
caps their number, ``--scenario`` and ``--seed`` are refused), PA four ways:

- ``plan``: the planner's plan, as the benchmark scores it;
- ``segments``: its predicted segmentation alone through the box pose estimator (no islands
  left out, no refinement), the baseline of the next column;
- ``segments, right parts``: the same segments, each handed to the part whose true segment it
  overlaps most (a Hungarian matching on the overlap counts, so each part gets one segment).
  A gain over ``segments`` is what the planner's choice of a part for each segment cost (a
  loss: the overlap alone chose worse, as it can for a segment spread over several parts);
- ``true segments``: the ground-truth segmentation through the same estimator (the oracle):
  what is left between it and ``segments, right parts`` is the segments' shapes.

Prints a table per category (mean segmentation accuracy, PA % four ways, the plan's SR %),
then the same PA by part size: the parts of all samples pooled and binned by their share of
the target's points (a knob of 30 of 5000 points is under 1 %), the plan's PA beside that of
the true segments. Uses the
ground truth, so it is a diagnostic, never a planner.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from itertools import pairwise

import numpy as np
from scipy.optimize import linear_sum_assignment
from tqdm import tqdm

from gpat_env.cli import parse_planner_options
from gpat_env.data.dataset import make_sample, sample_files
from gpat_env.data.metrics import assembly_metrics, segmentation_accuracy
from gpat_env.data.sample import AssemblySample, load_sample
from gpat_env.evaluation.benchmark import SCENARIOS, scenario_specs
from planner.plan import Planner
from planner.pose_estimation import PoseEstimatorConfig, estimate_poses
from planner.registry import load_planner
from planner.threads import limit_threads

DEFAULT_SCENARIO = "unseen_category_random_nonexact"
COLUMNS = ("plan", "segments", "segments, right parts", "true segments")
SIZE_EDGES = (0.01, 0.03, 0.08, 0.2)  # bins of a part's share of the target's points


def size_bins(labels: np.ndarray, parts: int) -> np.ndarray:
    """(N,) the bin of each part by its share of the points ``labels`` (M,) give it: 0 below
    ``SIZE_EDGES[0]``, ..., ``len(SIZE_EDGES)`` from the last edge on."""
    share = np.bincount(labels[labels >= 0], minlength=parts)[:parts] / len(labels)
    return np.searchsorted(np.asarray(SIZE_EDGES), share, side="right")


def size_names() -> list[str]:
    """The size bins' names, in %: ``< 1``, ``1-3``, ..., ``>= 20``."""
    edges = [f"{100 * e:g}" for e in SIZE_EDGES]
    inner = [f"{a}-{b}" for a, b in pairwise(edges)]
    return [f"< {edges[0]}", *inner, f">= {edges[-1]}"]


def matched_labels(predicted: np.ndarray, truth: np.ndarray, parts: int) -> np.ndarray:
    """``predicted`` (M,) labels renamed one to one so that the segments overlap the true
    segments of their new parts as much as possible (Hungarian on the overlap counts; a
    segment may so lose the part it overlaps most to a larger claim). Points labelled -1 (no
    part) stay -1 and count in no overlap, on either side."""
    counted = (predicted >= 0) & (truth >= 0)
    overlap = np.zeros((parts, parts), dtype=np.int64)  # predicted label x true label
    np.add.at(overlap, (predicted[counted], truth[counted]), 1)
    rows, cols = linear_sum_assignment(-overlap)
    renamed = np.empty(parts, dtype=np.int64)
    renamed[rows] = cols
    return np.where(predicted >= 0, renamed[predicted], -1)


def failure_modes(sample: AssemblySample, planner: Planner) -> tuple[float, dict[str, np.ndarray]]:
    """The plan's segmentation accuracy and, for each of :data:`COLUMNS`, whether each part
    is accurate (N,) (its PA is their mean); the segments are placed with the planner's own
    pose estimator options where it has them."""
    plan = planner.plan(sample.target_points, sample.part_points)
    if plan.labels is None:
        raise ValueError(f"planner {planner.name!r} gives no segmentation to diagnose")

    def accurate(poses: np.ndarray, used: np.ndarray) -> np.ndarray:
        return assembly_metrics(sample.part_points, poses, sample.gt_poses, sample.equiv,
                                sample.target_points, used)["accurate"]  # fmt: skip

    labelings = np.stack([
        plan.labels,
        matched_labels(plan.labels, sample.target_labels, sample.num_parts),
        sample.target_labels,
    ])  # fmt: skip
    estimator = getattr(planner, "estimator", PoseEstimatorConfig())
    poses, used = estimate_poses(sample.target_points, labelings, sample.part_points, estimator)
    parts = [accurate(plan.poses, plan.used), *map(accurate, poses, used)]
    seg = segmentation_accuracy(plan.labels, sample.target_labels, sample.equiv)
    return seg, dict(zip(COLUMNS, parts, strict=True))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--planner", default="gpat")
    parser.add_argument("--scenario", choices=SCENARIOS, help=f"default: {DEFAULT_SCENARIO}")
    parser.add_argument("--num", type=int, default=40)
    parser.add_argument("--seed", type=int, help="first instance index (default: 0)")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--data", help="a directory of sample files instead of a scenario")
    parser.add_argument("--option", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                        help="planner option, as for gpat bench (repeatable)")  # fmt: skip
    args = parser.parse_args()
    try:
        options = parse_planner_options(args.option, [args.planner])
    except ValueError as error:
        parser.error(str(error))
    if args.num < 1 or args.threads < 1:
        parser.error(f"--num {args.num}, --threads {args.threads}: expected at least 1 each")
    if args.data is not None:  # the samples are the directory's: a scenario or seed is unused
        for flag, value in (("--scenario", args.scenario), ("--seed", args.seed)):
            if value is not None:
                parser.error(f"{flag} {value}: not used with --data (its files are the samples)")
        try:
            source, sources = args.data, sample_files(args.data)[: args.num]
        except FileNotFoundError as error:
            parser.error(f"--data {args.data}: {error}")
    else:
        seed = 0 if args.seed is None else args.seed
        if seed < 0:
            parser.error(f"--seed {seed}: expected at least 0")
        source = args.scenario or DEFAULT_SCENARIO
        sources = scenario_specs(source, args.num, seed)
    limit_threads(args.threads)
    try:
        planner = load_planner(args.planner, **options.get(args.planner, {}))
    except ValueError as error:
        parser.error(str(error))
    if getattr(planner, "needs_ground_truth", False):
        parser.error(f"--planner {args.planner} plans from the true segmentation: nothing to "
                     "diagnose")  # fmt: skip
    rows: dict[str, list[tuple[float, int, list[float]]]] = defaultdict(list)
    by_size: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = defaultdict(list)
    for item in tqdm(sources, desc=source):
        sample = make_sample(item) if args.data is None else load_sample(item)
        seg, accurate = failure_modes(sample, planner)
        bins = size_bins(sample.target_labels, sample.num_parts)
        for key in (sample.category, "all"):
            rows[key].append((seg, sample.num_parts, [accurate[c].mean() for c in COLUMNS]))
            by_size[key].append((bins, accurate["plan"], accurate["true segments"]))
    given = ", ".join(f"{k}={v}" for k, v in options.get(args.planner, {}).items())
    label = f"{args.planner} ({given})" if given else args.planner
    keys = [*sorted(k for k in rows if k != "all"), "all"]
    print(f"{label} on {source}, {len(sources)} samples, PA %\n")
    print("| category | samples | parts | segmentation % | " + " | ".join(COLUMNS)
          + " | plan SR % |")  # fmt: skip
    print("|---|---|---|---|" + "---|" * (len(COLUMNS) + 1))
    for key in keys:
        seg, parts, pa = (np.array(v, dtype=float) for v in zip(*rows[key], strict=True))
        cells = " | ".join(f"{100 * v:.1f}" for v in pa.mean(axis=0))
        success = 100 * np.mean(pa[:, 0] == 1.0)
        print(f"| {key} | {len(seg)} | {parts.mean():.1f} | {100 * seg.mean():.1f} | {cells} "
              f"| {success:.1f} |")  # fmt: skip
    print("\nBy part size (share of the target's points), all parts pooled: parts, plan PA % / "
          "true segments PA %\n")  # fmt: skip
    print("| category | " + " | ".join(f"{name} %" for name in size_names()) + " |")
    print("|---|" + "---|" * len(size_names()))
    for key in keys:
        bins, plan, truth = (np.concatenate(v) for v in zip(*by_size[key], strict=True))
        cells = []
        for b in range(len(size_names())):
            inside = bins == b
            cells.append(f"{inside.sum()}: {100 * plan[inside].mean():.1f} / "
                         f"{100 * truth[inside].mean():.1f}" if inside.any() else "-")  # fmt: skip
        print(f"| {key} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
