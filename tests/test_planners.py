import json
import os
import signal
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.geometry import (
    apply_pose,
    apply_poses,
    farthest_point_sample,
    make_pose,
    random_rotation,
    sample_surface,
)
from gpat_env.data.metrics import assembly_metrics, chamfer_distance
from gpat_env.data.prepare import SampleConfig, Scenario
from gpat_env.data.shapes.primitives import box
from gpat_env.evaluation.benchmark import SCENARIOS, BenchmarkConfig, run_benchmark
from planner import Plan, available_planners, load_planner

FAST = {"opt": {"max_evals": 60}, "icp": {"rotations": 2, "starts": 1, "iterations": 3}}


def _plan(name, sample):
    planner = load_planner(name, **FAST.get(name, {}))
    kwargs = {"target_labels": sample.target_labels} if planner.needs_ground_truth else {}
    return planner.plan(sample.target_points, sample.part_points, **kwargs)


@pytest.mark.parametrize("name", ["oracle", "opt", "icp"])
def test_each_planner_runs_end_to_end(name, chair_sample):
    plan = _plan(name, chair_sample)
    n = chair_sample.num_parts
    assert isinstance(plan, Plan) and plan.poses.shape == (n, 4, 4) and plan.used.shape == (n,)
    np.testing.assert_allclose(plan.poses[:, 3], np.tile([0, 0, 0, 1.0], (n, 1)))
    for pose in plan.poses:
        np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-6)
    if plan.labels is not None:
        assert plan.labels.shape == (len(chair_sample.target_points),)
    m = assembly_metrics(chair_sample.part_points, plan.poses, chair_sample.gt_poses, chair_sample.equiv,
                         chair_sample.target_points, plan.used)  # fmt: skip
    assert 0.0 <= m["pa"] <= 1.0


def _two_boxes(rng):
    """Two well-separated boxes of different sizes, 400 surface points each, in their own
    frames; their true poses (random rotations) and the target they make."""
    sizes = [(0.6, 0.3, 0.15), (0.25, 0.12, 0.06)]
    parts = np.stack([sample_surface(box(size).mesh, 400, rng)[0] for size in sizes])
    gt = np.stack([make_pose(random_rotation(rng), t) for t in ([-0.5, 0.1, 0], [0.6, -0.2, 0.3])])
    return parts, gt, apply_poses(gt, parts).reshape(-1, 3)


def test_icp_places_two_separate_boxes_exactly(rng):
    """Each box is registered onto its own points: every part accurate, every target point
    labelled with its box. The defaults (10 iterations, 80 % of pairs kept) stop short on some
    rotations (3 of 20 seeds had a part CD above 0.01); 50 iterations on all pairs land on the
    points exactly (part CDs about 1e-32 on 20 seeds)."""
    parts, gt, target = _two_boxes(rng)
    plan = load_planner("icp", iterations=50, trim=1.0).plan(target, parts)
    m = assembly_metrics(parts, plan.poses, gt, np.array([0, 1]), target, plan.used)
    assert plan.used.all() and m["pa"] == 1.0
    assert np.all(m["part_cd"] < 0.01) and m["cd"] < 0.01
    np.testing.assert_array_equal(plan.labels, np.repeat([0, 1], 400))


def test_opt_lowers_its_objective_well_below_its_start(rng):
    """With no subsampling, opt's objective is the chamfer distance of the posed parts to the
    target; its start (the parts canonical at the target's two farthest-point seeds) is what a
    search that cannot move (``sigma0`` 1e-9) reports, and 600 evaluations end far below it
    (measured: 0.039 to 0.0016; on 5 seeds at most 0.2 of the start)."""
    parts, _, target = _two_boxes(rng)
    spread = target[farthest_point_sample(target, 2)]
    start = chamfer_distance(np.concatenate(parts + spread[:, None]), target)
    whole = {"target_samples": len(target), "part_samples": parts.shape[1]}
    still = load_planner("opt", max_evals=1, sigma0=1e-9, **whole).plan(target, parts)
    assert still.info["objective"] == pytest.approx(start, rel=1e-6)
    plan = load_planner("opt", max_evals=600, **whole).plan(target, parts)
    final = plan.info["objective"]
    assert final < 0.25 * start
    posed = apply_poses(plan.poses, parts).reshape(-1, 3)
    assert chamfer_distance(posed, target) == pytest.approx(final, rel=1e-9)


