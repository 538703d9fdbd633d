"""The benchmark scripts run end to end and print their tables."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def _run(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(BENCHMARKS / script), *args],
                          capture_output=True, text=True, timeout=300)  # fmt: skip


def _benchmark(module: str):
    sys.path.insert(0, str(BENCHMARKS))
    try:
        return importlib.import_module(module)
    finally:
        sys.path.remove(str(BENCHMARKS))


def test_planning_time_rounds_give_the_spread_of_their_medians():
    done = _run("bench_planning_time.py", "--planners", "oracle", "--samples", "2", "--rounds", "3")
    assert done.returncode == 0, done.stderr
    assert "2 samples with 10 parts, 1 torch thread(s), 3 round(s)" in done.stdout
    row = next(line for line in done.stdout.splitlines() if line.startswith("| oracle |"))
    median, p90, low, high = map(float, re.findall(r"\d+\.\d+", row))
    assert 0 < median <= p90
    assert 0 < low <= median <= high


def test_planning_time_planners_take_turns(monkeypatch, capsys):
    bench = _benchmark("bench_planning_time")
    turns: list[str] = []

    class Timed:
        def __init__(self, name: str) -> None:
            self.name = name

    def plan_times(planner, samples):  # round r of planner "a" takes 10 r + 1 ms, "b" 10 r + 2
        turns.append(planner.name)
        return [10.0 * (turns.count(planner.name) - 1) + {"a": 1, "b": 2}[planner.name]] * 3

    monkeypatch.setattr(bench, "ten_part_samples", lambda count: [None] * count)
    monkeypatch.setattr(bench, "load_planner", lambda name, **options: Timed(name))
    monkeypatch.setattr(bench, "_plan_times", plan_times)
    monkeypatch.setattr(sys, "argv", ["bench", "--planners", "a,b", "--rounds", "3"])
    bench.main()
    assert turns == ["a", "b", "a", "b", "a", "b"]
    table = capsys.readouterr().out
    assert "| a | 11.0 | 21.0 | 1.0-21.0 |" in table  # 9 plans of 1, 11 and 21 ms
    assert "| b | 12.0 | 22.0 | 2.0-22.0 |" in table
    monkeypatch.setattr(sys, "argv", ["bench", "--planners", "a", "--rounds", "1"])
    turns.clear()
    bench.main()
    assert "| planner | median ms | p90 ms |\n|---|---|---|\n| a | 1.0 | 1.0 |" in (
        capsys.readouterr().out
    )


def test_planning_time_refuses_no_rounds_or_samples():
    for flag in ("--rounds", "--samples", "--threads"):
        done = _run("bench_planning_time.py", "--planners", "oracle", flag, "0")
        assert done.returncode != 0
        assert f"{flag} 0: expected at least 1" in done.stderr


@pytest.mark.parametrize(
    ("script", "flags"),
    [
        ("bench_failure_modes.py", ["--planner", "gpat"]),
        ("bench_execution.py", ["--planners", "oracle,gpat", "--out", "unused"]),
    ],
)
def test_scripts_refuse_options_of_a_planner_they_do_not_run(script, flags):
    done = _run(script, *flags, "--option", "gpat.views=2", "--option", "tf.views=2")
    assert done.returncode != 0
    assert "--option for tf, which this command does not run (planners: " in done.stderr


def test_failure_modes_on_a_data_directory(tmp_path):
    from gpat_env.data.dataset import SampleSpec, generate_dataset

    specs = [SampleSpec("display", "test", instance) for instance in (0, 1)]
    generate_dataset(specs, tmp_path / "data", progress=False)
    done = _run("bench_failure_modes.py", "--data", str(tmp_path / "data"), "--num", "2",
                "--threads", "1")  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert f"gpat on {tmp_path / 'data'}, 2 samples, PA %" in done.stdout
    row = next(line for line in done.stdout.splitlines() if line.startswith("| display | 2 |"))
    cells = [cell.strip() for cell in row.strip("|").split("|")]
    assert cells[7] == "100.0"  # a display's true segments place every part
    assert float(cells[8]) in (0.0, 50.0, 100.0)  # the plan's SR over two samples
    assert "| category | < 1 % | 1-3 % | 3-8 % | 8-20 % | >= 20 % |" in done.stdout
    # every part of both samples lands in one size bin of the pooled "all" row
    from gpat_env.data.sample import load_sample

    total = sum(load_sample(f).num_parts for f in sorted((tmp_path / "data").glob("*.npz")))
    sizes = next(line for line in done.stdout.splitlines()[::-1] if line.startswith("| all |"))
    assert sum(int(cell.split(":")[0]) for cell in sizes.split("|")[2:-1] if ":" in cell) == total
    missing = _run("bench_failure_modes.py", "--data", str(tmp_path / "none"))
    assert missing.returncode != 0 and f"--data {tmp_path / 'none'}:" in missing.stderr


def test_matched_labels_give_each_segment_the_part_it_overlaps_most():
    matched_labels = _benchmark("bench_failure_modes").matched_labels
    truth = np.array([0, 0, 0, 1, 1, 2, 2, 2])
    predicted = np.array([2, 2, 1, 0, 0, 1, 1, 1])  # segment 2 is mostly part 0, 0 is 1, 1 is 2
    np.testing.assert_array_equal(matched_labels(predicted, truth, 3), [0, 0, 2, 1, 1, 2, 2, 2])
    # one segment per part: of two segments on part 0, the smaller goes to the part left over
    predicted = np.array([0, 0, 1, 1, 1, 2, 2, 2])
    truth = np.array([0, 0, 0, 0, 0, 2, 2, 2])  # part 1 got no target points
    np.testing.assert_array_equal(matched_labels(predicted, truth, 3), [1, 1, 0, 0, 0, 2, 2, 2])
    # points of no part (-1) stay so, and count in no overlap
    predicted = np.array([1, 1, -1, -1, -1, 0, 0, 0])
    truth = np.array([0, 0, 1, 1, 1, -1, -1, 2])
    np.testing.assert_array_equal(matched_labels(predicted, truth, 3), [0, 0, -1, -1, -1, 2, 2, 2])


def test_failure_modes_tell_misnamed_segments_from_misshapen_ones():
    from gpat_env.data.dataset import SampleSpec, make_sample
    from planner.plan import Plan
    from planner.pose_estimation import PoseEstimatorConfig, estimate_poses

    bench = _benchmark("bench_failure_modes")
    sample = make_sample(SampleSpec("table", "test", 0))
    top, other = 0, int(np.flatnonzero(sample.equiv != sample.equiv[0])[0])

    class Segmenting:
        name = "segmenting"

        def __init__(self, names: np.ndarray) -> None:
            self.names = names  # the label given to each true segment

        def plan(self, target_points, part_points):
            labels = self.names[sample.target_labels]
            poses, used = estimate_poses(target_points, labels, part_points, PoseEstimatorConfig())
            return Plan(poses, used, labels)

    # the true segments, each under another part's name: misnamed, not misshapen
    seg, accurate = bench.failure_modes(sample, Segmenting(np.roll(np.arange(sample.num_parts), 1)))
    pa = {column: parts.mean() for column, parts in accurate.items()}
    assert seg < 1.0
    oracle = pa["true segments"]
    assert oracle > 0.9
    assert pa["segments"] == pa["plan"] < oracle  # the same estimate, on the wrong parts
    np.testing.assert_array_equal(accurate["segments, right parts"], accurate["true segments"])
    # two parts' points in one segment: misshapen, and no renaming mends it
    merged = np.arange(sample.num_parts)
    merged[other] = top
    _, accurate = bench.failure_modes(sample, Segmenting(merged))
    assert not accurate["segments, right parts"][other]  # its points went to the top
    assert accurate["segments, right parts"].sum() <= accurate["true segments"].sum() - 1


def test_size_bins_by_share_of_the_target_points():
    bench = _benchmark("bench_failure_modes")
    assert bench.size_names() == ["< 1", "1-3", "3-8", "8-20", ">= 20"]
    # 1000 points: part 0 has 5 (0.5 %), 1 has 10 (1 %, the edge goes up), 2 has 80 (8 %),
    # 3 has 900; part 4 none; 5 points of no part (-1) count in the total only
    labels = np.repeat([0, 1, 2, 3, -1], [5, 10, 80, 900, 5])
    np.testing.assert_array_equal(bench.size_bins(labels, 5), [0, 1, 3, 4, 0])


def _never(*args, **kwargs):
    raise AssertionError("work started before the flags were checked")


def _refused(monkeypatch, capsys, module: str, argv: list[str], work: tuple[str, ...]) -> str:
    """``module``'s main on ``argv`` exits by ``parser.error`` before any of ``work`` (the
    script's functions that make samples, caches or episodes) is called; its stderr."""
    bench = _benchmark(module)
    for name in work:
        monkeypatch.setattr(bench, name, _never)
    monkeypatch.setattr(sys, "argv", [module, *argv])
    with pytest.raises(SystemExit) as exited:
        bench.main()
    assert exited.value.code == 2
    return capsys.readouterr().err


