"""Training runs outside the checkout: named runs, wall-clock checkpoints, resume after a kill,
the run list (planner/gpat/runs.py, gpat train --name / --resume, gpat runs)."""

import json
import os
import subprocess
import sys
import time
from dataclasses import fields
from pathlib import Path

import pytest
import torch

from gpat_env.cli import build_parser, main
from planner.gpat.checkpoint import read_checkpoint
from planner.gpat.runs import (
    RunStatus,
    format_runs,
    list_runs,
    read_status,
    run_directory,
    runs_root,
    write_status,
)
from planner.gpat.train_config import TrainConfig, resumed_options


def _tiny(cache: Path, steps: int) -> list[str]:
    return ["--steps", str(steps), "--batch-size", "2", "--lr", "1e-3", "--cache-instances", "2",
            "--cache-dir", str(cache), "--val-every", "100", "--val-samples", "2",
            "--workers", "1"]  # fmt: skip


def test_runs_live_under_gpat_runs_or_the_users_cache(monkeypatch, tmp_path):
    monkeypatch.delenv("GPAT_RUNS", raising=False)
    assert runs_root() == Path.home() / ".cache" / "gpat" / "runs"
    monkeypatch.setenv("GPAT_RUNS", str(tmp_path))
    assert runs_root() == tmp_path
    assert run_directory("general") == tmp_path / "general"
    assert run_directory("./general") == Path("general")  # a path, not a name
    assert run_directory(tmp_path / "x") == tmp_path / "x"
    for bad in ("", "..", "a\\b"):
        with pytest.raises(ValueError, match="expected one path component"):
            run_directory(bad)


def test_the_status_records_the_best_validation_and_the_list_reads_it(tmp_path):
    run = tmp_path / "a"
    run.mkdir()
    history = [{"step": 100, "loss": 1.0, "pa": 0.4}, {"step": 200, "loss": 0.9},
               {"step": 300, "loss": 0.8, "pa": 0.55}, {"step": 400, "loss": 0.7, "pa": 0.5}]  # fmt: skip
    status = write_status(run, "gpat", 450, 1000, history)
    assert (status.best_val_pa, status.best_val_step, status.finished) == (0.55, 300, False)
    assert read_status(run) == status and list_runs(tmp_path) == {"a": status}
    table = format_runs(list_runs(tmp_path), tmp_path)
    assert "| a | gpat | 450 / 1000 | 55.0 (300) |" in table and "resumable" in table
    assert list_runs(tmp_path / "none") == {}
    assert "no runs in" in format_runs({}, tmp_path)
    (run / "status.json").write_text("{")
    with pytest.raises(ValueError, match=r"a/status.json: not a run status"):
        list_runs(tmp_path)


def test_every_training_option_is_a_flag_with_help():
    train = build_parser()._subparsers._group_actions[0].choices["train"]
    flags = {a.dest: a for a in train._actions}
    for option in fields(TrainConfig):
        assert option.name in flags, option.name
        assert flags[option.name].help and option.metadata["help"] in flags[option.name].help


@pytest.mark.parametrize("minutes", [0, -1.0, 10.5, float("nan"), True])
def test_checkpoint_minutes_are_at_most_ten(minutes):
    with pytest.raises(ValueError, match=r"ckpt_minutes=.*: expected minutes in \(0, 10\]"):
        TrainConfig(ckpt_minutes=minutes)


def test_a_resume_keeps_the_runs_options_but_the_free_ones(tmp_path):
    saved = {**TrainConfig(steps=10, lr=1e-3, categories=("chair",)).__dict__}
    saved["categories"] = list(saved["categories"])  # as a checkpoint stores it
    options = resumed_options(tmp_path / "last.pt", saved, steps=20, loader_workers=2)
    assert (options.steps, options.loader_workers, options.lr) == (20, 2, 1e-3)
    assert options.categories == ("chair",)
    with pytest.raises(ValueError, match=r"--resume: lr, seed would change the run"):
        resumed_options(tmp_path / "last.pt", saved, lr=1.0, seed=3)
    with pytest.raises(ValueError, match=r"has options this code does not know: \['warp'\]"):
        resumed_options(tmp_path / "last.pt", {**saved, "warp": 1})


def test_a_killed_run_resumes_by_name_to_the_uninterrupted_weights(tmp_path, monkeypatch):
    """``gpat train --name killed`` is killed (SIGKILL) after a wall-clock checkpoint (every
    step here, ckpt_every far off); ``gpat train --resume killed`` ends on the weights of the
    same run made in one go, bit for bit. Both runs live under $GPAT_RUNS, found by name."""
    runs, cache = tmp_path / "runs", tmp_path / "cache"
    monkeypatch.setenv("GPAT_RUNS", str(runs))
    env = {**os.environ, "GPAT_RUNS": str(runs), "OMP_NUM_THREADS": "1"}
    flags = [*_tiny(cache, 14), "--ckpt-every", "1000", "--ckpt-minutes", "0.001"]
    gpat = [sys.executable, "-m", "gpat_env.cli", "train"]

    def run(*args: str) -> None:
        done = subprocess.run([*gpat, *args], env=env, capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]

    run("--name", "whole", *flags)  # builds the cache too
    killed = subprocess.Popen([*gpat, "--name", "killed", *flags], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    status, deadline = runs / "killed" / "status.json", time.monotonic() + 240
    while not (status.exists() and json.loads(status.read_text())["step"] >= 3):
        assert killed.poll() is None and time.monotonic() < deadline
        time.sleep(0.01)
    killed.kill()
    killed.wait()
    stopped = read_status(runs / "killed")
    assert 3 <= stopped.step < 14 and not stopped.finished  # checkpointed by the clock alone
    assert main(["runs"]) == 0
    run("--resume", "killed")
    a, b = (
        read_checkpoint(runs / name / "model.pt", "gpat")["model"] for name in ("whole", "killed")
    )
    assert all(torch.equal(a[key], b[key]) for key in a)
    assert read_status(runs / "killed") == RunStatus(
        **{**read_status(runs / "whole").__dict__,
           "checkpoint_time": read_status(runs / "killed").checkpoint_time}
    )  # fmt: skip


def test_the_command_line_refuses_to_overwrite_or_change_a_run(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("GPAT_RUNS", str(tmp_path / "runs"))
    assert main(["train", "--name", "r", *_tiny(tmp_path / "cache", 1)]) == 0
    capsys.readouterr()
    assert main(["train", "--name", "r", *_tiny(tmp_path / "cache", 1)]) == 2
    assert "holds a run already (last.pt): continue it with --resume r" in capsys.readouterr().err
    assert main(["train", "--resume", "r", "--lr", "0.5"]) == 2
    assert "--resume: lr would change the run" in capsys.readouterr().err
    assert main(["train", "--resume", "nothing"]) == 2
    assert "--resume nothing: no checkpoint at" in capsys.readouterr().err
    assert main(["train", "--resume", "r", "--steps", "2"]) == 0
    assert read_status(tmp_path / "runs" / "r").step == 2
    capsys.readouterr()
    assert main(["runs"]) == 0
    assert "| r | gpat | 2 / 2 |" in capsys.readouterr().out
