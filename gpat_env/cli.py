"""The ``gpat`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from gpat_env.data.categories import TRAIN_CATEGORIES, parse_categories
from gpat_env.data.metrics import MATCHINGS


def _add_dataset(commands: argparse._SubParsersAction) -> None:
    dataset = commands.add_parser("dataset", help="generate or inspect sample files")
    sub = dataset.add_subparsers(dest="dataset_command", required=True)
    gen = sub.add_parser("generate", help="write K procedural samples and an index.json")
    gen.add_argument("--split", default="train", help="train, val or test")
    gen.add_argument("--categories", default=",".join(TRAIN_CATEGORIES),
                     help="comma-separated categories, or a group: train, held_out, extra, "
                          "composed, benchmark, general, trainable, all")  # fmt: skip
    gen.add_argument("--num", type=int, default=10, help="number of samples")
    gen.add_argument("--seed", type=int, default=0, help="first instance index of each category")
    gen.add_argument("--random-pose", action="store_true", help="rotate targets on SO(3)")
    gen.add_argument("--non-exact", action="store_true", help="replace parts by primitives")
    gen.add_argument("--workers", type=int, default=1, help="parallel processes")
    add_target_flags(gen)
    gen.add_argument("--out", type=Path, required=True, help="output directory")
    gen.set_defaults(run=_dataset_generate, writes="directory")
    partnet = sub.add_parser("partnet", help="write samples from a PartNet v0 checkout")
    partnet.add_argument("--root", type=Path, required=True, help="PartNet data/ directory")
    partnet.add_argument("--category", required=True, help="e.g. chair, storage_furniture")
    partnet.add_argument("--stats", type=Path, help="<Category>-level-3.txt (default: shipped)")
    ids = partnet.add_mutually_exclusive_group(required=True)
    ids.add_argument("--split-file", type=Path, help="PartNet split json (list of anno_id)")
    ids.add_argument("--anno-ids", help="comma-separated annotation ids")
    partnet.add_argument("--random-pose", action="store_true")
    partnet.add_argument("--non-exact", action="store_true")
    partnet.add_argument("--seed", type=int, default=0)
    partnet.add_argument("--out", type=Path, required=True)
    partnet.set_defaults(run=_dataset_partnet, writes="directory")
    show = sub.add_parser("show", help="draw a sample: target by part label beside the parts")
    show.add_argument("file", type=Path)
    show.add_argument("--out", type=Path, required=True, help="PNG to write")
    show.set_defaults(run=_dataset_show, writes="file")


def add_target_flags(parser: argparse.ArgumentParser) -> None:
    """``--target complete|scan`` and the scan's flags (gpat_env/data/scan.py)."""
    parser.add_argument("--target", default="complete", choices=("complete", "scan"),
                        help="complete surface samples, or scans by depth cameras")
    parser.add_argument("--scan-views", type=int, help="cameras of a scan (default 3)")
    parser.add_argument("--scan-noise", type=float,
                        help="depth noise at the cameras' distance, in bounding radii "
                             "(default 0.003)")  # fmt: skip
    parser.add_argument("--scan-elevation", type=float,
                        help="the cameras' elevation above the horizon, degrees (default 30)")


def scan_of(args: argparse.Namespace) -> Any:
    """The :class:`~gpat_env.data.scan.ScanConfig` of the target flags (None for complete
    targets); scan flags without ``--target scan`` are refused."""
    from gpat_env.data.scan import ScanConfig

    flags = {"views": args.scan_views, "noise": args.scan_noise,
             "elevation": args.scan_elevation}  # fmt: skip
    given = {k: v for k, v in flags.items() if v is not None}
    if args.target != "scan":
        if given:
            named = ", ".join(f"--scan-{k}" for k in given)
            raise ValueError(f"{named} without --target scan would do nothing")
        return None
    return ScanConfig(**given)


def _dataset_generate(args: argparse.Namespace) -> int:
    from gpat_env.data.categories import check_split
    from gpat_env.data.dataset import dataset_specs, generate_dataset
    from gpat_env.data.prepare import Scenario

    specs = dataset_specs(
        check_split(args.split),
        parse_categories(args.categories),
        args.num,
        args.seed,
        Scenario(random_pose=args.random_pose, non_exact=args.non_exact),
        scan=scan_of(args),
    )
    if args.target == "scan":
        _headless()
    index = generate_dataset(specs, args.out, workers=args.workers)
    print(f"wrote {len(specs)} samples and {index}")
    return 0