@pytest.mark.parametrize(
    ("module", "argv", "work", "message"),
    [
        ("bench_env", ["--episodes", "0"], ("GPATAssemblyEnv",), "--episodes 0: expected at"),
        ("bench_env", ["--steps", "-1"], ("GPATAssemblyEnv",), "--steps -1: expected at least 1"),
        ("bench_env", ["--robot", "ur5"], ("GPATAssemblyEnv",), "--robot: unknown robot 'ur5'; expected one of"),
        ("bench_generation", ["--num", "0"], ("make_sample",), "--num 0: expected at least 1"),
        ("bench_training", ["--preset", "huge"], ("build_cache",), "invalid choice: 'huge'"),
        ("bench_training", ["--steps", "0"], ("build_cache",), "--steps 0: expected at least 1"),
        ("bench_training", ["--batch-size", "0"], ("build_cache",), "--batch-size 0: expected"),
        ("bench_validation", ["--views", "1,x"], ("validation_items", "limit_threads"),
         "--views 1,x: 'x' is not a valid value"),
        ("bench_validation", ["--shares", "0,2"], ("validation_items", "limit_threads"),
         r"--shares 0,2: '2' is not a valid value \(min_share=2.0: expected a value in \[0, 1\]\)"),
        ("bench_validation", ["--refine-steps", "1.5"], ("validation_items", "limit_threads"),
         "--refine-steps 1.5: '1.5' is not a valid value"),
        ("bench_validation", ["--relaxations", "0.5"], ("validation_items", "limit_threads"),
         "--relaxations 0.5: '0.5' is not a valid value"),
        ("bench_validation", ["--island-radii", "-1"], ("validation_items", "limit_threads"),
         "--island-radii -1: '-1' is not a valid value"),
        ("bench_validation", ["--max-shares", "0.5"], ("validation_items", "limit_threads"),
         "--max-shares 0.5: '0.5' is not a valid value"),
        ("bench_validation", ["--samples", "0"], ("validation_items",), "--samples 0: expected"),
        ("bench_validation", ["--threads", "0"], ("validation_items",), "--threads 0: expected"),
        ("bench_validation", ["--categories", "table"], ("validation_items",), "--categories tab"),
        ("bench_execution", ["--ten-part", "-1", "--out", "unused"], ("run_rollouts",),
         "--ten-part -1: expected at least 0"),
        ("bench_execution", ["--episodes", "0", "--out", "unused"], ("run_rollouts",),
         "--episodes 0: expected at least 1"),
        ("bench_planning_time", ["--planners", "icp", "--option", "icp.starts=0"],
         ("ten_part_samples",), "starts=0: expected an integer >= 1"),
        ("bench_scale", ["--scales", "1,-2"], ("validation_items", "make_sample"),
         "--scales 1,-2: expected finite factors > 0"),
        ("bench_scale", ["--scales", "1,x"], ("validation_items", "make_sample"),
         "--scales 1,x: expected comma-separated numbers"),
        ("bench_scale", ["--planners", "icp,nope"], ("validation_items", "make_sample"),
         "--planners icp,nope: nope: unknown planner 'nope'"),
        ("bench_scale", ["--planners", "oracle", "--threads", "0"],
         ("validation_items", "make_sample"), "--threads 0: expected at least 1"),
        ("bench_scale", ["--samples", "0"], ("validation_items", "make_sample"),
         "--samples 0: expected at least 1"),
        ("bench_scale", ["--cache", "/nonexistent"], ("validation_items", "make_sample"),
         "--cache /nonexistent: no exact/ folder"),
    ],
)  # fmt: skip
def test_scripts_refuse_bad_flags_before_any_work(monkeypatch, capsys, module, argv, work, message):
    assert re.search(message, _refused(monkeypatch, capsys, module, argv, work))


