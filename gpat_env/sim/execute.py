"""A plan carried out by the robot in ``GPATAssembly-v0``: the benchmark's executor
(``gpat bench --execute``)."""

from __future__ import annotations

from typing import Any

from gpat_env.sim.pose_rows import plan_to_action

_ENVS: dict[tuple, Any] = {}


def execute_sample(
    sample: Any, plan: Any, robot: str = "panda", seed: int = 0, **options: Any
) -> dict[str, Any]:
    """Execute ``plan`` for ``sample`` in ``GPATAssembly-v0`` (``plan`` mode, spawn ``seed``;
    ``options`` are env options, ``matching`` among them); the executed ``cd``, ``pa``,
    ``success`` and the per-part failures; one env per process and settings is reused."""
    from gpat_env.sim.env import GPATAssemblyEnv

    settings = (
        robot, len(sample.target_points), sample.part_points.shape[1],
        tuple(sorted(options.items())),
    )  # fmt: skip
    if settings not in _ENVS:
        _ENVS[settings] = GPATAssemblyEnv(
            control_mode="plan", robot=robot, target_points=settings[1],
            part_points=settings[2], **options,
        )  # fmt: skip
    env = _ENVS[settings]
    env.reset(seed=seed, options={"sample": sample})
    action = plan_to_action(plan.poses, plan.used, env.config.max_parts)
    _, _, _, _, info = env.step(action)
    return {
        "cd": info["cd"],
        "pa": info["pa"],
        "success": info["success"],
        "placed": int(sum(1 for f in info["part_failure"] if not f)),
        "part_failure": info["part_failure"],
        "execution_time": env.execution_time,
    }