@pytest.mark.parametrize("category", ["chair", "lamp", "faucet"])
@pytest.mark.parametrize("random_pose", [False, True])
def test_oracle_is_perfect_on_exact_parts(category, random_pose):
    # the paper's 5000 target points, so that small parts (bulbs) get enough points
    config = SampleConfig(target_points=5000, part_points=200, dense_factor=4, part_dense=600)
    for instance in range(2):
        sample = make_sample(SampleSpec(category, "test", instance, Scenario(random_pose), config))
        plan = _plan("oracle", sample)
        m = assembly_metrics(sample.part_points, plan.poses, sample.gt_poses, sample.equiv,
                             sample.target_points, plan.used)  # fmt: skip
        assert m["pa"] == 1.0, (category, instance, m["part_cd"])


def test_any_number_of_parts_from_one_to_twenty(rng):
    part = rng.normal(size=(64, 3)) * [1.0, 0.5, 0.2]
    for n in (1, 20):
        parts = np.stack([part] * n)
        target = np.concatenate(parts + rng.normal(size=(n, 1, 3)))
        plan = load_planner("oracle").plan(target, parts, target_labels=np.repeat(np.arange(n), 64))
        assert plan.poses.shape == (n, 4, 4) and plan.used.all()


@pytest.mark.parametrize(
    ("target", "parts", "message"),
    [
        (np.full((50, 3), np.nan), None, "target_points contains NaN"),
        (None, "nan_part", r"part_points of parts \[1\]"),
        (None, "flat_part", r"part_points\[1\] are collinear"),
        (None, "point_part", r"part_points\[0\] are all identical"),
        (np.zeros((50, 3)), None, "identical"),
        (np.outer(np.linspace(0, 1, 50), [1, 2, 3]), None, "collinear"),
        (None, "empty", "1 to 20"),
        (None, "too_many", "1 to 20"),
        (np.zeros((50, 2)), None, r"\(M, 3\)"),
    ],
)
def test_bad_inputs_raise_clear_errors(target, parts, message, rng):
    good_target = rng.normal(size=(50, 3))
    good_parts = rng.normal(size=(2, 30, 3))
    if parts == "nan_part":
        good_parts[1, 3, 0] = np.nan
    elif parts == "flat_part":
        good_parts[1] = np.outer(np.linspace(-1, 1, 30), [0.3, 0.2, 0.1]) + 5.0
    elif parts == "point_part":
        good_parts[0] = 2.0
    elif parts == "empty":
        good_parts = good_parts[:0]
    elif parts == "too_many":
        good_parts = rng.normal(size=(21, 30, 3))
    for name in ("opt", "icp"):
        with pytest.raises(ValueError, match=message):
            load_planner(name).plan(good_target if target is None else target, good_parts)


def test_registry_errors_and_oracle_needs_labels(chair_sample):
    with pytest.raises(ValueError, match="oracle, opt, icp"):
        load_planner("magic")
    assert {"oracle", "opt", "icp"} <= set(available_planners())
    with pytest.raises(TypeError):
        load_planner("oracle").plan(chair_sample.target_points, chair_sample.part_points)
    with pytest.raises(
        ValueError, match="'oracle' has no option 'icp_iter'; its options: icp_iter"
    ):
        load_planner("oracle", icp_iter=3)
    with pytest.raises(ValueError, match="'tf' has no option 'kind', 'viewz'; its options: check"):
        load_planner("tf", viewz=8, kind="gpat")
    with pytest.raises(ValueError, match="target_labels"):
        load_planner("oracle").plan(chair_sample.target_points, chair_sample.part_points,
                                    target_labels=np.zeros(3, dtype=np.int64))  # fmt: skip


def test_benchmark_config_needs_planners_and_samples():
    with pytest.raises(ValueError, match=r"planners=\(\): expected at least one planner"):
        BenchmarkConfig(planners=())
    with pytest.raises(ValueError, match="num=0: expected an integer >= 1"):
        BenchmarkConfig(planners=("icp",), num=0)


