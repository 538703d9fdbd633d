"""The learned planners ``gpat``, ``tf`` (segmenting) and ``reg`` (pose regression).

Inference on any target and parts: the target is reordered by farthest point sampling (so its
prefix is the model's token sample) and fed to the model about its centroid, as training
samples are (so a plan moves with its target: translation equivariance), parts are reduced by
FPS to the model's point count, instance slots are 0..N-1. Segmenting kinds label the tokens,
every part getting at least its share of them and none more than ``max_share`` times it
(:mod:`planner.gpat.quota`; ``min_share=0, max_share=inf`` is the plain argmax), label every
target point as its nearest token and hand the segmentation to the box pose estimator; ``reg``
returns its regressed poses directly. Each segment places its part by its main body only:
tokens in islands apart from it (``island_radius``, :mod:`planner.islands`, found on the
target's FPS prefix of ``PREFIX_POINTS``) and their points are left out of the pose estimate
(unless that leaves under ``min_points``), not of the returned segmentation. Then
``refine_steps`` joint ICP steps (:mod:`planner.refine`) move the placed parts onto the prefix
points nearest to them, each step kept only when it lowers the assembly's chamfer distance to
them (``reg``'s regressed poses are returned as they are).

With ``views = K > 1`` the target goes through the model in ``K`` fixed orientations,
instance-slot sets and farthest point samples at once, each view is placed, and each part takes
its pose from the view that lets the assembly explain the target best
(:mod:`planner.gpat.views`); the returned segmentation is that of the view whose coordinate
descent reached the lowest chamfer distance (the start view of the chosen poses).
``views = 1`` (the default) is the target as given.

Inputs in other units than the training samples' are planned in the planner's unit
(:mod:`planner.scale`: an input whose largest part extent lies outside the training range is
scaled onto it, its plan scaled back), unless ``rescale=False``.
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch

from gpat_env.data.geometry import farthest_point_sample, make_pose
from planner.gpat.checkpoint import model_of, read_checkpoint, trained_on
from planner.gpat.inference import (
    DEFAULT_ISLAND_RADIUS,
    DEFAULT_MAX_SHARE,
    DEFAULT_MIN_SHARE,
    DEFAULT_REFINE_STEPS,
    DEFAULT_VIEWS,
    GPATInference,
)
from planner.gpat.model import GPAT, rotation_from_6d
from planner.gpat.quota import (
    maximum_tokens,
    minimum_tokens,
    part_areas,
    quota_labels,
)
from planner.gpat.views import (
    combine_views,
    view_rotations,
    view_slots,
    view_starts,
)
from planner.islands import main_bodies
from planner.nearest import NearestTree
from planner.plan import Plan, check_inputs
from planner.pose_estimation import estimate_poses
from planner.refine import DEFAULT_RELAXATION, refine_poses
from planner.scale import in_input_frame, to_planner_frame
from planner.threads import limit_threads

WEIGHTS = Path(__file__).resolve().parent.parent / "weights"
PREFIX_POINTS = 1024  # target points (an FPS prefix) for the islands and the refinement


# shipped weights by name: "paper" trained on the paper's three categories (its protocol),
# "general" on every category but the benchmark's held-out four (planner/weights/README.md)
WEIGHT_FILES = {"paper": "{kind}_small.pt", "general": "{kind}_general_small.pt"}
DEFAULT_WEIGHTS = "default"  # each kind's own: the general weights where they ship
KIND_DEFAULTS = {"gpat": "general", "tf": "paper", "reg": "paper"}


def shipped_checkpoint(kind: str, weights: str = DEFAULT_WEIGHTS) -> Path:
    """The checkpoint shipped in the package for a model kind (``small`` preset) and the
    named ``weights`` (:data:`WEIGHT_FILES`; ``default``: :data:`KIND_DEFAULTS`)."""
    if weights == DEFAULT_WEIGHTS:
        weights = KIND_DEFAULTS.get(kind, "paper")
    if weights not in WEIGHT_FILES:
        raise ValueError(f"weights={weights!r}: expected one of {', '.join(WEIGHT_FILES)}")
    path = WEIGHTS / WEIGHT_FILES[weights].format(kind=kind)
    if not path.exists():
        raise FileNotFoundError(
            f"no shipped '{weights}' checkpoint for '{kind}' at {path}; train one with "
            f"`gpat train --model {kind} --preset small --name NAME`"
        )
    return path


def pick_device(name: str = "auto") -> torch.device:
    """``auto``: CUDA when present, else the CPU; any other torch device name as given, if
    this machine has it (a ValueError naming it otherwise)."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError as error:
        raise ValueError(f"device={name!r}: expected 'auto', 'cpu' or 'cuda[:N]'") from error
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device={name!r}: this machine has no CUDA device; use 'auto' or 'cpu'")
    if device.type == "cuda" and (device.index or 0) >= torch.cuda.device_count():
        raise ValueError(
            f"device={name!r}: this machine has {torch.cuda.device_count()} CUDA device(s)"
        )
    return device


