"""Opt: the paper's optimisation baseline, CMA-ES over all part poses at once.

Each part pose is a translation and a rotation vector (6 numbers, 6N in all). The objective is
the chamfer distance between the target and the union of posed parts, on fixed subsamples
(``target_samples`` target points, ``part_samples`` per part). The search starts with every
part canonical, the parts spread over the target by farthest point sampling, with step size
``sigma0``, and stops after ``max_evals``
objective evaluations or ``time_budget_s`` seconds, whichever comes first.
"""

from __future__ import annotations

import time

import cma
import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from gpat_env.geometry import farthest_point_sample, make_pose
from planner.plan import Plan, check_inputs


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
    ) -> None:
        if max_evals < 1:
            raise ValueError(f"max_evals must be >= 1, got {max_evals}")
        self.max_evals, self.time_budget_s, self.sigma0 = max_evals, time_budget_s, sigma0
        self.target_samples, self.part_samples, self.seed = target_samples, part_samples, seed

    def plan(self, target_points: np.ndarray, part_points: np.ndarray) -> Plan:
        start = time.perf_counter()
        target, parts = check_inputs(target_points, part_points)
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
        x0 = np.zeros((len(parts), 6))
        x0[:, :3] = target_sub[farthest_point_sample(target_sub, len(parts))] - center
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
        info = {"plan_ms": ms, "evals": evals, "objective": float(strategy.result.fbest)}
        return Plan(poses, np.ones(len(parts), dtype=bool), None, info)
