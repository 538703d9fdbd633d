"""The ``gpat`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from gpat_env.categories import TRAIN_CATEGORIES, parse_categories


def _add_dataset(commands: argparse._SubParsersAction) -> None:
    dataset = commands.add_parser("dataset", help="generate or inspect sample files")
    sub = dataset.add_subparsers(dest="dataset_command", required=True)
    gen = sub.add_parser("generate", help="write K procedural samples and an index.json")
    gen.add_argument("--split", default="train", help="train, val or test")
    gen.add_argument("--categories", default=",".join(TRAIN_CATEGORIES),
                     help="comma-separated categories, or train / held_out / all")  # fmt: skip
    gen.add_argument("--num", type=int, default=10, help="number of samples")
    gen.add_argument("--seed", type=int, default=0, help="first instance index of each category")
    gen.add_argument("--random-pose", action="store_true", help="rotate targets on SO(3)")
    gen.add_argument("--non-exact", action="store_true", help="replace parts by primitives")
    gen.add_argument("--workers", type=int, default=1, help="parallel processes")
    gen.add_argument("--out", type=Path, required=True, help="output directory")
    gen.set_defaults(run=_dataset_generate)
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
    partnet.set_defaults(run=_dataset_partnet)
    show = sub.add_parser("show", help="draw a sample: target by part label beside the parts")
    show.add_argument("file", type=Path)
    show.add_argument("--out", type=Path, required=True, help="PNG to write")
    show.set_defaults(run=_dataset_show)


def _dataset_generate(args: argparse.Namespace) -> int:
    from gpat_env.categories import check_split
    from gpat_env.dataset import dataset_specs, generate_dataset
    from gpat_env.prepare import Scenario

    specs = dataset_specs(
        check_split(args.split),
        parse_categories(args.categories),
        args.num,
        args.seed,
        Scenario(random_pose=args.random_pose, non_exact=args.non_exact),
    )
    index = generate_dataset(specs, args.out, workers=args.workers)
    print(f"wrote {len(specs)} samples and {index}")
    return 0


def _dataset_partnet(args: argparse.Namespace) -> int:
    import json

    from tqdm import tqdm

    from gpat_env.partnet import PartNetSource, read_split
    from gpat_env.prepare import Scenario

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
    from gpat_env.sample import load_sample
    from gpat_env.viz import draw_sample

    print(f"wrote {draw_sample(load_sample(args.file), args.out)}")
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
    demo.set_defaults(run=_demo)


def _demo(args: argparse.Namespace) -> int:
    """Plan one procedural assembly with the shipped planner, execute it in GPATAssembly-v0,
    write the video, a picture of the plan and the sample file, and print the metrics."""
    from gpat_env.viz import draw_plan

    rollout = argparse.Namespace(
        planner=args.planner, episodes=1, robot=args.robot, categories=args.categories,
        num_parts=args.num_parts, non_exact=False, random_pose=False, staging="assembly",
        seed=args.seed, video=args.video, option=[], out=args.out,
    )  # fmt: skip
    (args.out / "episodes.jsonl").unlink(missing_ok=True)  # a demo replaces its outputs

    def keep(sample: Any, plan: Any) -> None:  # the plan the robot builds, as it is made
        sample.save(args.out / "sample.npz")
        draw_plan(sample, plan.poses, plan.labels, args.out / "plan.png", f"{args.planner} plan")

    record = run_rollouts(rollout, on_plan=keep)[0]
    planned, executed = record["planned"], record["executed"]
    placed = sum(1 for f in record["part_failure"] if not f)
    print(f"{record['category']} with {record['num_parts']} parts, planner {args.planner}, "
          f"robot {args.robot}")  # fmt: skip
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
    bench.add_argument("--scenarios", default="all", help="'all' or comma-separated names")
    bench.add_argument("--workers", type=int, default=1, help="parallel processes")
    bench.add_argument("--option", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                       help="planner option, e.g. opt.max_evals=500 (repeatable)")  # fmt: skip
    bench.add_argument("--execute", action="store_true",
                       help="also execute each plan with the robot in GPATAssembly-v0")  # fmt: skip
    bench.add_argument("--robot", default="panda", help="robot for --execute")
    bench.add_argument("--out", type=Path, required=True, help="output directory")
    bench.set_defaults(run=_bench)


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
    from planner.benchmark import BenchmarkConfig, format_table, parse_scenarios, run_benchmark

    planners = tuple(p.strip() for p in args.planners.split(","))  # checked by run_benchmark
    config = BenchmarkConfig(
        planners=planners,
        scenarios=parse_scenarios(args.scenarios),
        num=args.num,
        seed=args.seed,
        data_dir=None if args.data is None else str(args.data),
        planner_options=parse_planner_options(args.option, planners),
        execute="gpat_env.rollout:execute_sample" if args.execute else None,
        execute_options={"robot": args.robot} if args.execute else {},
    )
    if args.execute:
        from robots.catalog import get_robot

        get_robot(args.robot)  # an unknown name: an error listing the robots here
        _headless()
    results = run_benchmark(config, args.out, workers=args.workers)
    print(format_table(results))
    print(f"\nwrote {args.out / 'results.json'} and {args.out / 'results.md'}")
    return 0


def _headless() -> None:
    """Render off-screen with EGL unless a display or a GL backend is set."""
    import os

    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"


def _add_rollout(commands: argparse._SubParsersAction) -> None:
    rollout = commands.add_parser("rollout", help="plan and execute episodes, with videos")
    rollout.add_argument("--planner", default="gpat")
    rollout.add_argument("--episodes", type=int, default=3)
    rollout.add_argument("--robot", default="panda")
    rollout.add_argument("--categories", default="all", help="'train', 'held_out', 'all' or names")
    rollout.add_argument("--num-parts", default="2,12", help="LOW,HIGH parts per assembly")
    rollout.add_argument("--non-exact", action="store_true")
    rollout.add_argument("--random-pose", action="store_true")
    rollout.add_argument("--staging", default="assembly", choices=["assembly", "stable"])
    rollout.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    rollout.add_argument("--video", default="mp4", choices=["mp4", "gif", "none"])
    rollout.add_argument("--option", action="append", default=[], metavar="PLANNER.KEY=VALUE")
    rollout.add_argument("--out", type=Path, required=True, help="output directory")
    rollout.set_defaults(run=_rollout)


def parse_num_parts(text: str) -> tuple[int, int]:
    """``"2,12"`` -> ``(2, 12)``; the range itself is checked by the environment."""
    try:
        low, high = (int(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--num-parts {text!r}: expected LOW,HIGH, e.g. 2,12") from None
    return low, high


def run_rollouts(
    args: argparse.Namespace, on_plan: Callable[[Any, Any], None] | None = None
) -> list[dict]:
    """Episodes ``seed .. seed + episodes - 1``; each record appended to ``episodes.jsonl`` as it
    finishes, episodes already there skipped (a killed run resumes). A log made with another
    planner, other planner options or another environment (robot, categories, part counts,
    scenario, staging) is refused before any episode runs. ``on_plan(sample, plan)``: called
    with the plan of each episode run (not of those skipped) before it is executed."""
    import json

    from gpat_env.categories import parse_categories

    _headless()
    import gymnasium as gym
    from tqdm import tqdm

    from gpat_env.rollout import run_episode
    from planner.plan import check_count
    from planner.registry import load_planner

    check_count(args.episodes, "--episodes", 1)
    low, high = parse_num_parts(args.num_parts)
    options = parse_planner_options(args.option, [args.planner]).get(args.planner, {})
    environment = {
        "robot": args.robot, "categories": list(parse_categories(args.categories)),
        "num_parts": [low, high], "non_exact": bool(args.non_exact),
        "random_pose": bool(args.random_pose), "staging": args.staging,
    }  # fmt: skip
    log = args.out / "episodes.jsonl"
    done = {}
    if log.exists():
        for line in log.read_text().splitlines():
            if line.strip():
                record = json.loads(line)
                made_with = (record["planner"], record.get("planner_options", {}))
                if made_with != (args.planner, options):
                    raise ValueError(
                        f"{log} holds episodes of planner {made_with[0]!r} with options "
                        f"{made_with[1]}, not {args.planner!r} with {options}: use another --out"
                    )
                if "environment" not in record:
                    raise ValueError(
                        f"{log} was written before rollout logs recorded their environment, so "
                        f"its episodes cannot be checked against this one: use another --out"
                    )
                if record["environment"] != environment:
                    raise ValueError(
                        f"{log} holds episodes of the environment {record['environment']}, "
                        f"not {environment}: use another --out"
                    )
                done[record["seed"]] = record
    planner = load_planner(args.planner, **options)
    env = gym.make(
        "GPATAssembly-v0", control_mode="plan", robot=args.robot, categories=args.categories,
        num_parts=(low, high), non_exact=args.non_exact, random_pose=args.random_pose,
        staging_orientation=args.staging, render_mode="rgb_array", camera="work", width=480,
        height=360,
    )  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    seeds = range(args.seed, args.seed + args.episodes)
    with log.open("a") as sink:
        for seed in tqdm(seeds, desc=f"rollout {args.planner}", unit="episode"):
            if seed in done:
                continue
            video = None if args.video == "none" else args.out / f"episode_{seed:04d}.{args.video}"
            record = run_episode(env, planner, seed, video, on_plan)
            record["planner"], record["planner_options"] = args.planner, options
            record["environment"] = environment
            done[seed] = record
            sink.write(json.dumps(record) + "\n")
            sink.flush()
    env.close()
    records = [done[s] for s in seeds]
    (args.out / "episodes.json").write_text(json.dumps(records, indent=1))
    return records


def _rollout(args: argparse.Namespace) -> int:
    records = run_rollouts(args)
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
    show.set_defaults(run=_show_plan)


def _show_plan(args: argparse.Namespace) -> int:
    from gpat_env.sample import load_sample
    from gpat_env.viz import draw_plan
    from planner.benchmark import evaluate_plan
    from planner.registry import load_planner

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
    train = commands.add_parser("train", help="train gpat, tf or reg on the training categories")
    train.add_argument("--model", default="gpat", choices=("gpat", "tf", "reg"))
    train.add_argument("--preset", default="small", choices=("small", "paper"))
    train.add_argument("--out", type=Path, required=True, help="run directory")
    train.add_argument("--steps", type=int, default=3000)
    train.add_argument("--batch-size", type=int, default=8)
    train.add_argument("--lr", type=float, default=4e-4)
    train.add_argument("--lr-schedule", default="constant",
                       help="constant, or cosine: from --lr down to 0 at --steps")  # fmt: skip
    train.add_argument("--cache-instances", type=int, default=2000,
                       help="training instances cached (each exact and non-exact)")  # fmt: skip
    train.add_argument("--cache-dir", type=Path, help="shared sample cache (default OUT/cache)")
    train.add_argument("--val-every", type=int, default=250)
    train.add_argument("--val-samples", type=int, default=48)
    train.add_argument("--ckpt-every", type=int, default=100)
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--workers", type=int, default=2, help="processes generating the cache")
    train.add_argument("--loader-workers", type=int, default=0,
                       help="processes drawing augmented batches ahead of the steps (the "
                            "same batches for any number; 0: the trainer draws them)")  # fmt: skip
    train.add_argument("--resume", action="store_true", help="continue OUT/last.pt exactly")
    train.add_argument(
        "--categories",
        default="train",
        help="training categories to train and validate on, e.g. chair,lamp (default: "
        "train, all three of them)",
    )
    train.add_argument("--init", type=Path, help="start from these weights, fresh optimizer")
    train.add_argument("--stretch", type=float, default=0.0,
                       help="probability of stretching an item along the axes")  # fmt: skip
    train.add_argument("--subset", type=float, default=0.0,
                       help="probability of keeping a random subset of the parts")  # fmt: skip
    train.add_argument("--merge", type=float, default=0.0,
                       help="probability of merging two training objects into one")  # fmt: skip
    train.add_argument("--repeat", type=float, default=0.0,
                       help="probability of adding a row of copies of one part")  # fmt: skip
    train.add_argument("--scramble", type=float, default=0.0,
                       help="probability of a random new layout of the parts")  # fmt: skip
    train.add_argument("--detail", type=float, default=0.0,
                       help="probability of adding small parts on the parts' surfaces")  # fmt: skip
    train.add_argument("--part-balance", type=float, default=0.0,
                       help="loss weight of a point: its part's point count to the power -B "
                            "(0: every point alike, 1: every part alike)")  # fmt: skip
    train.add_argument("--local-shape", action="store_true",
                       help="add the local shape branch (grows an --init model)")  # fmt: skip
    train.set_defaults(run=_train)


def _train(args: argparse.Namespace) -> int:
    from planner.gpat.train import TrainConfig, train

    options = TrainConfig(
        model=args.model, preset=args.preset, steps=args.steps, batch_size=args.batch_size,
        lr=args.lr, cache_instances=args.cache_instances,
        cache_dir=None if args.cache_dir is None else str(args.cache_dir),
        val_every=args.val_every, val_samples=args.val_samples, ckpt_every=args.ckpt_every,
        seed=args.seed, workers=args.workers, loader_workers=args.loader_workers,
        init=None if args.init is None else str(args.init),
        stretch=args.stretch, subset=args.subset, merge=args.merge, repeat=args.repeat,
        scramble=args.scramble, detail=args.detail, lr_schedule=args.lr_schedule,
        part_balance=args.part_balance, categories=parse_categories(args.categories),
        local_shape=args.local_shape,
    )  # fmt: skip
    print(f"wrote {train(options, args.out, resume=args.resume)}")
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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError) as error:
        print(f"gpat {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