def _fps_order(points: np.ndarray, count: int, start: int = 0) -> np.ndarray:
    count = min(count, len(points))
    return points[farthest_point_sample(points, count, start)]


class GPATPlanner:
    """A trained GPAT-family model as a planner."""

    needs_ground_truth = False

    def __init__(
        self,
        kind: str = "gpat",
        checkpoint: str | Path | None = None,
        weights: str = DEFAULT_WEIGHTS,
        device: str = "auto",
        icp_iterations: int = 0,
        threads: int | None = None,
        min_share: float = DEFAULT_MIN_SHARE,
        max_share: float = DEFAULT_MAX_SHARE,
        island_radius: float = DEFAULT_ISLAND_RADIUS,
        refine_steps: int = DEFAULT_REFINE_STEPS,
        views: int = DEFAULT_VIEWS,
        refine_relaxation: float = DEFAULT_RELAXATION,
        rescale: bool = True,
    ) -> None:
        if checkpoint is not None and weights != DEFAULT_WEIGHTS:
            raise ValueError(
                f"checkpoint={str(checkpoint)!r} and weights={weights!r}: give a checkpoint "
                f"file or the name of shipped weights, not both"
            )
        path = shipped_checkpoint(kind, weights) if checkpoint is None else Path(checkpoint)
        self.device = pick_device(device)
        payload = read_checkpoint(path, kind)
        self.model = model_of(payload, path).to(self.device).eval()
        self.name = kind
        named = KIND_DEFAULTS.get(kind, "paper") if weights == DEFAULT_WEIGHTS else weights
        self.weights_info = {  # which weights plan, for every table that shows their plans
            "weights": named if checkpoint is None else "file",
            "checkpoint": path.name if checkpoint is None else str(path),
            "trained_on": list(trained_on(payload)),
        }
        self.inference = GPATInference(
            icp_iterations=icp_iterations,
            min_share=min_share,
            max_share=max_share,
            island_radius=island_radius,
            refine_steps=refine_steps,
            views=views,
            refine_relaxation=refine_relaxation,
            rescale=rescale,
        )
        if threads is not None:  # torch's threads and the native libraries' (planner/threads.py)
            limit_threads(threads)

    @classmethod
    def from_model(
        cls,
        model: GPAT,
        device: torch.device | str = "cpu",
        inference: GPATInference | None = None,
    ) -> GPATPlanner:
        """A planner of an in-memory model (the default inference options unless given)."""
        planner = cls.__new__(cls)
        planner.model, planner.device, planner.name = model, torch.device(device), model.config.kind
        planner.inference = GPATInference() if inference is None else inference
        planner.weights_info = {"weights": "in memory", "checkpoint": None, "trained_on": None}
        return planner

    def _main_body_tokens(
        self, ordered: np.ndarray, token_tree: NearestTree, token_labels: np.ndarray
    ) -> np.ndarray:
        """(T,) bool: tokens in the main body of their segment (:mod:`planner.islands`),
        found on the FPS prefix of the target (the tokens are its first T points)."""
        count = len(token_labels)
        sample = ordered[: max(PREFIX_POINTS, count)]
        sample_labels = token_labels[token_tree.query(sample)[1]]
        return main_bodies(sample, sample_labels, self.inference.island_radius)[:count]

    def _segment_view(
        self,
        count: int,
        ordered: np.ndarray,
        tokens: tuple[NearestTree, np.ndarray],
        log_probs: np.ndarray,
        token_bounds: tuple[np.ndarray, np.ndarray],
    ) -> tuple[np.ndarray, np.ndarray]:
        """One view's token log-probabilities (T, N) to the labels of every target point and
        those that place each part (its main body: -1 elsewhere). ``tokens``: the token tree
        and each target point's nearest token."""
        token_tree, nearest = tokens
        token_labels = quota_labels(log_probs, *token_bounds)
        labels = token_labels[nearest].astype(np.int64)
        body = self._main_body_tokens(ordered, token_tree, token_labels)
        placing = np.where(body[nearest], labels, -1)  # the points that place their part
        # a segment whose main body is too small to place its part is used whole
        body_sizes = np.bincount(placing[placing >= 0], minlength=count)
        too_small = body_sizes < self.inference.estimator.min_points
        return labels, np.where(too_small[labels], labels, placing)

    def _tensor(self, array: np.ndarray) -> torch.Tensor:
        return torch.as_tensor(array, dtype=torch.float32, device=self.device)

    @torch.inference_mode()
    def plan(self, target_points: np.ndarray, part_points: np.ndarray) -> Plan:
        start = time.perf_counter()
        target, parts = check_inputs(target_points, part_points)
        options = self.inference
        frame, target, parts = to_planner_frame(target, parts, options.rescale)  # planner/scale.py
        config = self.model.config
        starts = view_starts(self.inference.views, len(target))  # planner/gpat/views.py
        orders = np.stack([_fps_order(target, config.target_input_points, s) for s in starts])
        ordered = orders[0]  # the target as given: its prefix is the sites below
        reduced = np.stack([_fps_order(p, config.part_input_points) for p in parts])
        # parts of fewer points repeat them (the part encoder's max-pool is unchanged)
        reduced = reduced[:, np.arange(config.part_input_points) % reduced.shape[1]]
        rotations = view_rotations(self.inference.views)  # (K, 3, 3)
        slots = view_slots(self.inference.views, len(parts), config.max_parts)
        # the model sees the target about its centroid, as in training (samples are centred):
        # the plan moves with the target, and each view turns it about its own centre
        centre = target.mean(axis=0)
        output = self.model(
            self._tensor(np.einsum("kij,kmj->kmi", rotations, orders - centre)),
            self._tensor(reduced).expand(self.inference.views, -1, -1, -1),
            torch.ones(self.inference.views, len(parts), dtype=torch.bool, device=self.device),
            torch.as_tensor(slots, device=self.device),
        )
        sites = ordered[:PREFIX_POINTS]  # for the views' choice and the refinement
        info: dict = {}
        if output.pose is not None:
            poses = np.stack(
                [
                    _regressed_poses(pose, rotation)
                    for pose, rotation in zip(output.pose.float().cpu(), rotations, strict=True)
                ]
            )
            poses[:, :, :3, 3] += centre  # back from the centred frame the model saw
            used = np.ones(poses.shape[:2], dtype=bool)
            choice = np.zeros(len(parts), dtype=np.int64)
            if self.inference.views > 1:
                choice, _, _ = combine_views(sites, reduced, poses, used)
                info["views"] = choice
            info["plan_ms"] = (time.perf_counter() - start) * 1000
            plan = Plan(poses[choice, np.arange(len(parts))], used[0], None, info)
            return in_input_frame(plan, frame)
        log_probs = torch.log_softmax(output.logits.float(), dim=-1).cpu().numpy()  # (K, T, N)
        areas = part_areas(reduced)
        bounds = (
            minimum_tokens(areas, log_probs.shape[1], self.inference.min_share),
            maximum_tokens(areas, log_probs.shape[1], self.inference.max_share),
        )
        segmented = []
        for view_order, view_log_probs in zip(orders, log_probs, strict=True):
            token_tree = NearestTree(view_order[: log_probs.shape[1]])  # unturned tokens
            tokens = (token_tree, token_tree.query(target)[1])
            segmented.append(
                self._segment_view(len(parts), view_order, tokens, view_log_probs, bounds)
            )
        labelings, placings = (np.stack(rows) for rows in zip(*segmented, strict=True))
        # every view at once; a segment two views agree on is estimated once
        all_poses, all_used = estimate_poses(target, placings, parts, self.inference.estimator)
        poses, used, labels = all_poses[0], all_used[0], labelings[0]
        if self.inference.views > 1:  # each part's pose from the view that explains the target best
            choice, first, _ = combine_views(sites, reduced, all_poses, all_used)
            poses = all_poses[choice, np.arange(len(parts))]
            used = all_used[choice, np.arange(len(parts))]
            labels = labelings[first]
            info["views"] = choice
        info["refine_steps"] = 0
        if options.refine_steps:  # joint ICP steps on the target's FPS prefix (planner/refine.py)
            refined = refine_poses(
                sites, reduced, poses, used, options.refine_steps, options.refine_relaxation
            )
            poses, info["refine_steps"] = refined.poses, refined.steps
        info["plan_ms"] = (time.perf_counter() - start) * 1000
        return in_input_frame(Plan(poses, used, labels, info), frame)