def _dataset_partnet(args: argparse.Namespace) -> int:
    import json

    from tqdm import tqdm

    from gpat_env.data.partnet import PartNetSource, read_split
    from gpat_env.data.prepare import Scenario

    source = PartNetSource.open(args.root, args.category, args.stats)
    anno_ids = read_split(args.split_file) if args.split_file else args.anno_ids.split(",")
    scenario = Scenario(random_pose=args.random_pose, non_exact=args.non_exact)
    args.out.mkdir(parents=True, exist_ok=True)
    entries: list[dict] = []
    skipped: list[str] = []
    samples = source.samples(anno_ids, scenario, seed=args.seed, skipped=skipped)
    for j, sample in enumerate(tqdm(samples, total=len(anno_ids), desc="partnet", unit="obj")):
        name = f"{j:06d}_{sample.variant.replace('/', '_')}_{scenario.name}.npz"
        sample.save(args.out / name)
        entries.append({"file": name, "category": sample.category, "split": "partnet",
                        "instance": j, "scenario": scenario.name, "variant": sample.variant,
                        "num_parts": sample.num_parts})  # fmt: skip
    index = {"format_version": 1, "samples": entries, "skipped": skipped}
    (args.out / "index.json").write_text(json.dumps(index))
    print(f"wrote {len(entries)} samples of {len(anno_ids)} objects to {args.out}")
    for reason in skipped:
        print(f"skipped {reason}")
    return 0


def _dataset_show(args: argparse.Namespace) -> int:
    from gpat_env.data.sample import load_sample
    from gpat_env.data.viz import draw_sample

    sample = load_sample(args.file)
    hidden = None
    if sample.viewpoints is not None:  # a scan: the space its cameras could not see into
        from planner.hidden import hidden_space

        hidden = hidden_space(sample.target_points, sample.viewpoints)
    print(f"wrote {draw_sample(sample, args.out, hidden=hidden)}")
    return 0


def _add_demo(commands: argparse._SubParsersAction) -> None:
    demo = commands.add_parser(
        "demo", help="the main job: plan one assembly and build it with the robot"
    )
    demo.add_argument("--out", type=Path, default=Path("out/demo"), help="output directory")
    demo.add_argument("--planner", default="gpat", help="planner (default: the shipped GPAT)")
    demo.add_argument("--categories", default="chair")
    demo.add_argument("--num-parts", default="4,8", help="LOW,HIGH parts")
    demo.add_argument("--robot", default="panda")
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--video", default="mp4", choices=["mp4", "gif", "none"])
    add_aid_flags(demo)
    demo.set_defaults(run=_demo, writes="directory")


def _demo(args: argparse.Namespace) -> int:
    """Plan one procedural assembly with the shipped planner, execute it in GPATAssembly-v0,
    write the video, a picture of the plan and the sample file, and print the metrics."""
    _headless()  # before anything imports MuJoCo
    from gpat_env.data.viz import draw_plan
    from gpat_env.evaluation.rollout import RolloutConfig, run_rollouts

    rollout = RolloutConfig(
        planner=args.planner, episodes=1, seed=args.seed, robot=args.robot,
        categories=parse_categories(args.categories), num_parts=parse_num_parts(args.num_parts),
        staging=args.staging, grasp_assist=args.grasp_assist, video=args.video,
        cameras=("work", "assembly"),  # the overview and the build up close
    )  # fmt: skip
    (args.out / "episodes.jsonl").unlink(missing_ok=True)  # a demo replaces its outputs

    def keep(sample: Any, plan: Any) -> None:  # the plan the robot builds, as it is made
        sample.save(args.out / "sample.npz")
        draw_plan(sample, plan.poses, plan.labels, args.out / "plan.png", f"{args.planner} plan")

    record = run_rollouts(rollout, args.out, on_plan=keep)[0]
    planned, executed = record["planned"], record["executed"]
    placed = sum(1 for f in record["part_failure"] if not f)
    print(f"{record['category']} with {record['num_parts']} parts, planner {args.planner}, "
          f"robot {args.robot}, simulation aids: {aids_named(args)}")  # fmt: skip
    print(f"{'':>9} {'CD x1000':>9} {'PA %':>6} {'success':>8}")
    for name, m in (("planned", planned), ("executed", executed)):
        print(f"{name:>9} {1000 * m['cd']:>9.2f} {100 * m['pa']:>6.1f} {int(m['success']):>8}")
    print(f"{placed} of {record['num_parts']} parts placed in {record['execution_time']:.1f} s "
          f"({record['sim_time']:.1f} s simulated)")  # fmt: skip
    for k, reason in enumerate(record["part_failure"]):
        if reason:
            print(f"  part {k}: {reason}")
    if "video" in record:
        print(f"video: {record['video']}")
    print(f"plan picture and sample file in {args.out}/")
    return 0


