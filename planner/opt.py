"""Opt: the paper's optimisation baseline, CMA-ES over all part poses at once.

Each part pose is a translation and a rotation vector (6 numbers, 6N in all). The objective is
the chamfer distance between the target and the union of posed parts, on fixed subsamples
(``target_samples`` target points, ``part_samples`` per part). The search starts with every
part canonical, the parts spread over the target by farthest point sampling, with step size
``sigma0``. It evaluates whole generations (CMA-ES's population, ``4 + floor(3 ln 6N)``
candidates) and starts no new one once ``max_evals`` objective evaluations are done or
``time_budget_s`` seconds have passed, whichever comes first: the last generation can take it
up to one population size minus one past ``max_evals`` (``info["evals"]`` is the count).
CMA-ES's own stopping criteria can end it sooner. ``sigma0`` and CMA-ES's tolerances are in
the planner's unit (:mod:`planner.scale`): an input in other units is planned on its way
there, unless ``rescale=False``.
"""

from __future__ import annotations

import time

import cma
import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from gpat_env.data.geometry import farthest_point_sample, make_pose
from planner.plan import Plan, check_count, check_inputs, is_real
from planner.scale import check_rescale, in_input_frame, to_planner_frame


def _subsample(points: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    if len(points) <= count:
        return points
    return points[np.sort(rng.choice(len(points), count, replace=False))]


def _poses(x: np.ndarray, center: np.ndarray) -> np.ndarray:
    params = x.reshape(-1, 6)
    rotations = Rotation.from_rotvec(params[:, 3:]).as_matrix()
    return np.stack(
        [make_pose(r, center + t) for r, t in zip(rotations, params[:, :3], strict=True)]
    )


class OptPlanner:
    name = "opt"
    needs_ground_truth = False

    def __init__(
        self,
        max_evals: int = 2000,
        time_budget_s: float | None = None,
        sigma0: float = 0.25,
        target_samples: int = 512,
        part_samples: int = 64,
        seed: int = 0,
        rescale: bool = True,
    ) -> None:
        max_evals = check_count(max_evals, "max_evals", 1)
        target_samples = check_count(target_samples, "target_samples", 1)
        part_samples = check_count(part_samples, "part_samples", 1)
        seed = check_count(seed, "seed", 0)
        if time_budget_s is not None and not (is_real(time_budget_s) and time_budget_s > 0):
            raise ValueError(
                f"time_budget_s={time_budget_s!r}: expected seconds > 0, or None for no limit"
            )
        if not (is_real(sigma0) and 0 < sigma0 < np.inf):
            raise ValueError(f"sigma0={sigma0!r}: expected a finite step size > 0")
        self.max_evals, self.time_budget_s, self.sigma0 = max_evals, time_budget_s, sigma0
        self.target_samples, self.part_samples, self.seed = target_samples, part_samples, seed
        self.rescale = check_rescale(rescale)

    def plan(self, target_points: np.ndarray, part_points: np.ndarray) -> Plan:
        start = time.perf_counter()
        target, parts = check_inputs(target_points, part_points)
        frame, target, parts = to_planner_frame(target, parts, self.rescale)  # planner/scale.py
        rng = np.random.default_rng(self.seed)
        target_sub = _subsample(target, self.target_samples, rng)
        parts_sub = np.stack([_subsample(p, self.part_samples, rng) for p in parts])
        center = target.mean(axis=0)
        target_tree = cKDTree(target_sub)

        def objective(x: np.ndarray) -> float:
            params = x.reshape(-1, 6)
            rotations = Rotation.from_rotvec(params[:, 3:]).as_matrix()
            posed = (
                np.einsum("nij,npj->npi", rotations, parts_sub) + (center + params[:, :3])[:, None]
            )
            union = posed.reshape(-1, 3)
            forward = target_tree.query(union)[0]
            backward = cKDTree(union).query(target_sub)[0]
            return float(np.mean(forward**2) + np.mean(backward**2))

        # start: every part canonical, spread over the target by farthest point sampling
        # (repeated in turn when there are fewer target points than parts)
        spread = farthest_point_sample(target_sub, min(len(parts), len(target_sub)))
        x0 = np.zeros((len(parts), 6))
        x0[:, :3] = target_sub[np.resize(spread, len(parts))] - center
        x0 = x0.ravel()
        options = {
            "seed": int(rng.integers(1, 2**31 - 1)),
            "verbose": -9,
            "maxfevals": self.max_evals,
        }
        strategy = cma.CMAEvolutionStrategy(x0, self.sigma0, options)
        evals = 0
        while not strategy.stop() and evals < self.max_evals:
            if self.time_budget_s is not None and time.perf_counter() - start > self.time_budget_s:
                break
            solutions = strategy.ask()
            strategy.tell(solutions, [objective(x) for x in solutions])
            evals += len(solutions)
        best = strategy.result.xbest if strategy.result.xbest is not None else x0
        poses = _poses(np.asarray(best), center)
        ms = (time.perf_counter() - start) * 1000
        # the objective in the input's units (a squared distance)
        objective = float(strategy.result.fbest) * frame.unit**2
        info = {"plan_ms": ms, "evals": evals, "objective": objective}
        return in_input_frame(Plan(poses, np.ones(len(parts), dtype=bool), None, info), frame)
