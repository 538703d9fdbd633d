"""The length unit the planners are made for, and inputs in other units brought onto it.

Samples are normalised so that the largest box extent over their parts is 1
(:mod:`gpat_env.prepare`); the learned planners were trained in those units and the baselines'
distances (``icp``'s ``explained_radius``, ``opt``'s ``sigma0``) are set in them. A planner
measures the same reference on its input, rotation-invariantly: the largest extent of any part
cloud along its own principal axes,

    r = max_i max_k ptp(P_i v_ik),   v_ik the eigenvectors of the covariance of P_i.

Over the 6000 training samples of the shipped weights' cache (3000 instances of the training
categories, exact and non-exact) r lies in 0.878-1.408: about 1 for exact parts, the library's
sizes for primitives (``python benchmarks/bench_scale.py`` measures it, and the 800 benchmark
samples, within it). An input whose r lies in :data:`REFERENCE_RANGE` is planned as given; any
other is scaled by ``1 / u`` onto the nearest end of the range, with the unit

    u = r / clip(r, low, high)     (input units per planner unit, 1 inside the range),

and the plan's translations are scaled back by ``u``. A plan of an assembly in millimetres is
then the plan of the same assembly at r = 1.41, in millimetres; scaling an input outside the
range scales its plan and changes nothing else, and an input inside it is untouched.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.plan import Plan

REFERENCE_RANGE = (0.875, 1.41)  # r of the training samples (0.878-1.408), rounded outwards


def reference_extent(parts: np.ndarray) -> float:
    """The largest extent of any of ``parts`` (N, P, 3) along its own principal axes."""
    points = np.ascontiguousarray(np.swapaxes(parts, 1, 2), dtype=float)  # (N, 3, P)
    points -= points.mean(axis=2, keepdims=True)  # reductions along contiguous memory: fast
    _, axes = np.linalg.eigh(points @ np.swapaxes(points, 1, 2))
    along = np.swapaxes(axes, 1, 2) @ points  # (N, 3, P): coordinates on the principal axes
    return float((along.max(axis=2) - along.min(axis=2)).max())


def planner_unit(parts: np.ndarray) -> float:
    """Input units per planner unit ``u`` of an input with these part clouds (N, P, 3)."""
    reference = reference_extent(parts)
    low, high = REFERENCE_RANGE
    return reference / min(max(reference, low), high)


def in_input_units(plan: Plan, unit: float) -> Plan:
    """A plan made in planner units as a plan in the input's units (translations x ``unit``),
    with the unit in its info."""
    poses = plan.poses.copy()
    poses[:, :3, 3] *= unit
    return replace(plan, poses=poses, info={**plan.info, "unit": unit})


def check_rescale(rescale: bool) -> bool:
    """A planner's ``rescale`` option: True or False, a ValueError naming it otherwise."""
    if not isinstance(rescale, bool | np.bool_):
        raise ValueError(
            f"rescale={rescale!r}: expected True (plan in the planner's unit) or False"
        )
    return bool(rescale)