def _add_bench(commands: argparse._SubParsersAction) -> None:
    bench = commands.add_parser("bench", help="compare planners on the 8 scenarios (or --data)")
    bench.add_argument("--planners", default="oracle,opt,icp", help="comma-separated names")
    source = bench.add_mutually_exclusive_group()
    source.add_argument("--data", type=Path, help="evaluate this directory of sample files")
    source.add_argument("--num", type=int, default=20, help="samples per scenario")
    bench.add_argument("--seed", type=int, default=0, help="first instance index")
    bench.add_argument("--scenarios", help="'all' (the default) or comma-separated names; not "
                       "with --data")  # fmt: skip
    bench.add_argument("--workers", type=int, default=1, help="parallel processes")
    bench.add_argument("--option", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                       help="planner option, e.g. opt.max_evals=500 (repeatable)")  # fmt: skip
    bench.add_argument("--execute", action="store_true",
                       help="also execute each plan with the robot in GPATAssembly-v0")  # fmt: skip
    bench.add_argument("--robot", default="panda", help="robot for --execute")
    add_target_flags(bench)
    bench.add_argument("--no-hidden-parts", action="store_true",
                       help="on scans, leave the parts a plan does not use unused instead of "
                            "placing them where no camera saw (planner/hidden.py)")  # fmt: skip
    bench.add_argument("--no-scan-fit", action="store_true",
                       help="on scans, keep the planner's box poses instead of fitting them to "
                            "what the cameras saw (planner/scan_fit.py)")  # fmt: skip
    bench.add_argument("--matching", default="paper", choices=MATCHINGS,
                       help="how predicted parts are matched to the truth: the paper's least "
                            "summed part CD, or the variant that counts accurate parts "
                            "first")  # fmt: skip
    bench.add_argument("--out", type=Path, required=True, help="output directory")
    bench.set_defaults(run=_bench, writes="directory")


def parse_planner_options(items: list[str], planners: Sequence[str]) -> dict[str, dict]:
    """``["opt.max_evals=500", "oracle.icp_iterations=3"]`` -> nested dict of JSON values.

    An option for a planner outside ``planners`` (those the command runs) is refused rather
    than dropped, so that ``--option gpat.views=8`` without ``--planner gpat`` fails loudly.
    """
    import json

    options: dict[str, dict] = {}
    for item in items:
        key, sep, value = item.partition("=")
        planner, dot, name = key.partition(".")
        if not (sep and dot and planner and name):
            raise ValueError(f"planner option {item!r} must look like PLANNER.KEY=VALUE")
        try:
            parsed = json.loads(value)
        except json.JSONDecodeError:
            parsed = value
        options.setdefault(planner, {})[name] = parsed
    unknown = sorted(set(options) - set(planners))
    if unknown:
        raise ValueError(f"--option for {', '.join(unknown)}, which this command does not run "
                         f"(planners: {', '.join(planners)})")  # fmt: skip
    return options


