"""End-to-end runs of the ``gpat`` commands."""

import json
import subprocess
import sys

import numpy as np
import pytest

from gpat_env.cli import main
from gpat_env.data.sample import load_sample


def test_import_is_light():
    code = "import sys, gpat_env; assert not {'torch', 'mujoco', 'matplotlib'} & set(sys.modules)"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_dataset_generate_and_show(tmp_path, capsys):
    out = tmp_path / "data"
    assert main(["dataset", "generate", "--split", "val", "--categories", "chair", "--num", "2",
                 "--random-pose", "--out", str(out)]) == 0  # fmt: skip
    index = json.loads((out / "index.json").read_text())
    assert len(index["samples"]) == 2
    sample = load_sample(out / index["samples"][0]["file"])
    assert sample.random_pose and sample.target_points.shape == (5000, 3)
    png = tmp_path / "s.png"
    assert main(["dataset", "show", str(out / index["samples"][0]["file"]), "--out", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_demo_plans_builds_and_prints_both_metrics(tmp_path, capsys):
    assert main(["demo", "--planner", "oracle", "--categories", "display", "--num-parts", "3,3",
                 "--seed", "3", "--video", "none", "--out", str(tmp_path)]) == 0  # fmt: skip
    lines = capsys.readouterr().out.splitlines()
    planned = next(line.split() for line in lines if line.strip().startswith("planned"))
    executed = next(line.split() for line in lines if line.strip().startswith("executed"))
    (record,) = json.loads((tmp_path / "episodes.json").read_text())
    assert float(planned[2]) == 100.0  # PA % of the oracle plan
    assert float(executed[2]) == pytest.approx(100 * record["executed"]["pa"], abs=0.05)
    assert (tmp_path / "plan.png").exists() and (tmp_path / "sample.npz").exists()


def test_bad_arguments_give_clear_errors(tmp_path, capsys):
    assert main(["dataset", "generate", "--categories", "sofa", "--out", str(tmp_path)]) == 2
    assert "unknown category 'sofa'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["dataset", "frobnicate"])
    for command, message in (
        ("dataset generate --workers -2", "workers=-2: expected an integer >= 1"),
        ("bench --num 0", "num=0: expected an integer >= 1"),
        ("bench --num 1 --workers 0", "workers=0: expected an integer >= 1"),
        ("bench --planners icp --num 1 --workers 2 --option icp.startz=1",
         "planner 'icp' has no option 'startz'; its options: explained_radius"),
        ("bench --num 1 --execute --robot ur5", "unknown robot 'ur5'; expected one of ['panda', "),
        ("rollout --episodes 0", "episodes=0: expected an integer >= 1"),
        ("rollout --num-parts 5", "--num-parts '5': expected LOW,HIGH"),
    ):  # fmt: skip
        assert main([*command.split(), "--out", str(tmp_path / "out")]) == 2
        assert message in capsys.readouterr().err
        assert not (tmp_path / "out").exists()  # refused before anything is written


def test_console_script_runs():
    result = subprocess.run(["gpat", "--help"], capture_output=True, text=True, check=True)
    assert "dataset" in result.stdout and np.char.find(result.stdout, "demo") >= 0


def test_bench_on_a_data_directory_and_show_plan(tmp_path, capsys):
    data = tmp_path / "data"
    assert main(["dataset", "generate", "--split", "test", "--categories", "table", "--num", "2",
                 "--out", str(data)]) == 0  # fmt: skip
    out = tmp_path / "bench"
    assert main(["bench", "--planners", "oracle,icp", "--data", str(data), "--option", "icp.rotations=2",
                 "--option", "icp.starts=1", "--out", str(out)]) == 0  # fmt: skip
    doc = json.loads((out / "results.json").read_text())
    assert set(doc["planners"]["oracle"]["scenarios"]) == {"data"}
    assert doc["planners"]["oracle"]["scenarios"]["data"]["n"] == 2
    assert doc["planners"]["oracle"]["scenarios"]["data"]["pa"] == 1.0
    assert "| icp |" in capsys.readouterr().out
    first = sorted(data.glob("*.npz"))[0]
    png = tmp_path / "plan.png"
    assert main(["show-plan", str(first), "--planner", "oracle", "--out", str(png)]) == 0
    assert png.stat().st_size > 10_000


def test_planner_option_syntax_is_checked(tmp_path, capsys):
    assert main(["bench", "--planners", "oracle", "--num", "1", "--option", "max_evals=3",
                 "--out", str(tmp_path)]) == 2  # fmt: skip
    assert "PLANNER.KEY=VALUE" in capsys.readouterr().err
    assert main(["bench", "--planners", "magic", "--num", "1", "--out", str(tmp_path)]) == 2
    assert "available: oracle" in capsys.readouterr().err


def test_an_option_for_a_planner_not_run_is_refused(tmp_path, capsys):
    assert main(["bench", "--planners", "oracle", "--num", "1", "--option", "gpat.views=8",
                 "--out", str(tmp_path / "bench")]) == 2  # fmt: skip
    assert "--option for gpat, which this command does not run (planners: oracle)" in (
        capsys.readouterr().err
    )
    assert not (tmp_path / "bench").exists()
    sample = tmp_path / "missing.npz"
    assert main(["show-plan", str(sample), "--planner", "oracle", "--option", "icp.starts=1",
                 "--out", str(tmp_path / "plan.png")]) == 2  # fmt: skip
    assert "--option for icp" in capsys.readouterr().err


def test_options_that_would_do_nothing_are_refused(tmp_path, capsys):
    from gpat_env.evaluation.benchmark import BenchmarkConfig

    assert main(["bench", "--data", str(tmp_path), "--scenarios", "all", "--out",
                 str(tmp_path / "out")]) == 2  # fmt: skip
    assert "--scenarios all with --data" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
    with pytest.raises(ValueError, match=r"scenarios=\('unseen_instance_canonical_exact',\) with"):
        BenchmarkConfig(planners=("oracle",), data_dir="d",
                        scenarios=("unseen_instance_canonical_exact",))  # fmt: skip


def test_a_users_mistake_is_one_line_and_exit_code_2(tmp_path, capsys):
    """Bad outputs, checkpoints and indexes: a named one-line error before any work, never a
    traceback, and nothing written."""
    import torch

    from planner.gpat.planner import shipped_checkpoint

    a_file = tmp_path / "afile"
    a_file.write_text("x")
    for argv, message in [
        (["bench", "--planners", "oracle", "--num", "1", "--out", str(a_file / "sub")],
         "afile is a file, so"),
        (["rollout", "--planner", "oracle", "--out", str(a_file)], "is a file; expected a dir"),
        (["dataset", "generate", "--num", "1", "--out", str(a_file)], "is a file; expected"),
        (["dataset", "show", str(a_file), "--out", str(tmp_path)], "is a directory; expected a"),
    ]:  # fmt: skip
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert message in err and "Traceback" not in err and err.count("\n") == 1
    payload = torch.load(shipped_checkpoint("gpat"), weights_only=True)
    broken = {
        "missing": {**payload, "model": dict(list(payload["model"].items())[1:])},
        "unknown": {**payload, "model": {**payload["model"], "extra.weight": torch.zeros(2)}},
        "nan": {**payload, "model": {k: v.float() * float("nan") if v.is_floating_point() else v
                                     for k, v in payload["model"].items()}},
        "config": {**payload, "config": {**payload["config"], "hidden": "wide"}},
    }  # fmt: skip
    messages = {"missing": "weights do not fit its config: missing", "unknown": "unknown [",
                "nan": "non-finite weights", "config": "its model config cannot be built"}  # fmt: skip
    sample = tmp_path / "s.npz"
    assert main(["dataset", "generate", "--num", "1", "--categories", "chair",
                 "--out", str(tmp_path / "d")]) == 0  # fmt: skip
    sample = next((tmp_path / "d").glob("*.npz"))
    capsys.readouterr()
    for name, content in broken.items():
        path = tmp_path / f"{name}.pt"
        torch.save(content, path)
        assert main(["show-plan", str(sample), "--planner", "gpat", "--option",
                     f"gpat.checkpoint={path}", "--out", str(tmp_path / "p.png")]) == 2  # fmt: skip
        err = capsys.readouterr().err
        assert messages[name] in err and f"{name}.pt" in err and "Traceback" not in err, err
    (tmp_path / "d" / "index.json").write_text('{"samples": [{"name": 1}]}')
    assert main(["bench", "--planners", "oracle", "--data", str(tmp_path / "d"), "--out",
                 str(tmp_path / "b")]) == 2  # fmt: skip
    assert "index.json is not a sample index (KeyError" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()


def test_results_are_written_from_the_benchmarks_json(tmp_path, capsys):
    """gpat results: each run's settings and tables, as the benchmark wrote them; a
    directory without results.json is named."""
    out = tmp_path / "bench"
    assert main(["bench", "--planners", "oracle", "--num", "1", "--scenarios",
                 "unseen_instance_canonical_exact", "--out", str(out)]) == 0  # fmt: skip
    capsys.readouterr()
    page = tmp_path / "docs" / "results.md"
    assert main(["results", str(out), "--title", "Our results", "--out", str(page)]) == 0
    text = page.read_text()
    assert text.startswith("# Our results") and "## bench" in text
    assert "planners oracle; 1 samples per scenario from seed 0; the paper's matching." in text
    assert (out / "results.md").read_text().strip() in text
    assert main(["results", str(tmp_path)]) == 2
    assert "results.json: no results.json" in capsys.readouterr().err


def _results_dir(root, name, planners, num=100):
    directory = root / name
    directory.mkdir()
    config = {"scenarios": ["unseen_instance_canonical_exact"], "num": num, "seed": 0,
              "data_dir": None, "matching": "paper", "scan": None}  # fmt: skip
    (directory / "results.json").write_text(json.dumps({"config": config, "planners": planners}))
    return directory


def test_the_headline_table_is_written_between_the_readme_markers(tmp_path):
    from gpat_env.evaluation.benchmark import HEADLINE_MARKERS

    cell = {"unseen_instance_canonical_exact": {"cd": 0.001, "pa": 0.887, "sr": 0.59}}
    general = _results_dir(tmp_path, "general", {"gpat": {
        "scenarios": cell, "weights": {"weights": "general"}}})  # fmt: skip
    oracle = _results_dir(tmp_path, "oracle", {"oracle": {"scenarios": {
        "unseen_instance_canonical_exact": {"cd": 0.0004, "pa": 1.0, "sr": 1.0}}}})  # fmt: skip
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\n{HEADLINE_MARKERS[0]}\nold\n{HEADLINE_MARKERS[1]}\n\nafter\n")
    assert main(["results", str(general), str(oracle), "--headline", "--into", str(readme)]) == 0
    text = readme.read_text()
    assert "old" not in text and text.endswith("\n\nafter\n")
    assert "| gpat (general) | 1.0 / 88.7 / 59.0 |" in text
    assert "| oracle | 0.4 / 100.0 / 100.0 |" in text
    other = _results_dir(tmp_path, "other", {"tf": {"scenarios": cell}}, num=20)
    assert main(["results", str(general), str(other), "--headline"]) == 2  # other samples
    assert main(["results", str(general), "--into", str(readme)]) == 2  # --into needs --headline
    readme.write_text("no markers\n")
    assert main(["results", str(general), "--headline", "--into", str(readme)]) == 2
    assert readme.read_text() == "no markers\n"


@pytest.mark.parametrize(
    ("flags", "expected"),
    [([], ("table", False, True, True)),
     (["--staging", "fixture", "--grasp-assist"], ("fixture", True, True, True)),
     (["--no-regrasp", "--no-suction"], ("table", False, False, False))],
)  # fmt: skip
def test_rollout_flags_turn_the_aids_on_and_the_cup_off(flags, expected, tmp_path):
    """`gpat rollout`'s aids (off by default) and hand reach its config, and its log's
    environment records them (a log is refused for episodes of another environment)."""
    from gpat_env.cli import build_parser, rollout_config

    args = build_parser().parse_args(["rollout", "--out", str(tmp_path), *flags])
    config = rollout_config(args)
    assert (config.staging, config.grasp_assist, config.regrasp, config.suction) == expected
    environment = config.environment()
    assert (environment["staging"], environment["grasp_assist"]) == expected[:2]
    assert environment["suction"] is expected[3]


@pytest.mark.parametrize(
    ("flags", "named"),
    [([], "none"), (["--grasp-assist"], "grasp weld"),
     (["--staging", "fixture", "--grasp-assist"], "kitting fixture, grasp weld")],
)  # fmt: skip
def test_the_aids_turned_on_are_named(flags, named, tmp_path):
    """What `gpat demo` and the execution benchmark print as the simulation aids."""
    from gpat_env.cli import aids_named, build_parser

    args = build_parser().parse_args(["demo", "--out", str(tmp_path), *flags])
    assert aids_named(args) == named
