"""Executed vs planned: planners' plans built by the robot in GPATAssembly-v0.

    MUJOCO_GL=egl python benchmarks/bench_execution.py --planners oracle,gpat --episodes 50 \
        --out runs/execution [--robot panda] [--staging fixture] [--grasp-assist] [--no-regrasp] \
        [--no-suction] [--ten-part 5] [--seed 0] [--option gpat.views=8]

Episodes of mixed categories (all seven, 2-12 parts, seeds ``seed .. seed + episodes - 1``),
executed in ``plan`` mode without rendering; each planner's episodes go to
``OUT/<planner>/episodes.jsonl`` as they finish (a rerun resumes; other ``--option`` values need
another ``--out``, a log made with others is refused). Prints, per planner,
planned and executed PA / SR (means) and their ratios, the median wall time per placed part,
the tally of failure reasons, the slip of the parts the gripper lifted: how far each
moved (mm) and turned (degrees) in the hand between the end of the lift (where the place is
planned from its pose in the hand) and the release (or the moment it was found lost), median
and 95th percentile, and the same of the placed parts' error at their goals; with
``--ten-part N`` also the median wall time of N oracle assemblies of exactly 10 parts. The
first line says which simulation aids were on (the kitting fixture of ``--staging
fixture``, the grasp weld of ``--grasp-assist``; both off by default) and the hand (the
fingers, and the suction cup unless ``--no-suction`` or on a robot without one); the parts
built by the cup are counted.
"""

from __future__ import annotations

import argparse
import math
import statistics
from collections import Counter
from pathlib import Path

from gpat_env.cli import add_aid_flags, aids_named, parse_num_parts, parse_planner_options
from gpat_env.evaluation.rollout import RolloutConfig, run_rollouts
from robots.catalog import get_robot


def _episodes(planner: str, episodes: int, parts: str, args: argparse.Namespace, out: Path):
    options = parse_planner_options(
        [item for item in args.option if item.startswith(f"{planner}.")], [planner]
    ).get(planner, {})
    config = RolloutConfig(
        planner=planner, planner_options=options, episodes=episodes, seed=args.seed,
        robot=args.robot, num_parts=parse_num_parts(parts), staging=args.staging, video="none",
        grasp_assist=args.grasp_assist, regrasp=not args.no_regrasp, suction=not args.no_suction,
    )  # fmt: skip
    return run_rollouts(config, out)


def _reason(text: str) -> str:
    return text.split(" by ")[0] if text.startswith("missed") else text


def spread_row(planner: str, metres: list[float], radians: list[float]) -> str:
    """Markdown row: how many, median and 95th percentile of ``metres`` (in mm) and of
    ``radians`` (in degrees)."""
    if not metres:
        return f"| {planner} | 0 | - | - | - | - |"
    moved, turned = [1000 * v for v in metres], [math.degrees(v) for v in radians]
    q = lambda values, p: statistics.quantiles(values, n=100, method="inclusive")[p - 1]  # noqa: E731
    return (f"| {planner} | {len(moved)} | {statistics.median(moved):.2f} | {q(moved, 95):.2f} | "
            f"{statistics.median(turned):.2f} | {q(turned, 95):.2f} |")  # fmt: skip


def slip_row(planner: str, records: list[dict]) -> str:
    """Markdown row: parts grasped, slip median and 95th percentile (mm, degrees)."""
    pairs = [(m, a) for r in records
             for m, a in zip(r.get("part_slip_position", []), r.get("part_slip_angle", []),
                             strict=False)
             if m is not None]  # fmt: skip
    return spread_row(planner, [m for m, _ in pairs], [a for _, a in pairs])