def _bench(args: argparse.Namespace) -> int:
    from gpat_env.evaluation.benchmark import (
        BenchmarkConfig,
        format_table,
        parse_scenarios,
        run_benchmark,
    )

    planners = tuple(p.strip() for p in args.planners.split(","))  # checked by run_benchmark
    if args.data is not None and args.scenarios is not None:
        raise ValueError(f"--scenarios {args.scenarios} with --data {args.data}: a data "
                         f"directory is one scenario of its own; drop --scenarios")  # fmt: skip
    config = BenchmarkConfig(
        planners=planners,
        scenarios=parse_scenarios(args.scenarios or "all"),
        num=args.num,
        seed=args.seed,
        data_dir=None if args.data is None else str(args.data),
        planner_options=parse_planner_options(args.option, planners),
        execute=args.execute,
        execute_options={"robot": args.robot} if args.execute else {},
        matching=args.matching,
        scan=scan_of(args),
        hidden_parts=not args.no_hidden_parts,
        scan_fit=not args.no_scan_fit,
    )
    if args.target == "scan":
        _headless()
    if args.execute:
        from robots.catalog import get_robot

        get_robot(args.robot)  # an unknown name: an error listing the robots here
        _headless()
    results = run_benchmark(config, args.out, workers=args.workers)
    print(format_table(results))
    print(f"\nwrote {args.out / 'results.json'} and {args.out / 'results.md'}")
    return 0


def _headless() -> None:
    from gpat_env.data.gl import headless

    headless()


def _add_rollout(commands: argparse._SubParsersAction) -> None:
    rollout = commands.add_parser("rollout", help="plan and execute episodes, with videos")
    rollout.add_argument("--planner", default="gpat")
    rollout.add_argument("--episodes", type=int, default=3)
    rollout.add_argument("--robot", default="panda")
    rollout.add_argument("--categories", default="benchmark",
                         help="names or groups ('benchmark': the seven of the tables)")
    rollout.add_argument("--num-parts", default="2,12", help="LOW,HIGH parts per assembly")
    rollout.add_argument("--non-exact", action="store_true")
    rollout.add_argument("--random-pose", action="store_true")
    add_aid_flags(rollout)
    rollout.add_argument("--no-regrasp", action="store_true",
                         help="no regrasps (by default a part no grasp takes to its goal is "
                              "put down on other faces first)")
    rollout.add_argument("--no-suction", action="store_true",
                         help="the fingers alone (no suction cup)")
    rollout.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    rollout.add_argument("--video", default="mp4", choices=["mp4", "gif", "none"])
    rollout.add_argument("--option", action="append", default=[], metavar="PLANNER.KEY=VALUE")
    rollout.add_argument("--matching", default="paper", choices=MATCHINGS,
                         help="how built parts are matched to the truth (see gpat bench)")
    add_target_flags(rollout)
    rollout.add_argument("--out", type=Path, required=True, help="output directory")
    rollout.set_defaults(run=_rollout, writes="directory")


def add_aid_flags(parser: argparse.ArgumentParser) -> None:
    """``--staging`` and ``--grasp-assist``: the env's simulation aids, off by default."""
    parser.add_argument("--staging", default="table", choices=["table", "fixture"],
                        help="parts as they lie on the table (default), or presented upright "
                             "by a kitting fixture (an aid)")  # fmt: skip
    parser.add_argument("--grasp-assist", action="store_true",
                        help="weld a part to the hand once both fingers touch it (an aid; by "
                             "default the fingers hold it by friction alone)")  # fmt: skip


def aids_named(args: argparse.Namespace) -> str:
    """The simulation aids ``add_aid_flags``' flags turned on, named: e.g. ``"none"``."""
    aids = [a for a, on in (("kitting fixture", args.staging == "fixture"),
                            ("grasp weld", args.grasp_assist)) if on]  # fmt: skip
    return ", ".join(aids) or "none"