def test_benchmark_json_schema_and_determinism(tmp_path):
    config = BenchmarkConfig(planners=("oracle", "icp"), scenarios=SCENARIOS[:2] + SCENARIOS[-1:],
                             num=2, planner_options=FAST)  # fmt: skip
    results = run_benchmark(config, tmp_path / "a", workers=1, progress=False)
    doc = json.loads((tmp_path / "a" / "results.json").read_text())
    assert set(doc["planners"]) == {"oracle", "icp"}
    for block in doc["planners"].values():
        assert set(block["scenarios"]) == set(config.scenarios)
        for scenario, cell in block["scenarios"].items():
            pair = {"paper_pair"} if scenario.startswith("unseen_category") else set()
            assert set(cell) == {"cd", "pa", "sr", "seg_acc", "plan_ms_median", "n", *pair}
            assert (
                cell["n"] == 2 and 0 <= cell["pa"] <= 1 and 0 <= cell["sr"] <= 1 and cell["cd"] >= 0
            )
            assert cell["seg_acc"] is None or 0 <= cell["seg_acc"] <= 1
    assert doc["planners"]["oracle"]["scenarios"][SCENARIOS[0]]["pa"] == 1.0
    assert "| oracle |" in (tmp_path / "a" / "results.md").read_text()
    # per category: each UI scenario's samples are a chair and a lamp, UC's a table and a display
    records = [json.loads(line) for line in (tmp_path / "a" / "samples.jsonl").open()]
    for name, block in doc["planners"].items():
        assert set(block["categories"]) == {"chair", "lamp", "table", "display"}
        for category, cell in block["categories"].items():
            mine = [r for r in records if r["planner"] == name and r["category"] == category]
            assert cell["n"] == len(mine)
            assert cell["pa"] == pytest.approx(np.mean([r["pa"] for r in mine]))
    assert "per category" in (tmp_path / "a" / "results.md").read_text()
    # the paper's pair alone: UC's samples here are a table and a display, so all of them
    for block in doc["planners"].values():
        cell = block["scenarios"][SCENARIOS[-1]]
        assert cell["paper_pair"] == {k: cell[k] for k in ("cd", "pa", "sr", "n")}
    assert "the paper's pair (table, display) alone" in (tmp_path / "a" / "results.md").read_text()
    parallel = run_benchmark(config, tmp_path / "b", workers=2, progress=False)
    for name in ("oracle", "icp"):
        for s in config.scenarios:
            a, b = (
                results["planners"][name]["scenarios"][s],
                parallel["planners"][name]["scenarios"][s],
            )
            assert {k: a[k] for k in ("cd", "pa", "sr", "seg_acc")} == {
                k: b[k] for k in ("cd", "pa", "sr", "seg_acc")
            }
    # resume: a rerun with the same settings evaluates nothing new; an added planner only itself
    records = tmp_path / "a" / "samples.jsonl"
    lines = records.read_text().count("\n")
    run_benchmark(config, tmp_path / "a", workers=1, progress=False)
    assert records.read_text().count("\n") == lines
    more = replace(config, planners=("oracle", "icp", "opt"),
                   planner_options={**FAST, "opt": {"max_evals": 30}})  # fmt: skip
    results = run_benchmark(more, tmp_path / "a", workers=1, progress=False)
    new = [json.loads(line)["planner"] for line in records.read_text().splitlines()[lines:]]
    assert set(new) == {"opt"} and len(new) == 2 * len(config.scenarios)
    assert set(results["planners"]) == {"oracle", "icp", "opt"}
    with pytest.raises(ValueError, match="other samples"):
        run_benchmark(replace(config, num=3), tmp_path / "a", workers=1, progress=False)


