"""Training runs kept outside the repository, found by name: ``gpat train --name N``,
``gpat train --resume N``, ``gpat runs``.

A run's directory is ``$GPAT_RUNS/<name>`` (``~/.cache/gpat/runs/<name>`` when the variable is
unset), so that a run outlives the checkout it was started from. Beside its checkpoints a run
keeps ``status.json``, rewritten atomically at every checkpoint: what :func:`list_runs` reads
without loading any weights.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

RUNS_VARIABLE = "GPAT_RUNS"
STATUS_FILE = "status.json"


def runs_root() -> Path:
    """Where named runs live: ``$GPAT_RUNS``, else ``~/.cache/gpat/runs``."""
    root = os.environ.get(RUNS_VARIABLE)
    return Path(root).expanduser() if root else Path.home() / ".cache" / "gpat" / "runs"


def check_run_name(name: str) -> str:
    """``name`` if it names a run directory under :func:`runs_root` (one path component);
    a ValueError naming it otherwise."""
    if not isinstance(name, str) or not name or name in (".", "..") or "/" in name or "\\" in name:
        raise ValueError(
            f"run name {name!r}: expected one path component such as 'gpat_general' "
            f"(a directory under ${RUNS_VARIABLE}); give a path with --out instead"
        )
    return name


def run_directory(name_or_path: str | Path) -> Path:
    """The directory of a run given by name (under :func:`runs_root`) or by a path (a
    :class:`~pathlib.Path`, or a string with a separator: ``./x`` for a directory ``x`` here)."""
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or os.sep in text or "/" in text:
        return Path(text).expanduser()
    return runs_root() / check_run_name(text)


@dataclass(frozen=True)
class RunStatus:
    """What ``status.json`` holds: a run's progress at its last checkpoint."""

    model: str
    step: int
    steps: int
    best_val_pa: float | None  # the best validation PA so far (None before the first)
    best_val_step: int | None
    checkpoint_time: str  # ISO 8601, UTC
    finished: bool


def write_status(
    directory: Path, model: str, step: int, steps: int, history: list[dict[str, Any]]
) -> RunStatus:
    """Write ``status.json`` atomically from the run's state and validation ``history``."""
    validated = [r for r in history if "pa" in r]
    best = max(validated, key=lambda r: r["pa"]) if validated else None
    status = RunStatus(
        model=model,
        step=step,
        steps=steps,
        best_val_pa=None if best is None else float(best["pa"]),
        best_val_step=None if best is None else int(best["step"]),
        checkpoint_time=datetime.now(timezone.utc).isoformat(timespec="seconds"),
        finished=step >= steps,
    )
    tmp = directory / (STATUS_FILE + ".tmp")
    tmp.write_text(json.dumps(asdict(status), indent=1))
    os.replace(tmp, directory / STATUS_FILE)
    return status


def read_status(directory: Path) -> RunStatus:
    """The status of the run in ``directory``; a ValueError naming the file if unreadable."""
    path = directory / STATUS_FILE
    try:
        return RunStatus(**json.loads(path.read_text()))
    except (json.JSONDecodeError, TypeError) as error:
        raise ValueError(f"{path}: not a run status ({error}); expected {STATUS_FILE} as "
                         f"gpat train writes it") from error  # fmt: skip


def list_runs(root: Path | None = None) -> dict[str, RunStatus]:
    """Every run under ``root`` (default :func:`runs_root`) that has a status, by name."""
    root = runs_root() if root is None else root
    if not root.is_dir():
        return {}
    return {
        path.parent.name: read_status(path.parent) for path in sorted(root.glob(f"*/{STATUS_FILE}"))
    }


def format_runs(runs: dict[str, RunStatus], root: Path) -> str:
    """A table of runs: name, model, step of steps, best validation PA, last checkpoint."""
    if not runs:
        return f"no runs in {root}"
    lines = [f"runs in {root}", "",
             "| run | model | step | best val PA % (step) | last checkpoint (UTC) | state |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    for name, s in runs.items():
        best = "-" if s.best_val_pa is None else f"{100 * s.best_val_pa:.1f} ({s.best_val_step})"
        state = "finished" if s.finished else "resumable"
        lines.append(f"| {name} | {s.model} | {s.step} / {s.steps} | {best} | "
                     f"{s.checkpoint_time} | {state} |")  # fmt: skip
    return "\n".join(lines)
