"""The options of ``GPATAssembly-v0`` (everything ``gym.make(..., **options)`` accepts)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, fields

import numpy as np

from gpat_env.data.categories import BENCHMARK_CATEGORIES, check_split, parse_categories
from gpat_env.data.scan import ScanConfig
from gpat_env.sim.layout import Layout

PHYSICS_TIMESTEP = 0.002  # s: MuJoCo's step (gpat_env/sim/scene.py); control_dt is a multiple of it

CONTROL_MODES = ("ee", "plan", "part")
CAMERAS = ("front", "overhead", "side", "work", "assembly")
STAGINGS = ("table", "fixture")  # parts as they lie, or presented upright (an aid)
MAX_EPISODE_STEPS = 500
_FLAGS = (
    "non_exact",
    "random_pose",
    "grasp_assist",
    "regrasp",
    "suction",
    "shadows",
    "multisample",
)
_COUNTS = ("max_parts", "target_points", "part_points", "ghost_points", "max_steps", "width",
           "height")  # fmt: skip
_LENGTHS = ("control_dt", "max_translation", "max_rotation", "settle_time", "cd_weight")
_NAMES = ("robot", "control_mode", "split", "staging", "camera", "matching",
          "target")  # fmt: skip
_GENERATOR = ("categories", "split", "non_exact", "random_pose", "target")  # the generator's
TARGETS = ("complete", "scan")


def _check_types(config: EnvConfig) -> None:
    """Each option of its type, before any value is looked at: True or False (never a string
    such as "false", which Python would take as true), whole numbers, finite reals, names."""
    for name in _FLAGS:
        value = getattr(config, name)
        if not isinstance(value, bool | np.bool_):
            raise ValueError(f"{name}={value!r}: expected True or False")
    for name in _COUNTS:
        value = getattr(config, name)
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ValueError(f"{name}={value!r}: expected a whole number (an int)")
    for name in _LENGTHS:
        value = getattr(config, name)
        real = not isinstance(value, bool) and isinstance(value, int | float | np.number)
        if not (real and math.isfinite(value)):
            raise ValueError(f"{name}={value!r}: expected a finite number")
    for name in _NAMES:
        if not isinstance(getattr(config, name), str):
            raise ValueError(f"{name}={getattr(config, name)!r}: expected a name (a string)")
    if config.data_dir is not None and not isinstance(config.data_dir, str | os.PathLike):
        raise ValueError(f"data_dir={config.data_dir!r}: expected a directory path or None")
    if config.data_dir is not None:  # the generator's options would do nothing: refused
        defaults = {f.name: f.default for f in fields(config) if f.name in _GENERATOR}
        given = [name for name, default in defaults.items() if getattr(config, name) != default]
        if given:
            raise ValueError(
                f"{', '.join(given)} with data_dir={str(config.data_dir)!r}: the generator's "
                f"options do nothing when the samples come from files; drop them or data_dir"
            )


@dataclass(frozen=True)
class EnvConfig:
    """Options of the assembly environment (docs/environment.md), grouped: the robot and
    its control, where the samples come from, what is observed, the simulation and its aids,
    scoring, rendering. Every option's type and range is checked when the config is made."""

    # the robot and its control
    robot: str = "panda"  # a name of robots.catalog (panda, jaco, ...)
    control_mode: str = "ee"  # ee (the arm driven), plan (a whole plan), part (a part a step)
    control_dt: float = 0.04  # s per env step, a whole number of physics steps
    max_steps: int = MAX_EPISODE_STEPS  # env steps before the episode is truncated
    max_translation: float = 0.02  # m the ee target moves per step at action 1
    max_rotation: float = 0.1  # rad the ee target turns per step at action 1

    # where the samples come from: the generator, or the files of data_dir
    categories: tuple[str, ...] = BENCHMARK_CATEGORIES  # names or groups (gpat_env.data.categories)
    split: str = "test"  # train, val or test instances
    num_parts: tuple[int, int] = (2, 20)  # inclusive range of part counts drawn
    non_exact: bool = False  # parts replaced by the primitive library's (the paper's recipe)
    random_pose: bool = False  # the observed target turned uniformly on SO(3)
    target: str = "complete"  # or "scan": the observed target as depth cameras see it
    scan: ScanConfig = field(default_factory=ScanConfig)  # the cameras of target="scan"
    data_dir: str | None = None  # sample files instead of the generator

    # what is observed
    max_parts: int = 20  # the observation's padding of parts
    target_points: int = 5000  # observed target points (an FPS prefix of the sample's)
    part_points: int = 1000  # points per part cloud
    ghost_points: int = 800  # points of the target's ghost shown in the scene

    # the simulation and its aids (docs/environment.md says which tables used which)
    settle_time: float = 0.3  # s the parts settle after spawning
    staging: str = "table"  # parts lying on the table on a stable facet, free bodies; or
    # "fixture": a kitting fixture presenting each part upright, held until grasped (an aid)
    grasp_assist: bool = False  # weld a part to the hand once both fingers touch it (an aid);
    # False: the fingers hold it by friction alone
    regrasp: bool = True  # a part no grasp takes to its goal is put down on other faces
    # first (robots/regrasp.py): more parts built, at many IK checks for such a part
    suction: bool = True  # a part no pinch takes is taken by the hand's vacuum cup, where the
    # robot has one (robots/suction.py; the Panda and the Jaco); False: the fingers alone
    layout: Layout = field(default_factory=Layout)  # table, work areas and scale rule

    # scoring
    cd_weight: float = 10.0  # reward = pa - cd_weight * min(cd, 1)
    matching: str = "paper"  # how built parts are matched to the truth (gpat_env.data.metrics)

    # rendering
    camera: str = "front"  # front, overhead, side, work or assembly (close on the build)
    width: int = 320  # pixels of a rendered frame
    height: int = 240
    shadows: bool = False  # off for speed
    multisample: bool = False  # off for speed

    def __post_init__(self) -> None:
        from gpat_env.data.metrics import check_matching
        from robots.arm import substeps
        from robots.catalog import get_robot

        _check_types(self)
        get_robot(self.robot)  # an unknown name: an error listing the robots here
        if self.control_mode not in CONTROL_MODES:
            raise ValueError(
                f"unknown control_mode {self.control_mode!r}; expected one of {CONTROL_MODES}"
            )
        if self.staging not in STAGINGS:
            raise ValueError(f"unknown staging {self.staging!r}; expected one of {STAGINGS}")
        check_matching(self.matching)
        if self.target not in TARGETS:
            raise ValueError(f"target={self.target!r}: expected one of {', '.join(TARGETS)}")
        if not isinstance(self.scan, ScanConfig):
            raise ValueError(f"scan={self.scan!r}: expected a gpat_env.data.scan.ScanConfig")
        if self.target != "scan" and self.scan != ScanConfig():
            raise ValueError(f"scan={self.scan!r} with target={self.target!r} would do nothing; "
                             f"give target='scan'")  # fmt: skip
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
            raise ValueError(f"layout must be a gpat_env.sim.layout.Layout, got {self.layout!r}")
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