def test_a_parallel_benchmark_after_planning_in_the_same_process_finishes(tmp_path):
    """Workers forked from a process that has run torch's OpenMP threads hang at their first
    parallel region; the benchmark's workers are spawned. In a subprocess of this checkout,
    in a session of its own, so that a regression fails by its timeout (its hung workers
    killed with it) instead of hanging the suite."""
    script = tmp_path / "plan_then_bench.py"
    script.write_text(
        textwrap.dedent(f"""
        from gpat_env.data.dataset import SampleSpec, make_sample
        from planner import load_planner
        from gpat_env.evaluation.benchmark import SCENARIOS, BenchmarkConfig, run_benchmark

        if __name__ == "__main__":
            sample = make_sample(SampleSpec("chair", "test", 0))
            load_planner("gpat", threads=2).plan(sample.target_points, sample.part_points)
            config = BenchmarkConfig(planners=("gpat",), scenarios=SCENARIOS[:1], num=2)
            results = run_benchmark(config, {str(tmp_path / "out")!r}, workers=2, progress=False)
            print("pa", results["planners"]["gpat"]["scenarios"][SCENARIOS[0]]["pa"])
    """)
    )
    paths = [str(Path(__file__).resolve().parent.parent), os.environ.get("PYTHONPATH", "")]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path for path in paths if path)}
    child = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=env, start_new_session=True)  # fmt: skip
    try:
        out, err = child.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        os.killpg(child.pid, signal.SIGKILL)  # the script and its workers
        child.communicate()
        pytest.fail("planning, then benchmarking with two workers, did not finish in 300 s")
    assert child.returncode == 0, err
    assert float(out.split()[-1]) > 0.5  # a chair and a lamp of the unseen instances, planned


@pytest.mark.parametrize("name", ["opt", "icp"])
def test_tiny_clouds_plan_without_crashing(name, rng):
    target = rng.normal(size=(6, 3))
    parts = rng.normal(size=(2, 5, 3))
    plan = load_planner(name, **FAST.get(name, {})).plan(target, parts)
    assert plan.poses.shape == (2, 4, 4) and np.all(np.isfinite(plan.poses))


def test_the_threads_option_bounds_every_native_thread_pool():
    """``threads=1`` bounds torch and every thread pool loaded beside it (numpy's BLAS,
    pykdtree's own OpenMP runtime), in a subprocess, since the bound is process-wide; a plan
    made before the bound is the plan made after it. ``threads=2`` gives torch two and the
    others one each (planner/threads.py)."""
    script = textwrap.dedent("""
        import json, numpy as np, torch
        from threadpoolctl import threadpool_info
        from gpat_env.data.dataset import SampleSpec, make_sample
        from planner import load_planner

        sample = make_sample(SampleSpec("table", "test", 0))
        unbounded = load_planner("gpat").plan(sample.target_points, sample.part_points)
        bounded = load_planner("gpat", threads=1).plan(sample.target_points, sample.part_points)
        pools = [(i["user_api"], i["filepath"], i["num_threads"]) for i in threadpool_info()]
        one = torch.get_num_threads()
        load_planner("gpat", threads=2)
        two = [(i["filepath"], i["num_threads"]) for i in threadpool_info()]
        print(json.dumps({"torch": one, "pools": pools, "two": two,
                          "poses": [unbounded.poses.tolist(), bounded.poses.tolist()],
                          "labels": float(np.mean(unbounded.labels == bounded.labels)),
                          "torch_two": torch.get_num_threads()}))
    """)
    paths = [str(Path(__file__).resolve().parent.parent), os.environ.get("PYTHONPATH", "")]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path for path in paths if path)}
    env.pop("OMP_NUM_THREADS", None)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120, env=env)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    seen = json.loads(done.stdout.strip().splitlines()[-1])
    assert seen["torch"] == 1
    assert {api for api, _, _ in seen["pools"]} >= {"blas", "openmp"}
    assert [pool for pool in seen["pools"] if pool[2] != 1] == []
    assert seen["torch_two"] == 2
    assert sorted(n for path, n in seen["two"] if "torch" in Path(path).parts) == [2]
    others = [n for path, n in seen["two"] if "torch" not in Path(path).parts]
    assert len(others) >= 2 and set(others) == {1}  # BLAS, pykdtree's OpenMP, ...
    unbounded, bounded = np.array(seen["poses"])  # JSON round-trips float64 exactly
    assert seen["labels"] >= 0.995  # at most 0.5 % of the points labelled otherwise
    if seen["labels"] == 1.0:  # the same segments (as measured here): the same poses
        np.testing.assert_allclose(bounded, unbounded, rtol=0, atol=1e-6)


@pytest.mark.parametrize("threads", [0, -2, 1.5, True])
def test_bad_thread_counts_are_refused(threads):
    with pytest.raises(ValueError, match=f"threads={threads!r}: expected an integer >= 1"):
        load_planner("gpat", threads=threads)