@pytest.mark.parametrize("flag", [["--seed", "0"], ["--scenario", "unseen_instance_random_exact"]])
def test_failure_modes_refuse_a_scenario_or_seed_with_data(monkeypatch, capsys, tmp_path, flag):
    work = ("load_planner", "limit_threads", "sample_files", "scenario_specs")
    err = _refused(monkeypatch, capsys, "bench_failure_modes", ["--data", str(tmp_path), *flag],
                   work)  # fmt: skip
    assert f"{flag[0]} {flag[1]}: not used with --data" in err


def test_training_refuses_bad_flags_before_making_a_cache(monkeypatch, capsys, tmp_path):
    cache = tmp_path / "cache"
    err = _refused(monkeypatch, capsys, "bench_training", ["--steps", "0", "--cache", str(cache)],
                   ())  # fmt: skip
    assert "--steps 0: expected at least 1" in err and not cache.exists()


def test_env_table_reads_substeps_and_timestep_from_the_env(monkeypatch, capsys):
    bench = _benchmark("bench_env")

    class Env:  # a scene with 0.005 s physics steps, 8 per control step
        def __init__(self, **kwargs) -> None:
            self.arm = type("Arm", (), {"substeps": 8})()
            self.model = type("Model", (), {"opt": type("Opt", (), {"timestep": 0.005})()})()

        def close(self) -> None:
            pass

    times = {"reset": 1.0, "physics": 0.001, "ik": 0.001, "env": 0.01, "overhead": 1.5,
             "r240": 0.01, "r480": 0.02}  # fmt: skip
    monkeypatch.setattr(bench, "GPATAssemblyEnv", Env)
    monkeypatch.setattr(bench, "measure_episode", lambda env, seed, rng, steps: times)
    monkeypatch.setattr(sys, "argv", ["bench_env", "--episodes", "1"])
    bench.main()
    table = capsys.readouterr().out
    assert "| env steps/s (`ee`, 8 substeps) | 100 |" in table
    assert "| physics real-time factor | 5.0x |" in table  # 0.005 s simulated in 1 ms