def placement_row(planner: str, records: list[dict]) -> str:
    """Markdown row: parts placed, their position and angle error at the goal where they were
    fastened, median and 95th percentile (mm, degrees)."""
    pairs = [(m, a) for r in records
             for f, m, a in zip(r["part_failure"], r["part_position_error"],
                                r["part_angle_error"], strict=True)
             if not f and m is not None]  # fmt: skip
    return spread_row(planner, [m for m, _ in pairs], [a for _, a in pairs])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--planners", default="oracle")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--robot", default="panda")
    add_aid_flags(parser)
    parser.add_argument("--no-regrasp", action="store_true",
                        help="no regrasps (by default a part no grasp takes to its goal is put "
                             "down on other faces first)")  # fmt: skip
    parser.add_argument("--no-suction", action="store_true",
                        help="the fingers alone (no suction cup)")  # fmt: skip
    parser.add_argument("--ten-part", type=int, default=0, help="oracle 10-part timing episodes")
    parser.add_argument("--seed", type=int, default=0, help="first episode seed")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--option", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                        help="planner option, as for gpat bench (repeatable)")  # fmt: skip
    args = parser.parse_args()
    # every flag checked before an episode runs (--ten-part's come after all the others)
    for flag, value, least in (("--episodes", args.episodes, 1), ("--ten-part", args.ten_part, 0),
                               ("--seed", args.seed, 0)):  # fmt: skip
        if value < least:
            parser.error(f"{flag} {value}: expected at least {least}")
    try:
        get_robot(args.robot)
    except ValueError as error:
        parser.error(f"--robot: {error}")
    try:
        parse_planner_options(args.option, args.planners.split(","))
    except ValueError as error:
        parser.error(str(error))

    rows, tallies, slips, placements, regrasps, by_kind, retried = [], {}, [], [], {}, {}, {}
    for planner in args.planners.split(","):
        records = _episodes(planner, args.episodes, "2,12", args, args.out / planner)
        mean = lambda values: sum(values) / len(values)  # noqa: E731
        planned_pa = mean([r["planned"]["pa"] for r in records])
        executed_pa = mean([r["executed"]["pa"] for r in records])
        planned_sr = mean([float(r["planned"]["success"]) for r in records])
        executed_sr = mean([float(r["executed"]["success"]) for r in records])
        per_part = [
            r["execution_time"] / placed
            for r in records
            if (placed := sum(1 for f in r["part_failure"] if not f))
        ]
        rows.append((planner, len(records), planned_pa, executed_pa, planned_sr, executed_sr,
                     statistics.median(per_part) if per_part else float("nan")))  # fmt: skip
        slips.append(slip_row(planner, records))
        placements.append(placement_row(planner, records))
        by_kind[planner] = Counter(
            g for r in records
            for f, g in zip(r["part_failure"], r.get("part_grasp", []), strict=False)
            if not f
        )  # fmt: skip
        counts = [n for r in records for n in r.get("part_regrasps", [])]
        regrasps[planner] = (sum(counts) / max(len(counts), 1), sum(1 for n in counts if n))
        again = [not f for r in records
                 for n, f in zip(r.get("part_attempts", []), r["part_failure"], strict=False)
                 if n > 1]  # fmt: skip
        retried[planner] = (len(again), sum(again))
        tallies[planner] = Counter(
            _reason(f) for r in records for f in r["part_failure"] if f
        ).most_common()
    cup = get_robot(args.robot).suction is not None and not args.no_suction
    print(f"robot {args.robot} ({'fingers and suction cup' if cup else 'fingers'}), staging "
          f"{args.staging}, all categories, 2-12 parts, seeds "
          f"{args.seed}..{args.seed + args.episodes - 1}; simulation aids: "
          f"{aids_named(args)}; regrasps {'off' if args.no_regrasp else 'on'}\n")  # fmt: skip
    print("| planner | episodes | planned PA % | executed PA % | ratio | planned SR % | "
          "executed SR % | ratio | s per placed part |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for planner, n, ppa, epa, psr, esr, seconds in rows:
        ratio_pa = epa / ppa if ppa else float("nan")
        ratio_sr = esr / psr if psr else float("nan")
        print(f"| {planner} | {n} | {100 * ppa:.1f} | {100 * epa:.1f} | {ratio_pa:.2f} | "
              f"{100 * psr:.1f} | {100 * esr:.1f} | {ratio_sr:.2f} | {seconds:.2f} |")  # fmt: skip
    print("\nslip in the hand, lift to release, of the parts the gripper lifted\n")
    print("| planner | parts | mm, median | mm, 95th pct | degrees, median | degrees, 95th pct |")
    print("|---|---|---|---|---|---|")
    print("\n".join(slips))
    print("\nerror of the placed parts at their goals, where they were fastened\n")
    print("| planner | parts | mm, median | mm, 95th pct | degrees, median | degrees, 95th pct |")
    print("|---|---|---|---|---|---|")
    print("\n".join(placements))
    print()
    for planner, (mean, parts) in regrasps.items():
        print(f"regrasps, {planner}: {mean:.3f} a part ({parts} parts put down and grasped anew)")
        kinds = ", ".join(f"{kind} {n}" for kind, n in sorted(by_kind[planner].items()))
        print(f"built by the suction cup, {planner}: {by_kind[planner]['suction']} parts "
              f"(placed parts by how the hand took them: {kinds})")  # fmt: skip
        print(f"tried again after a failed try, {planner}: {retried[planner][0]} parts "
              f"({retried[planner][1]} of them placed)")  # fmt: skip
    for planner, tally in tallies.items():
        total = sum(c for _, c in tally)
        print(f"\nfailure reasons, {planner} ({total} parts not placed):")
        for reason, count in tally:
            print(f"- {reason}: {count}")
    if args.ten_part:
        records = _episodes("oracle", args.ten_part, "10,10", args, args.out / "oracle_10_parts")
        times = [r["execution_time"] for r in records]
        print(f"\n10-part oracle assemblies: median {statistics.median(times):.1f} s "
              f"(max {max(times):.1f} s) over {len(times)}")  # fmt: skip


if __name__ == "__main__":
    main()