def test_icp_leaves_the_parts_it_never_registers_unused(rng):
    """The target is one part of three: once it is registered nothing is left to explain, the
    greedy loop stops, and the other two are neither used nor given a pose. The registered
    part lands on its points: ICP run to convergence on all pairs (50 iterations, trim 1) from
    the 24 axis rotations; FAST's 3 iterations (part CD 0.02 to 0.05) and even the defaults
    (about 0.008) stop short from a start at a far point of the target."""
    big = rng.uniform(-0.5, 0.5, size=(200, 3)) * [1.0, 0.5, 0.25]
    small = rng.uniform(-0.1, 0.1, size=(2, 200, 3))
    parts = np.concatenate([small[:1], big[None], small[1:]])  # part 1 is the largest: first
    target = big + [0.3, -0.2, 0.1]
    converged = {"starts": 1, "iterations": 50, "trim": 1.0}
    planner = load_planner("icp", **converged, explained_radius=1.5)  # all of it explained
    plan = planner.plan(target, parts)
    assert plan.used.tolist() == [False, True, False]
    assert set(plan.labels.tolist()) == {1}
    assert chamfer_distance(apply_pose(plan.poses[1], big), target) < 1e-3  # on the target
    for k in (0, 2):  # the identity at the target's centroid
        np.testing.assert_allclose(plan.poses[k][:3, :3], np.eye(3))
        np.testing.assert_allclose(plan.poses[k][:3, 3], target.mean(axis=0))


def test_opt_evaluates_whole_generations_up_to_max_evals(chair_sample):
    plan = load_planner("opt", max_evals=30).plan(chair_sample.target_points,
                                                 chair_sample.part_points)  # fmt: skip
    popsize = 4 + int(3 * np.log(6 * chair_sample.num_parts))  # CMA-ES's default population
    assert 30 <= plan.info["evals"] < 30 + popsize and plan.info["evals"] % popsize == 0


def test_opt_spreads_more_parts_than_target_samples(rng):
    target, parts = rng.normal(size=(50, 3)), rng.normal(size=(3, 20, 3))
    plan = load_planner("opt", max_evals=10, target_samples=2).plan(target, parts)
    assert plan.poses.shape == (3, 4, 4) and np.all(np.isfinite(plan.poses))


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"planners": "icp"}, r"planners='icp': expected a tuple of planner names, e\.g\."),
        ({"planners": ("icp", "opt", "icp")}, r"planners=\('icp', 'opt', 'icp'\) names icp more"),
        ({"scenarios": SCENARIOS[0]}, r"scenarios='unseen_instance_canonical_exact': expected a"),
        ({"scenarios": ("unseen",)}, r"unknown scenario 'unseen'; expected 'all' or some of"),
        ({"scenarios": SCENARIOS[:1] * 2}, r"names unseen_instance_canonical_exact more than once"),
        ({"scenarios": ()}, r"scenarios=\(\): expected at least one scenario name"),
        ({"seed": -1}, r"seed=-1: expected an integer >= 0 \(the first instance index\)"),
        ({"execute": "gpat_env.sim.execute:execute_sample"}, r"execute='gpat_env\.sim\.execute:execute_sample': expected True or False"),
        ({"execute": 1}, r"execute=1: expected True or False"),
        ({"execute_options": {"robot": "panda"}}, r"execute_options=\{'robot': 'panda'\} without"),
    ],
)  # fmt: skip
def test_benchmark_config_refuses_bad_fields(fields, message):
    with pytest.raises(ValueError, match=message):
        BenchmarkConfig(**{"planners": ("icp",), **fields})


def test_parse_scenarios_refuses_a_scenario_given_twice():
    from gpat_env.evaluation.benchmark import parse_scenarios

    assert parse_scenarios("all") == SCENARIOS
    assert parse_scenarios(f"{SCENARIOS[1]}, {SCENARIOS[0]}") == (SCENARIOS[1], SCENARIOS[0])
    with pytest.raises(ValueError, match="more than once"):
        parse_scenarios(f"{SCENARIOS[0]},{SCENARIOS[0]}")