def _regressed_poses(pose: torch.Tensor, rotation: np.ndarray) -> np.ndarray:
    """(N, 4, 4) poses in the target's frame from one view's regressed (N, 9) translations
    and 6-D rotations, the view turned by ``rotation``: ``P = R^T P_view``."""
    rotations = rotation_from_6d(pose[:, 3:]).numpy().astype(np.float64)
    poses = np.stack([make_pose(r, t) for r, t in zip(rotations, pose[:, :3].numpy(), strict=True)])
    poses[:, :3] = np.einsum("ji,njk->nik", rotation, poses[:, :3])
    return poses


def _planner_of_kind(kind: str) -> Callable[..., GPATPlanner]:
    """A factory of ``GPATPlanner(kind=kind, ...)`` whose signature lists the other options, so
    that :func:`planner.registry.load_planner` can refuse an option it does not have."""

    def factory(**options: Any) -> GPATPlanner:
        return GPATPlanner(kind=kind, **options)

    signature = inspect.signature(GPATPlanner)
    factory.__signature__ = signature.replace(  # type: ignore[attr-defined]
        parameters=[p for name, p in signature.parameters.items() if name != "kind"],
        return_annotation=GPATPlanner,
    )
    factory.__name__ = factory.__qualname__ = f"{kind}_planner"
    factory.__doc__ = f"The ``{kind}`` planner: ``GPATPlanner(kind={kind!r}, **options)``."
    return factory


gpat_planner = _planner_of_kind("gpat")
tf_planner = _planner_of_kind("tf")
reg_planner = _planner_of_kind("reg")
