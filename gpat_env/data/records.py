"""The resumable JSON-lines log that ``gpat bench`` and ``gpat rollout`` append to: one record
per line, written as each finishes, read back on a rerun to skip what is done.

A run killed mid-write leaves its last line cut short: that line is dropped with a warning
(its work runs again), while an unreadable line before the last is an error naming the file
and the line, since it cannot come from an interruption.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any


def read_records(path: Path) -> tuple[list[dict[str, Any]], str]:
    """The records of the log at ``path`` (none when it does not exist) and the text to keep
    (a last line cut short dropped, a missing final newline added)."""
    text = path.read_text() if path.exists() else ""
    if not text.strip():
        return [], ""
    lines = text.splitlines(keepends=True)
    last = max(n for n, line in enumerate(lines) if line.strip())
    records = []
    for n, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as error:
            if n < last:
                raise ValueError(
                    f"{path} line {n + 1} is not a JSON record ({error}); expected one record "
                    f"per line: mend or delete the line"
                ) from error
            print(f"warning: {path} line {n + 1} is a record cut short (an interrupted run); "
                  f"dropped, its work runs again", file=sys.stderr)  # fmt: skip
            return records, "".join(lines[:n])
        if not isinstance(record, dict):
            raise ValueError(f"{path} line {n + 1} is {type(record).__name__}, not a record "
                             f"(a JSON object): mend or delete the line")  # fmt: skip
        records.append(record)
    return records, text if text.endswith("\n") else text + "\n"


def keep_records(path: Path, kept: str) -> None:
    """Rewrite the log at ``path`` as ``kept`` (from :func:`read_records`) when it differs."""
    if path.exists() and path.read_text() != kept:
        path.write_text(kept)
