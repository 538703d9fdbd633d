"""A learned planner on the validation split (training categories only), per token share.

    python benchmarks/bench_validation.py --model gpat [--checkpoint PATH] [--samples 96] \
        [--shares 0,0.25,0.5,0.75] [--max-shares inf] [--icp-iterations 0] \
        [--island-radii 2] [--refine-steps 0] [--relaxations 2] [--views 1] \
        [--categories chair,lamp,faucet] [--against OTHER_CHECKPOINT]

The same fixed val-split samples the trainer validates on (``validation_items``: the three
training categories, all four pose / exactness scenarios; ``--categories`` some of them, e.g.
the one a checkpoint was trained without), planned with each share of tokens
reserved per part and each cap (``planner/gpat/quota.py``; 0 and inf are the plain argmax),
with the given ICP refinement of the box poses, and each island radius (``island_radius``,
``planner/islands.py``; 0 keeps the islands) and each number of joint ICP steps
(``refine_steps``, ``planner/refine.py``) and over-relaxation of those steps
(``refine_relaxation``; 1: plain ICP steps), and each number of views (``views``,
``planner/gpat/views.py``). Prints mean segmentation accuracy, PA and SR
and the median planning time. This is where inference options and checkpoints are chosen:
the test scenarios of ``gpat bench`` are never used for it. ``--against`` plans the same
samples with a second checkpoint (the same settings) and adds its PA and SR and the paired
differences, ``--checkpoint``'s minus ``--against``'s, with their 95 % bootstrap intervals
(:mod:`planner.paired`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from gpat_env.data.categories import parse_categories
from planner.gpat.planner import (
    DEFAULT_ISLAND_RADIUS,
    DEFAULT_REFINE_STEPS,
    DEFAULT_VIEWS,
    GPATPlanner,
)
from planner.gpat.quota import check_max_share, check_min_share
from planner.gpat.train import check_training_categories, validation_items
from planner.gpat.views import check_views
from planner.islands import check_island_radius
from planner.paired import paired_difference
from planner.refine import DEFAULT_RELAXATION, check_relaxation, check_steps
from planner.scoring import evaluate_plan
from planner.threads import limit_threads


def _numbers(
    parser: argparse.ArgumentParser, flag: str, text: str, kind: type, check: Callable[..., Any]
) -> list:
    """The comma-separated values of ``flag`` as ``kind``, each passed by ``check``; a
    ``parser.error`` naming the flag and the value otherwise."""
    values = []
    for item in text.split(","):
        try:
            values.append(check(kind(item.strip())))
        except ValueError as error:
            parser.error(f"{flag} {text}: {item.strip()!r} is not a valid value ({error})")
    return values


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--model", default="gpat", choices=("gpat", "tf"))
    parser.add_argument("--checkpoint", help="default: the shipped checkpoint")
    parser.add_argument("--samples", type=int, default=96)
    parser.add_argument("--shares", default="0,0.25,0.5,0.75")
    parser.add_argument("--max-shares", default="inf")
    parser.add_argument("--icp-iterations", type=int, default=0)
    parser.add_argument("--island-radii", default=str(DEFAULT_ISLAND_RADIUS))
    parser.add_argument("--refine-steps", default=str(DEFAULT_REFINE_STEPS))
    parser.add_argument("--relaxations", default=f"{DEFAULT_RELAXATION:g}")
    parser.add_argument("--views", default=str(DEFAULT_VIEWS))
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--categories", default="train", help="training categories to validate on")
    parser.add_argument("--against", help="a second checkpoint, compared sample by sample")
    args = parser.parse_args()
    # every flag checked before a sample is made
    for flag, value, least in (("--samples", args.samples, 1), ("--threads", args.threads, 1),
                               ("--icp-iterations", args.icp_iterations, 0)):  # fmt: skip
        if value < least:
            parser.error(f"{flag} {value}: expected at least {least}")
    radii = _numbers(parser, "--island-radii", args.island_radii, float, check_island_radius)
    refines = _numbers(parser, "--refine-steps", args.refine_steps, int, check_steps)
    relaxations = _numbers(parser, "--relaxations", args.relaxations, float, check_relaxation)
    view_counts = _numbers(parser, "--views", args.views, int, check_views)
    caps = _numbers(parser, "--max-shares", args.max_shares, float, check_max_share)
    shares = _numbers(parser, "--shares", args.shares, float, check_min_share)
    try:
        categories = check_training_categories(parse_categories(args.categories))
    except ValueError as error:
        parser.error(f"--categories {args.categories}: {error}")
    for flag, path in (("--checkpoint", args.checkpoint), ("--against", args.against)):
        if path is not None and not Path(path).is_file():
            parser.error(f"{flag} {path}: no such file")
    limit_threads(args.threads)
    samples = validation_items(args.samples, categories)
    print(f"{args.model} ({args.checkpoint or 'shipped'}), {len(samples)} validation samples"
          + (f", against {args.against}" if args.against else "") + "\n")  # fmt: skip
    header = (
        "| islands | refine | relaxation | views | min_share | max_share | segmentation % | PA % "
    )
    header += "| SR % | median ms |"
    if args.against:
        header += " against: PA % | SR % | PA difference (95 % CI) | SR difference (95 % CI) |"
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    settings = [
        (radius, refine, relax, views, cap, share)
        for radius in radii
        for refine in refines
        for relax in relaxations
        for views in view_counts
        for cap in caps
        for share in shares
    ]
    for radius, refine, relax, views, cap, share in settings:
        scores = []
        for checkpoint in (args.checkpoint, args.against)[: 2 if args.against else 1]:
            planner = GPATPlanner(
                kind=args.model,
                checkpoint=checkpoint,
                min_share=share,
                max_share=cap,
                icp_iterations=args.icp_iterations,
                island_radius=radius,
                refine_steps=refine,
                refine_relaxation=relax,
                views=views,
            )
            records = [evaluate_plan(planner, sample)[0] for sample in samples]
            scores.append({k: np.array([float(r[k]) for r in records])
                           for k in ("seg_acc", "pa", "success", "plan_ms")})  # fmt: skip
        first = scores[0]
        row = (
            f"| {radius:g} | {refine} | {relax:g} | {views} | {share:g} | {cap:g} "
            f"| {100 * first['seg_acc'].mean():.1f} | {100 * first['pa'].mean():.2f} "
            f"| {100 * first['success'].mean():.1f} | {np.median(first['plan_ms']):.0f} |"
        )
        if args.against:
            other = scores[1]
            row += f" {100 * other['pa'].mean():.2f} | {100 * other['success'].mean():.1f} |"
            for key in ("pa", "success"):
                d = paired_difference(other[key], first[key])
                row += f" {100 * d.mean:+.2f} ({100 * d.low:+.2f} to {100 * d.high:+.2f}) |"
        print(row)


if __name__ == "__main__":
    main()
