"""The length unit and origin the planners are made for, and inputs in other units or
places brought onto them.

Samples are normalised so that the largest box extent over their parts is 1
(:mod:`gpat_env.data.prepare`); the learned planners were trained in those units and the baselines'
distances (``icp``'s ``explained_radius``, ``opt``'s ``sigma0``, ICP's and CMA-ES's tolerances)
are set in them. Part clouds come in their canonical frames (a plan's poses map each part's
frame to the target's), so a planner measures the same reference on its input as the
generator: the largest extent of any part cloud along its frame's axes,

    r = max_i max_k ptp(P_i[:, k]).

Over the 6000 training samples of the shipped weights' cache (3000 instances of the training
categories, exact and non-exact) r lies in 0.878-1.000: up to 1 for exact parts (their surface
points lie in their boxes), 0.878-0.900 for the library's primitives (``python
benchmarks/bench_scale.py`` measures it, and the 800 benchmark samples, within it). An input
whose r lies in :data:`REFERENCE_RANGE` is planned as given; any other is scaled by ``1 / u``
onto the nearest end of the range, with the unit

    u = r / clip(r, low, high)     (input units per planner unit, 1 inside the range),

and the plan's translations are scaled back by ``u``. A plan of an assembly in millimetres is
then the plan of the same assembly with its largest part extent 1, in millimetres; scaling an
input outside the range scales its plan and changes nothing else, and an input inside it is
untouched.

Samples are also centred (the target's centroid at the origin), and a planner's float32
stages (the model, the chamfer scores) lose precision far from it: a target 10^4 units away
keeps about three digits. So the target's centroid ``o`` is moved to the origin first, in
float64, and added back to the plan's translations,

    x_planner = (x - o) / u,        t = u t_planner + o,

which makes every planner's plan of a translated input the translated plan. A target
centred within :data:`ORIGIN_TOLERANCE` (every sample: their centroids are below 1e-8) is
planned where it is, bit for bit as before.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from planner.plan import Plan

REFERENCE_RANGE = (0.875, 1.0)  # r of the training samples (0.878-1.000), rounded outwards
ORIGIN_TOLERANCE = 1e-6  # planner units: a target centred this closely is not moved


@dataclass(frozen=True)
class InputFrame:
    """Where an input lies against the planners' frame: ``unit`` ``u`` (input units per
    planner unit) and ``origin`` ``o`` (input units), ``x_planner = (x - o) / u``."""

    unit: float
    origin: np.ndarray


def reference_extent(parts: np.ndarray) -> float:
    """The largest extent of any of ``parts`` (N, P, 3) along its frame's axes."""
    points = np.ascontiguousarray(np.swapaxes(parts, 1, 2))  # (N, 3, P): 25x faster reductions
    return float((points.max(axis=2) - points.min(axis=2)).max())


def planner_unit(parts: np.ndarray) -> float:
    """Input units per planner unit ``u`` of an input with these part clouds (N, P, 3)."""
    reference = reference_extent(parts)
    low, high = REFERENCE_RANGE
    return reference / min(max(reference, low), high)


def to_planner_frame(
    target: np.ndarray, parts: np.ndarray, rescale: bool = True
) -> tuple[InputFrame, np.ndarray, np.ndarray]:
    """The frame of an input (float64 target (M, 3) and parts (N, P, 3)): its unit (1 when
    not ``rescale``) and origin, and the target and parts in the planners' frame. Parts lie
    in their own canonical frames, so they are scaled only."""
    unit = planner_unit(parts) if rescale else 1.0
    origin = target.mean(axis=0)
    if np.abs(origin).max() <= ORIGIN_TOLERANCE * unit:
        origin = np.zeros(3)
    frame = InputFrame(unit, origin)
    if unit == 1.0 and not origin.any():  # as the planners want it: the input itself
        return frame, target, parts
    return frame, (target - origin) / unit, parts / unit


def in_input_frame(plan: Plan, frame: InputFrame) -> Plan:
    """A plan made in the planners' frame as a plan of the input (translations ``u t + o``),
    with the unit and origin in its info."""
    poses = plan.poses.copy()
    poses[:, :3, 3] = poses[:, :3, 3] * frame.unit + frame.origin
    info = {**plan.info, "unit": frame.unit, "origin": frame.origin.tolist()}
    return replace(plan, poses=poses, info=info)


def check_rescale(rescale: bool) -> bool:
    """A planner's ``rescale`` option: True or False, a ValueError naming it otherwise."""
    if not isinstance(rescale, bool | np.bool_):
        raise ValueError(
            f"rescale={rescale!r}: expected True (an input outside the training range is "
            "scaled onto it) or False (planned as given); true or false in --option"
        )
    return bool(rescale)
