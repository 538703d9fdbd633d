"""Headless rendering: MuJoCo reads ``MUJOCO_GL`` when it is first imported, so a command
that renders chooses it before anything imports MuJoCo."""

from __future__ import annotations

import os


def headless() -> None:
    """Render off-screen with EGL unless a display or a GL backend is set (call before the
    first import of MuJoCo; later it changes nothing)."""
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"
