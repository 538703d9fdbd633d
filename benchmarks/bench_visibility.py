"""Hidden point removal against the rendered scanner: which ``gamma`` sees what a scan sees.

    MUJOCO_GL=egl python benchmarks/bench_visibility.py [--instances 3] [--gammas 1,1.5,2,2.5,3]

For test samples of the seven benchmark categories (``--instances`` each), the complete target
seen from the scanner's own cameras (``ScanConfig()``) by hidden point removal
(:mod:`gpat_env.data.visibility`) against the rendered scan of the same sample: per ``gamma``,
the mean total variation between the part shares of the kept points and of the scan's points,
the share of points kept, how often the two agree on which parts are unseen (under 3 of the
scan's points; no kept point), the unseen parts of each, and the time of a removal (5000
points, 3 views). The training augmentation ``--partial`` uses :data:`DEFAULT_GAMMA`.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from gpat_env.data.categories import BENCHMARK_CATEGORIES
from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.scan import ScanConfig, camera_positions
from gpat_env.data.visibility import DEFAULT_GAMMA, visible_from_any
from planner.gpat.augment import bounding_sphere

UNSEEN = 3  # a part with fewer scanned points than this has no segment to place it from


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--instances", type=int, default=3, help="test samples per category")
    parser.add_argument("--gammas", default="1,1.5,2,2.5,3")
    args = parser.parse_args()
    if args.instances < 1:
        parser.error(f"--instances {args.instances}: expected at least 1")
    try:
        gammas = [float(g) for g in args.gammas.split(",")]
    except ValueError:
        parser.error(f"--gammas {args.gammas!r}: expected comma-separated numbers")
    rows: dict[float, list[tuple[float, ...]]] = {g: [] for g in gammas}
    parts = 0
    for category in BENCHMARK_CATEGORIES:
        for instance in range(args.instances):
            full = make_sample(SampleSpec(category, "test", instance))
            scan = make_sample(SampleSpec(category, "test", instance, scan=ScanConfig()))
            n = full.num_parts
            parts += n
            scanned = np.bincount(scan.target_labels, minlength=n)
            centre, radius = bounding_sphere(full.target_points)
            cameras = camera_positions(centre, radius, np.eye(3), ScanConfig())
            for gamma in gammas:
                start = time.perf_counter()
                seen = visible_from_any(full.target_points, cameras, gamma)
                seconds = time.perf_counter() - start
                kept = np.bincount(full.target_labels[seen], minlength=n)
                variation = 0.5 * np.abs(scanned / scanned.sum() - kept / kept.sum()).sum()
                agree = np.mean((scanned < UNSEEN) == (kept == 0))
                rows[gamma].append((variation, seen.mean(), agree, (scanned < UNSEEN).sum(),
                                    (kept == 0).sum(), seconds))  # fmt: skip
    unseen = int(sum(r[3] for r in rows[gammas[0]]))
    print(f"{args.instances} test samples of each of {len(BENCHMARK_CATEGORIES)} categories, "
          f"{parts} parts, {unseen} of them under {UNSEEN} scanned points "
          f"({100 * unseen / parts:.1f} %); the default gamma is {DEFAULT_GAMMA:g}\n")  # fmt: skip
    print("| gamma | total variation | points kept | unseen parts agree | scan: unseen parts | "
          "HPR: unseen parts | ms |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    for gamma, values in rows.items():
        v = np.array(values)
        print(f"| {gamma:g} | {v[:, 0].mean():.3f} | {v[:, 1].mean():.2f} | {v[:, 2].mean():.3f} "
              f"| {v[:, 3].sum():.0f} | {v[:, 4].sum():.0f} | {1000 * v[:, 5].mean():.0f} |")


if __name__ == "__main__":
    main()
