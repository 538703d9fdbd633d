"""The options of ``GPATAssembly-v0`` (everything ``gym.make(..., **options)`` accepts)."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from gpat_env.categories import CATEGORIES, check_split, parse_categories
from gpat_env.layout import Layout

PHYSICS_TIMESTEP = 0.002  # s: MuJoCo's step (gpat_env/scene.py); control_dt is a multiple of it

CONTROL_MODES = ("ee", "plan", "part")
CAMERAS = ("front", "overhead", "side", "work")
STAGING_ORIENTATIONS = ("assembly", "stable")
MAX_EPISODE_STEPS = 500


@dataclass(frozen=True)
class EnvConfig:
    """Options of the assembly environment; see the README's environment section.

    Sample source: the procedural generator (``categories``, ``split``, ``num_parts`` as an
    inclusive ``(low, high)`` range, ``non_exact``, ``random_pose``) or, when ``data_dir`` is
    given, the sample files of that directory. ``max_parts`` fixes the observation's padding.
    """

    robot: str = "panda"
    control_mode: str = "ee"
    categories: tuple[str, ...] = CATEGORIES
    split: str = "test"
    num_parts: tuple[int, int] = (2, 20)
    non_exact: bool = False
    random_pose: bool = False
    data_dir: str | None = None
    max_parts: int = 20
    target_points: int = 5000
    part_points: int = 1000
    ghost_points: int = 800
    control_dt: float = 0.04
    max_steps: int = MAX_EPISODE_STEPS
    max_translation: float = 0.02
    max_rotation: float = 0.1
    settle_time: float = 0.3
    cd_weight: float = 10.0
    grasp_assist: bool = True
    staging_orientation: str = "assembly"
    camera: str = "front"
    width: int = 320
    height: int = 240
    shadows: bool = False
    multisample: bool = False
    layout: Layout = field(default_factory=Layout)

    def __post_init__(self) -> None:
        from robots.arm import substeps
        from robots.catalog import get_robot

        get_robot(self.robot)  # an unknown name: an error listing the robots here
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(
                f"unknown control_mode {self.control_mode!r}; expected one of {CONTROL_MODES}"
            )
        if self.staging_orientation not in STAGING_ORIENTATIONS:
            raise ValueError(
                f"unknown staging_orientation {self.staging_orientation!r}; expected one of "
                f"{STAGING_ORIENTATIONS}"
            )
        if self.camera not in CAMERAS:
            raise ValueError(f"unknown camera {self.camera!r}; expected one of {CAMERAS}")
        object.__setattr__(self, "categories", parse_categories(self.categories))
        check_split(self.split)
        parts = self.num_parts
        if isinstance(parts, int):
            parts = (parts, parts)
        whole = all(
            isinstance(n, int | float | np.number)
            and not isinstance(n, bool)
            and float(n).is_integer()
            for n in parts
        )  # whole numbers: 3 or 3.0, not 3.7
        if not whole or len(parts) != 2 or not 2 <= parts[0] <= parts[1] <= self.max_parts:
            raise ValueError(
                f"num_parts must be an int or (low, high) with 2 <= low <= high <= max_parts "
                f"({self.max_parts}), got {self.num_parts}"
            )
        object.__setattr__(self, "num_parts", tuple(int(n) for n in parts))
        if not isinstance(self.layout, Layout):
            raise ValueError(f"layout must be a gpat_env.layout.Layout, got {self.layout!r}")
        positive = (
            "max_parts", "target_points", "part_points", "ghost_points", "control_dt",
            "max_steps", "max_translation", "max_rotation", "width", "height",
        )  # fmt: skip
        for name in positive:
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        substeps(self.control_dt, PHYSICS_TIMESTEP)  # checked before a scene is built
        for name in ("settle_time", "cd_weight"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")

    @classmethod
    def from_options(cls, options: dict) -> EnvConfig:
        """The config of ``options``; unknown keys get an error listing the valid ones."""
        valid = [f.name for f in fields(cls)]
        unknown = sorted(set(options) - set(valid))
        if unknown:
            raise ValueError(f"unknown option(s) {unknown}; valid options are {valid}")
        return cls(**options)