def test_validation_against_a_second_checkpoint_gives_paired_differences(tmp_path):
    """The shipped gpat against itself differs by exactly 0 on every sample; against a
    checkpoint of other weights the PA difference is the difference of the two PA columns."""
    import torch

    from planner.gpat.checkpoint import load_model, save_checkpoint
    from planner.gpat.planner import shipped_checkpoint

    shipped = str(shipped_checkpoint("gpat"))
    flags = ["--samples", "4", "--shares", "0.5", "--max-shares", "6", "--refine-steps", "0"]
    done = _run("bench_validation.py", *flags, "--against", shipped)
    assert done.returncode == 0, done.stderr
    row = done.stdout.strip().splitlines()[-1].split("|")[1:-1]
    assert row[7] == row[10] and row[8] == row[11]  # PA and SR of the two
    assert row[12].strip() == row[13].strip() == "+0.00 (+0.00 to +0.00)"
    model = load_model(shipped, "gpat", torch.device("cpu"))
    with torch.no_grad():
        model.point_head[-1].weight.mul_(-1.0)  # other weights: segments turned upside down
    save_checkpoint(tmp_path / "other.pt", model)
    done = _run("bench_validation.py", *flags, "--against", str(tmp_path / "other.pt"))
    assert done.returncode == 0, done.stderr
    row = done.stdout.strip().splitlines()[-1].split("|")[1:-1]
    mean, low, high = map(float, re.findall(r"[+-]\d+\.\d+", row[12]))
    assert mean == pytest.approx(float(row[7]) - float(row[10]), abs=0.011)
    assert low <= mean <= high and mean > 0  # the shipped weights beat the broken ones


def test_scale_table_gives_the_reference_and_plans_on_scaled_inputs():
    done = _run("bench_scale.py", "--train-instances", "3", "--bench-num", "0", "--planners",
                "gpat", "--scales", "1,1000", "--samples", "2")  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert re.search(r"\| training \| 6 \| ", done.stdout)  # 3 instances, exact and non-exact
    rows = dict(re.findall(r"\| gpat \| (\S+ \| \S+) \| [\d.]+ \| ([\d.]+) \|", done.stdout))
    assert set(rows) == {"1 | on", "1 | off", "1000 | on", "1000 | off"}
    assert rows["1 | on"] == rows["1 | off"]  # inside the training range nothing changes
    assert float(rows["1000 | on"]) > float(rows["1000 | off"])


def test_the_placement_table_counts_the_placed_parts_alone():
    """Three parts placed (errors 1, 2, 3 mm and 0.01, 0.02, 0.03 rad), one not placed (its 50
    mm never counts), one never measured: median 2 mm and 0.02 rad, the 95th percentile by
    the inclusive rule 2.9 mm and 0.029 rad."""
    bench = _benchmark("bench_execution")
    records = [
        {"part_failure": ["", "", "part lost in transit"],
         "part_position_error": [0.001, 0.002, 0.05], "part_angle_error": [0.01, 0.02, 0.5]},
        {"part_failure": ["", ""], "part_position_error": [0.003, None],
         "part_angle_error": [0.03, None]},
    ]  # fmt: skip
    cells = bench.placement_row("oracle", records).strip("| ").split(" | ")
    assert cells[:2] == ["oracle", "3"]
    assert [float(c) for c in cells[2:]] == pytest.approx(
        [2.0, 2.9, np.degrees(0.02), np.degrees(0.029)], abs=0.006
    )
    assert bench.placement_row("oracle", [{"part_failure": ["x"], "part_position_error": [0.1],
                                           "part_angle_error": [0.1]}]) == (
        "| oracle | 0 | - | - | - | - |"
    )  # fmt: skip