def parse_num_parts(text: str) -> tuple[int, int]:
    """``"2,12"`` -> ``(2, 12)``; the range itself is checked by the environment."""
    try:
        low, high = (int(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--num-parts {text!r}: expected LOW,HIGH, e.g. 2,12") from None
    return low, high


def rollout_config(args: argparse.Namespace) -> Any:
    """The :class:`~gpat_env.evaluation.rollout.RolloutConfig` of ``gpat rollout``'s flags."""
    _headless()  # before anything imports MuJoCo
    from gpat_env.evaluation.rollout import RolloutConfig

    return RolloutConfig(
        planner=args.planner,
        planner_options=parse_planner_options(args.option, [args.planner]).get(args.planner, {}),
        episodes=args.episodes, seed=args.seed, robot=args.robot,
        categories=parse_categories(args.categories), num_parts=parse_num_parts(args.num_parts),
        non_exact=bool(args.non_exact), random_pose=bool(args.random_pose),
        staging=args.staging, grasp_assist=args.grasp_assist, regrasp=not args.no_regrasp,
        suction=not args.no_suction, matching=args.matching, scan=scan_of(args),
        video=args.video,
    )  # fmt: skip


def _rollout(args: argparse.Namespace) -> int:
    _headless()  # before anything imports MuJoCo
    from gpat_env.evaluation.rollout import run_rollouts

    records = run_rollouts(rollout_config(args), args.out)
    print(f"{'seed':>4} {'category':<18} {'parts':>5} {'plan PA %':>9} {'exec PA %':>9} "
          f"{'plan SR':>7} {'exec SR':>7} {'placed':>6} {'s':>5}")  # fmt: skip
    for r in records:
        placed = sum(1 for f in r["part_failure"] if not f)
        print(f"{r['seed']:>4} {r['category']:<18} {r['num_parts']:>5} "
              f"{100 * r['planned']['pa']:>9.1f} {100 * r['executed']['pa']:>9.1f} "
              f"{int(r['planned']['success']):>7} {int(r['executed']['success']):>7} "
              f"{placed:>6} {r['execution_time']:>5.1f}")  # fmt: skip
    print(f"\nwrote {args.out / 'episodes.json'} and the videos in {args.out}/")
    return 0


def _add_show_plan(commands: argparse._SubParsersAction) -> None:
    show = commands.add_parser("show-plan", help="draw a planner's segmentation and posed parts")
    show.add_argument("file", type=Path, help="a sample file")
    show.add_argument("--planner", default="gpat", help="planner (default: the shipped GPAT)")
    show.add_argument("--option", action="append", default=[], metavar="PLANNER.KEY=VALUE")
    show.add_argument("--out", type=Path, required=True, help="PNG to write")
    show.set_defaults(run=_show_plan, writes="file")


def _show_plan(args: argparse.Namespace) -> int:
    from gpat_env.data.sample import load_sample
    from gpat_env.data.viz import draw_plan
    from planner.registry import load_planner
    from planner.scoring import evaluate_plan

    options = parse_planner_options(args.option, [args.planner])
    sample = load_sample(args.file)
    planner = load_planner(args.planner, **options.get(args.planner, {}))
    scores, plan = evaluate_plan(planner, sample)
    title = (f"{args.planner} on {args.file.name}: CD x1000 {scores['cd'] * 1000:.2f}, "
             f"PA {scores['pa'] * 100:.0f} %, success {scores['success']}")  # fmt: skip
    print(title)
    print(f"wrote {draw_plan(sample, plan.poses, plan.labels, args.out, title)}")
    return 0


def _add_train(commands: argparse._SubParsersAction) -> None:
    from dataclasses import fields

    from planner.gpat.train_config import RESUME_FREE, TrainConfig

    train = commands.add_parser(
        "train", help="train gpat, tf or reg on the training categories",
        description="A run named NAME lives in $GPAT_RUNS/NAME (default ~/.cache/gpat/runs/NAME), "
        "outside the checkout; `gpat runs` lists them.",
    )  # fmt: skip
    where = train.add_mutually_exclusive_group(required=True)
    where.add_argument("--name", help="the run's name: its directory is $GPAT_RUNS/NAME")
    where.add_argument("--out", type=Path, help="the run's directory, as a path")
    where.add_argument("--resume", metavar="NAME_OR_PATH",
                       help="continue this run exactly, with the options it started with (of "
                            f"the flags below only --{', --'.join(RESUME_FREE).replace('_', '-')} "
                            "may be given; "
                            "a path needs a /, as ./run)")  # fmt: skip
    for option in fields(TrainConfig):  # one flag per option: none can go missing
        flag = "--" + option.name.replace("_", "-")
        help_text = option.metadata["help"]
        if option.type == "bool":
            train.add_argument(flag, action="store_true", default=None, help=help_text)
            continue
        default = option.default
        shown = ",".join(default) if isinstance(default, tuple) else default
        train.add_argument(flag, type={"int": int, "float": float}.get(option.type, str),
                           default=None, choices=option.metadata["choices"],
                           help=f"{help_text} (default: {shown})")  # fmt: skip
    train.set_defaults(run=_train, writes="directory")


def _train(args: argparse.Namespace) -> int:
    from dataclasses import fields

    from planner.gpat.checkpoint import read_checkpoint
    from planner.gpat.runs import run_directory
    from planner.gpat.train import train
    from planner.gpat.train_config import TrainConfig, resumed_options

    given = {
        f.name: getattr(args, f.name)
        for f in fields(TrainConfig)
        if getattr(args, f.name) is not None
    }
    if "categories" in given:
        given["categories"] = parse_categories(given["categories"])
    if args.resume is not None:
        out = run_directory(args.resume)
        last = out / "last.pt"
        if not last.exists():
            raise FileNotFoundError(f"--resume {args.resume}: no checkpoint at {last}")
        options = resumed_options(last, read_checkpoint(last)["train_config"], **given)
        print(f"wrote {train(options, out, resume=True)}")
        return 0
    options = TrainConfig(**given)  # checked before anything is written
    out = args.out if args.out is not None else run_directory(args.name)
    if (out / "last.pt").exists():
        raise ValueError(f"{out} holds a run already (last.pt): continue it with --resume "
                         f"{args.name or str(out)}, or start another")  # fmt: skip
    print(f"wrote {train(options, out)}")
    return 0


def _add_results(commands: argparse._SubParsersAction) -> None:
    results = commands.add_parser(
        "results", help="write the tables of benchmark runs (their results.json) as markdown"
    )
    results.add_argument("runs", type=Path, nargs="+", help="gpat bench output directories")
    results.add_argument("--title", default="Results")
    results.add_argument("--out", type=Path, help="markdown file to write (default: print)")
    results.add_argument("--headline", action="store_true",
                         help="one table, a row per planner and weights of every run")  # fmt: skip
    results.add_argument("--into", type=Path, help="with --headline: write the table between "
                         "the headline markers of this file (the README)")  # fmt: skip
    results.set_defaults(run=_results, writes="file")


def _results(args: argparse.Namespace) -> int:
    from gpat_env.evaluation.benchmark import (
        headline_table,
        results_document,
        write_between_markers,
    )

    if args.into is not None and not args.headline:
        raise ValueError(f"--into {args.into}: only with --headline")
    if args.into is not None and args.out is not None:
        raise ValueError("--into and --out: give one")
    if args.into is not None:
        write_between_markers(args.into, headline_table(args.runs))
        print(f"wrote the headline table into {args.into}")
        return 0
    text = headline_table(args.runs) if args.headline else results_document(args.runs, args.title)
    if args.out is None:
        print(text)
    else:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
        print(f"wrote {args.out}")
    return 0


def _add_runs(commands: argparse._SubParsersAction) -> None:
    runs = commands.add_parser(
        "runs", help="list training runs: step, best validation PA, last checkpoint"
    )
    runs.add_argument("--root", type=Path, help="where runs live (default $GPAT_RUNS, else "
                      "~/.cache/gpat/runs)")  # fmt: skip
    runs.set_defaults(run=_runs)


def _runs(args: argparse.Namespace) -> int:
    from planner.gpat.runs import format_runs, list_runs, runs_root

    root = runs_root() if args.root is None else args.root
    print(format_runs(list_runs(root), root))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gpat", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    _add_demo(commands)
    _add_dataset(commands)
    _add_bench(commands)
    _add_rollout(commands)
    _add_show_plan(commands)
    _add_train(commands)
    _add_runs(commands)
    _add_results(commands)
    return parser


def check_output(path: Path, kind: str) -> None:
    """``--out``: a ``kind`` ("directory" or "file") this command can write, checked before
    any work (a planner loaded, an env built) so that a bad one costs nothing; a ValueError
    naming it otherwise."""
    import os

    directory = path if kind == "directory" else path.parent
    if kind == "file" and path.is_dir():
        raise ValueError(f"--out {path} is a directory; expected a file to write")
    if kind == "directory" and path.exists() and not path.is_dir():
        raise ValueError(f"--out {path} is a file; expected a directory")
    ancestor = directory
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ValueError(f"--out {path}: {ancestor} is a file, so {directory} cannot be made")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ValueError(f"--out {path}: {ancestor} is not writable")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if getattr(args, "out", None) is not None:
            check_output(args.out, args.writes)
        return args.run(args)
    except (ValueError, OSError) as error:  # a user's mistake: one line, no traceback
        print(f"gpat {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
