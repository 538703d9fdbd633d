"""Planners on scanned targets beside complete ones, and the time a scan takes.

    MUJOCO_GL=egl python benchmarks/bench_scan.py [--planners oracle,gpat,tf,icp] [--num 100]
        [--views 3] [--noise 0.003] [--workers 2] [--timing 20] --out DIR

Runs the planning benchmark twice on the same samples (``gpat bench --num NUM --seed 0``),
into ``DIR/complete`` and ``DIR/scan`` (resumable, as ``gpat bench``), the second with every
target scanned (:mod:`gpat_env.data.scan`, ``--views`` cameras, depth noise ``--noise`` bounding
radii), and prints per planner and scenario the PA on complete and on scanned targets and
their ratio. Then the scan time per target on this machine: the median and 95th percentile
over ``--timing`` samples (one scan before them apart: a process's first makes its GL
context).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.geometry import Mesh, apply_pose
from gpat_env.data.scan import ScanConfig, scan_meshes
from gpat_env.evaluation.benchmark import SCENARIOS, BenchmarkConfig, run_benchmark, scenario_specs
from planner.plan import check_count


def _short(scenario: str) -> str:
    group, pose, parts = scenario.rsplit("_", 2)
    return f"{'UI' if group == 'unseen_instance' else 'UC'} {pose[:3]} {parts}"


def side_by_side(complete: dict, scanned: dict) -> str:
    """Markdown: per planner and scenario, PA complete -> scan (ratio)."""
    head = "| planner | " + " | ".join(_short(s) for s in SCENARIOS) + " |"
    lines = ["PA % on complete -> scanned targets (ratio)", "", head,
             "|---|" + "---|" * len(SCENARIOS)]  # fmt: skip
    for name, block in complete["planners"].items():
        cells = []
        for s in SCENARIOS:
            a = block["scenarios"].get(s)
            b = scanned["planners"].get(name, {}).get("scenarios", {}).get(s)
            if a is None or b is None:
                cells.append("-")
                continue
            ratio = f"{b['pa'] / a['pa']:.2f}" if a["pa"] > 0 else "-"
            cells.append(f"{100 * a['pa']:.1f} -> {100 * b['pa']:.1f} ({ratio})")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def scan_times(config: ScanConfig, count: int) -> tuple[float, np.ndarray]:
    """Seconds of the first scan of this process and of ``count`` more (benchmark samples of
    every scenario in turn)."""
    specs = [spec for s in SCENARIOS for spec in scenario_specs(s, count, 0)][:: len(SCENARIOS)]
    times = []
    for spec in [specs[0], *specs[:count]]:
        sample = make_sample(SampleSpec(spec.category, spec.split, spec.instance))
        meshes = [Mesh(apply_pose(p.astype(float), m.mesh.vertices), m.mesh.faces)
                  for m, p in zip(sample.meshes, sample.gt_poses, strict=True)]  # fmt: skip
        start = time.perf_counter()
        scan_meshes(meshes, sample.upright_rotation(), config, 5000, np.random.default_rng(0))
        times.append(time.perf_counter() - start)
    return times[0], np.array(times[1:])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--planners", default="oracle,gpat,tf,icp")
    parser.add_argument("--num", type=int, default=100)
    parser.add_argument("--views", type=int, default=3)
    parser.add_argument("--noise", type=float, default=0.003)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--timing", type=int, default=20, help="samples timed (0: none)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    check_count(args.num, "--num", 1)
    check_count(args.timing, "--timing", 0)
    os.environ.setdefault("MUJOCO_GL", "egl")
    scan = ScanConfig(views=args.views, noise=args.noise)
    planners = tuple(p.strip() for p in args.planners.split(","))
    results = {}
    for kind, config in (("complete", None), ("scan", scan)):
        bench = BenchmarkConfig(planners=planners, num=args.num, scan=config)
        results[kind] = run_benchmark(bench, args.out / kind, workers=args.workers)
    print(side_by_side(results["complete"], results["scan"]))
    if args.timing:
        first, times = scan_times(scan, args.timing)
        print(f"\nscan time, {args.views} views at {scan.width} x {scan.height}: median "
              f"{1000 * np.median(times):.0f} ms, 95th percentile "
              f"{1000 * np.percentile(times, 95):.0f} ms over {len(times)} targets (one "
              f"before them: {1000 * first:.0f} ms)")  # fmt: skip


if __name__ == "__main__":
    main()
