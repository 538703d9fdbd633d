"""The benchmark scripts run end to end and print their tables."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def _run(script: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(BENCHMARKS / script), *args],
                          capture_output=True, text=True, timeout=300)  # fmt: skip


def test_planning_time_rounds_give_the_spread_of_their_medians():
    done = _run("bench_planning_time.py", "--planners", "oracle", "--samples", "2", "--rounds", "3")
    assert done.returncode == 0, done.stderr
    assert "2 samples with 10 parts, 1 torch thread(s), 3 round(s)" in done.stdout
    row = next(line for line in done.stdout.splitlines() if line.startswith("| oracle |"))
    median, p90, low, high = map(float, re.findall(r"\d+\.\d+", row))
    assert 0 < median <= p90
    assert 0 < low <= median <= high  # the median of all plans lies within the rounds' medians


def test_planning_time_refuses_no_rounds():
    done = _run("bench_planning_time.py", "--planners", "oracle", "--rounds", "0")
    assert done.returncode != 0
    assert "--rounds 0: expected at least 1" in done.stderr