def test_a_failed_benchmark_writes_nothing(tmp_path):
    out = tmp_path / "out"
    missing = BenchmarkConfig(planners=("oracle",), data_dir=str(tmp_path / "none"))
    with pytest.raises(FileNotFoundError, match="is not a directory"):
        run_benchmark(missing, out, progress=False)
    bad_option = BenchmarkConfig(planners=("oracle",), planner_options={"oracle": {"x": 1}})
    with pytest.raises(ValueError, match="x"):
        run_benchmark(bad_option, out, progress=False)
    with pytest.raises(ValueError, match="workers=0: expected an integer >= 1"):
        run_benchmark(BenchmarkConfig(planners=("oracle",)), out, workers=0, progress=False)
    assert not out.exists()


def test_a_benchmark_directory_without_records_is_reused(tmp_path):
    """settings.json of other samples beside an empty samples.jsonl (a run that failed before
    its first record) holds no results: a run for other samples takes the directory over."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "settings.json").write_text('{"num": 7}')
    (out / "samples.jsonl").write_text("")
    config = BenchmarkConfig(planners=("oracle",), scenarios=SCENARIOS[:1], num=1)
    results = run_benchmark(config, out, progress=False)
    assert results["planners"]["oracle"]["scenarios"][SCENARIOS[0]]["n"] == 1
    assert json.loads((out / "settings.json").read_text())["num"] == 1
    assert len((out / "samples.jsonl").read_text().splitlines()) == 1


def test_a_benchmark_resumes_past_a_record_cut_short(tmp_path, capsys):
    out = tmp_path / "out"
    config = BenchmarkConfig(planners=("oracle",), scenarios=SCENARIOS[:1], num=2)
    run_benchmark(config, out, progress=False)
    records = out / "samples.jsonl"
    first, second = records.read_text().splitlines()
    records.write_text(first + "\n" + second[: len(second) // 2])  # a killed write
    results = run_benchmark(config, out, progress=False)
    assert "line 2 is a record cut short" in capsys.readouterr().err
    lines = records.read_text().splitlines()
    assert len(lines) == 2 and lines[0] == first
    assert [json.loads(line)["index"] for line in lines] == [0, 1]  # index 1 planned again
    assert results["planners"]["oracle"]["scenarios"][SCENARIOS[0]]["n"] == 2
    # a bad line before the last is not a cut-short write: refused, the file left as it was
    records.write_text("{not json\n" + lines[1] + "\n")
    with pytest.raises(ValueError, match=r"samples\.jsonl line 1 is not a JSON record"):
        run_benchmark(config, out, progress=False)
    assert records.read_text() == "{not json\n" + lines[1] + "\n"


def test_learned_planners_say_which_weights_plan(tmp_path, chair_sample):
    """Every table of a learned planner names its weights and their training categories; the
    paper-protocol weights load by name; a checkpoint and a name together are refused."""
    from planner.gpat.planner import shipped_checkpoint

    gpat = load_planner("gpat", weights="paper", threads=1)
    assert gpat.weights_info == {"weights": "paper", "checkpoint": "gpat_small.pt",
                                 "trained_on": ["chair", "lamp", "faucet"]}  # fmt: skip
    general = load_planner("gpat", threads=1).weights_info  # the default: general weights
    assert general["weights"] == "general" and general["checkpoint"] == "gpat_general_small.pt"
    assert {"fan", "crane", "chair"} <= set(general["trained_on"])
    assert not {"table", "display", "bed", "storage_furniture"} & set(general["trained_on"])
    assert load_planner("tf", threads=1).weights_info["weights"] == "paper"
    own = load_planner("gpat", checkpoint=str(shipped_checkpoint("gpat")), threads=1)
    assert own.weights_info["weights"] == "file" and own.weights_info["trained_on"]
    # an export of a checkpoint older than the trainer's lineage may be given it
    from planner.gpat.checkpoint import export_weights

    exported = export_weights(shipped_checkpoint("gpat"), tmp_path / "w.pt", lineage=("fan",))
    assert load_planner("gpat", checkpoint=str(exported), threads=1).weights_info[
        "trained_on"] == ["fan"]  # fmt: skip
    with pytest.raises(ValueError, match=r"weights='nope': expected one of paper, general"):
        load_planner("gpat", weights="nope")
    with pytest.raises(ValueError, match="give a checkpoint file or the name of shipped weights"):
        load_planner("gpat", checkpoint="x.pt", weights="general")
    config = BenchmarkConfig(planners=("gpat", "oracle"), scenarios=SCENARIOS[:1], num=1,
                             planner_options={"gpat": {"threads": 1, "weights": "paper"}})  # fmt: skip
    doc = run_benchmark(config, tmp_path, progress=False)
    assert doc["planners"]["gpat"]["weights"]["checkpoint"] == "gpat_small.pt"
    assert "weights" not in doc["planners"]["oracle"]
    assert "weights: gpat gpat_small.pt (trained on chair, lamp, faucet)" in (
        tmp_path / "results.md"
    ).read_text()
    # records are keyed by the weights' file and hash: other weights are planned anew
    records = [json.loads(line) for line in (tmp_path / "samples.jsonl").open()]
    assert "gpat_small.pt:" in next(r["options"] for r in records if r["planner"] == "gpat")
    other = replace(config, planner_options={"gpat": {"threads": 1}})  # the general default
    doc = run_benchmark(other, tmp_path, progress=False)
    assert doc["planners"]["gpat"]["weights"]["checkpoint"] == "gpat_general_small.pt"
    assert len((tmp_path / "samples.jsonl").read_text().splitlines()) == 3


def test_a_data_directory_whose_files_changed_is_planned_anew(tmp_path):
    """Records are tied to their file's content: regenerated files are planned again and the
    results hold the current files only (a removed file leaves the count)."""
    from gpat_env.data.dataset import dataset_specs, generate_dataset

    data, out = tmp_path / "data", tmp_path / "out"
    small = SampleConfig(target_points=600, part_points=100, part_dense=400)
    displays = dataset_specs("test", ("display",), 2, 0, Scenario(), small)
    generate_dataset(displays, data, workers=1)
    config = BenchmarkConfig(planners=("oracle",), data_dir=str(data))
    first = run_benchmark(config, out, progress=False)
    assert set(first["planners"]["oracle"]["categories"]) == {"display"}
    for path in data.iterdir():
        path.unlink()
    tables = dataset_specs("test", ("table",), 2, 0, Scenario(non_exact=True), small)
    generate_dataset(tables, data, workers=1)
    second = run_benchmark(config, out, progress=False)
    assert set(second["planners"]["oracle"]["categories"]) == {"table"}
    records = [json.loads(line) for line in (out / "samples.jsonl").read_text().splitlines()]
    assert len(records) == 4 and len({r["sample"] for r in records}) == 4
    index = json.loads((data / "index.json").read_text())
    index["samples"] = index["samples"][:1]
    (data / "index.json").write_text(json.dumps(index))
    third = run_benchmark(config, out, progress=False)
    assert third["planners"]["oracle"]["scenarios"]["data"]["n"] == 1
    assert len((out / "samples.jsonl").read_text().splitlines()) == 4  # nothing planned


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    st.sampled_from(["target", "parts"]),
    st.one_of(
        st.tuples(st.integers(0, 4), st.integers(0, 5)),  # 2-D shapes
        st.tuples(st.integers(0, 3), st.integers(0, 5), st.integers(0, 4)),  # 3-D shapes
    ),
    st.sampled_from([np.float64, np.float32, np.int64]),
    st.sampled_from([None, np.nan, np.inf, -np.inf]),
)
def test_planner_inputs_of_any_shape_dtype_or_value_are_refused_or_planned(which, shape, dtype,
                                                                           poison):  # fmt: skip
    """Any shape, dtype or non-finite entry of either input: a ValueError naming the input,
    or (for a valid one) a plan of one pose per part; never another exception."""
    from planner.plan import check_inputs

    rng = np.random.default_rng(0)
    good = {"target": rng.normal(size=(50, 3)), "parts": rng.normal(size=(2, 30, 3))}
    value = rng.normal(size=shape) * 3
    if poison is not None and value.size:
        value.flat[0] = poison
    good[which] = value.astype(dtype) if poison is None or dtype != np.int64 else value
    try:
        target, parts = check_inputs(good["target"], good["parts"])
    except ValueError as error:
        assert ("target_points" if which == "target" else "part_points") in str(error)
        return
    plan = load_planner("icp", rotations=1, starts=1, iterations=2).plan(target, parts)
    assert plan.poses.shape == (len(parts), 4, 4) and np.all(np.isfinite(plan.poses))
