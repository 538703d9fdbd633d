"""Speed of GPATAssembly-v0 with 10-part assemblies: physics, IK, env steps, reset, rendering.

    MUJOCO_GL=egl python benchmarks/bench_env.py [--episodes 5] [--steps 100] [--robot panda]

For each episode (seeds 0, 1, ...; generator, 10 parts): the reset time (sample generation, scene
composition, spawning, settling); raw ``mj_step`` rate of the full scene; one IK solve; env
``step`` in ``ee`` mode with small random actions; render time at 240x320 and 480x640. Prints a
markdown table of medians. Overhead = time of ``env.step`` over the time it spends inside
``mj_step`` and the IK solve, measured on the same steps.
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

from gpat_env.sim.env import GPATAssemblyEnv
from robots.catalog import get_robot


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def measure_episode(
    env: GPATAssemblyEnv, seed: int, rng: np.random.Generator, steps: int
) -> dict[str, float]:
    """Median seconds of each measured operation on one episode."""
    result = {}
    start = time.perf_counter()
    env.reset(seed=seed)
    result["reset"] = time.perf_counter() - start
    actions = rng.uniform(-0.3, 0.3, size=(steps, 8)).astype(np.float32)
    actions[:, 7] = -1.0
    inner = [0.0]  # seconds spent in MuJoCo's mj_step and in the IK solve inside env.step
    step, solve = mujoco.mj_step, env.controller.solve

    def timed(fn):
        def wrapper(*args, **kwargs):
            start = time.perf_counter()
            out = fn(*args, **kwargs)
            inner[0] += time.perf_counter() - start
            return out

        return wrapper

    mujoco.mj_step, env.controller.solve = timed(step), timed(solve)
    step_times = []
    try:
        for action in actions:
            start = time.perf_counter()
            env.step(action)
            step_times.append(time.perf_counter() - start)
    finally:
        mujoco.mj_step, env.controller.solve = step, solve
    result["env"] = statistics.median(step_times)
    result["overhead"] = sum(step_times) / inner[0]
    data = mujoco.MjData(env.model)
    mujoco.mj_copyData(data, env.model, env.data)
    result["physics"] = _median_time(lambda: mujoco.mj_step(env.model, data, nstep=100), 20) / 100
    target = env.ee_target.copy()
    result["ik"] = _median_time(lambda: env.controller.solve(target, env.config.control_dt), 50)
    for key, (height, width) in (("r240", (240, 320)), ("r480", (480, 640))):
        renderer = mujoco.Renderer(env.model, height, width, max_geom=20_000)

        def frame(renderer: mujoco.Renderer = renderer) -> None:
            renderer.update_scene(env.data, camera="front")
            renderer.render()

        frame()
        result[key] = _median_time(frame, 20)
        renderer.close()
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--robot", default="panda")
    args = parser.parse_args()
    for flag, value in (("--episodes", args.episodes), ("--steps", args.steps)):
        if value < 1:
            parser.error(f"{flag} {value}: expected at least 1")
    try:
        get_robot(args.robot)
    except ValueError as error:
        parser.error(f"--robot: {error}")

    keys = ("reset", "physics", "ik", "env", "overhead", "r240", "r480")
    rows: dict[str, list[float]] = {k: [] for k in keys}
    rng = np.random.default_rng(0)
    for episode in range(args.episodes):
        env = GPATAssemblyEnv(robot=args.robot, num_parts=(10, 10), render_mode="rgb_array")
        for key, value in measure_episode(env, episode, rng, args.steps).items():
            rows[key].append(value)
        # the scene's own: physics steps per control step and the physics timestep
        substeps, timestep = env.arm.substeps, env.model.opt.timestep
        env.close()

    med = {k: statistics.median(v) for k, v in rows.items()}
    print(f"robot {args.robot}, 10 parts, {args.episodes} episodes, medians\n")
    print("| quantity | value |")
    print("|---|---|")
    print(f"| raw physics steps/s (full scene) | {1 / med['physics']:,.0f} |")
    print(f"| physics real-time factor | {timestep / med['physics']:.1f}x |")
    print(f"| IK solve (one control step) | {1e3 * med['ik']:.2f} ms |")
    print(f"| env steps/s (`ee`, {substeps} substeps) | {1 / med['env']:,.0f} |")
    print(f"| env step / (its own mj_step + IK time) | {med['overhead']:.2f}x |")
    print(f"| reset (generate, compose, spawn, settle) | {1e3 * med['reset']:.0f} ms |")
    print(f"| render 240x320 | {1e3 * med['r240']:.1f} ms |")
    print(f"| render 480x640 | {1e3 * med['r480']:.1f} ms |")


if __name__ == "__main__":
    main()
