"""From a part-segmented object to an assembly sample (the paper's recipe).

1. Every part gets its canonical frame (:func:`gpat_env.data.geometry.canonical_frame`) and box
   extents in it. The object is scaled so that the largest extent over all part boxes is 1.
2. Non-exact scenario: every part is replaced by its library primitive
   (:mod:`gpat_env.data.nonexact`). The sample is rejected (:class:`RejectedSample`) when the
   primitive assembly is too far from the target: chamfer distance with unsquared distances
   ``mean_a min_b |a-b| + mean_b min_a |a-b|`` between :data:`CHECK_TARGET_SAMPLES`
   area-weighted samples of the exact union and :data:`REPLACEMENT_SAMPLES` surface samples
   of every primitive, above :data:`MAX_PRIMITIVE_CHAMFER` (0.1).
3. Target: a dense area-weighted surface sampling of the union of the exact parts
   (``dense_factor`` x ``target_points`` points), reduced by farthest point sampling; each point
   keeps the index of the part it was sampled from. The target is zero-centred (centroid).
4. Parts: ``part_dense`` surface samples of each part in its canonical frame, reduced by FPS
   to ``part_points``. Ground-truth pose = canonical frame in the centred target frame.
5. Random-pose scenario: the target (points and ground-truth poses) is rotated by a rotation
   uniform on SO(3); parts stay canonical, labels unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from gpat_env.data.equivalence import equivalence_classes, renumber
from gpat_env.data.geometry import (
    Mesh,
    apply_pose,
    canonical_frame,
    farthest_point_sample,
    invert_pose,
    make_pose,
    merge_meshes,
    random_rotation,
    sample_surface,
)
from gpat_env.data.nonexact import primitive_frame, replace_part
from gpat_env.data.sample import AssemblySample
from gpat_env.data.scan import ScanConfig, scan_meshes, scan_viewpoints
from gpat_env.data.shapes.part import ShapeObject
from gpat_env.data.shapes.primitives import Piece

MAX_PRIMITIVE_CHAMFER = 0.1
REPLACEMENT_SAMPLES = 300  # surface samples per part for choosing and checking primitives
CHECK_TARGET_SAMPLES = 2000  # area-weighted samples of the exact union for the check


class RejectedSample(Exception):
    """The primitive assembly of a non-exact sample is too far from its target."""


@dataclass(frozen=True)
class SampleConfig:
    """Point counts of a sample (the paper's defaults)."""

    target_points: int = 5000
    part_points: int = 1000
    dense_factor: int = 8
    part_dense: int = 2500

    def __post_init__(self) -> None:
        for name in ("target_points", "part_points", "dense_factor", "part_dense"):
            if getattr(self, name) < 1:
                raise ValueError(f"SampleConfig.{name} must be >= 1, got {getattr(self, name)}")
        if self.part_dense < self.part_points:
            raise ValueError(
                f"SampleConfig.part_dense ({self.part_dense}) must be >= part_points "
                f"({self.part_points})"
            )


@dataclass(frozen=True)
class Scenario:
    """Target orientation and part exactness of a sample."""

    random_pose: bool = False
    non_exact: bool = False

    @property
    def name(self) -> str:
        return f"{'random' if self.random_pose else 'canonical'}_" + (
            "nonexact" if self.non_exact else "exact"
        )

    @staticmethod
    def from_name(name: str) -> Scenario:
        valid = [f"{p}_{e}" for p in ("canonical", "random") for e in ("exact", "nonexact")]
        if name not in valid:
            raise ValueError(f"unknown scenario {name!r}; expected one of {', '.join(valid)}")
        pose, parts = name.split("_")
        return Scenario(random_pose=pose == "random", non_exact=parts == "nonexact")


def _sample_part(piece: Piece, config: SampleConfig, rng: np.random.Generator) -> np.ndarray:
    dense, _ = sample_surface(piece.mesh, config.part_dense, rng)
    return dense[farthest_point_sample(dense, config.part_points)]


def unsquared_chamfer(a: np.ndarray, b: np.ndarray) -> float:
    """``mean_a min_b |a-b| + mean_b min_a |a-b|`` (the official rejection distance)."""
    return float(cKDTree(b).query(a)[0].mean() + cKDTree(a).query(b)[0].mean())


def prepare_sample(
    obj: ShapeObject,
    scenario: Scenario,
    rng: np.random.Generator,
    config: SampleConfig = SampleConfig(),
    pose_rng: np.random.Generator | None = None,
    scan: ScanConfig | None = None,
    scan_rng: np.random.Generator | None = None,
) -> AssemblySample:
    """Build the assembly sample of ``obj`` under ``scenario``; see the module docstring.

    ``rng`` drives the point sampling; ``pose_rng`` (default ``rng``) draws the target rotation,
    so that with separate generators a random-pose sample is its canonical twin, rotated.
    With ``scan`` the target is a scan of the exact object (:mod:`gpat_env.data.scan`, its sensor
    noise from ``scan_rng``, default ``rng``) in the complete sample's frame: the same parts,
    ground truth and frame as the complete twin, the complete target kept beside it.
    """
    frames = [canonical_frame(part.mesh) for part in obj.parts]
    local = [
        part.piece.transformed(invert_pose(f)) for part, f in zip(obj.parts, frames, strict=True)
    ]
    extents = np.array([np.ptp(p.mesh.vertices, axis=0) for p in local])
    to_units = 1.0 / float(extents.max())  # normalised units per object unit (1 / scale)
    frames = [make_pose(f[:3, :3], f[:3, 3] * to_units) for f in frames]
    local = [Piece(p.mesh.scaled(to_units), tuple(h * to_units for h in p.hulls)) for p in local]
    extents = extents * to_units

    exact_frames = list(frames)  # the exact parts' (the scan sees them, not primitives)
    world = merge_meshes([p.mesh.transformed(f) for p, f in zip(local, frames, strict=True)])
    if scenario.non_exact:
        parts, keys, check = [], [], []
        for piece, frame in zip(local, frames, strict=True):
            points, _ = sample_surface(piece.mesh, REPLACEMENT_SAMPLES, rng)
            extents_k = np.ptp(piece.mesh.vertices, axis=0)
            primitive, replacement, surface = replace_part(points, extents_k, rng)
            parts.append(replacement)
            keys.append(primitive.class_key)
            check.append(apply_pose(frame, surface))
        # checked before the (costly) target is built: a rejected object costs little
        reference, _ = sample_surface(world, CHECK_TARGET_SAMPLES, rng)
        distance = unsquared_chamfer(reference, np.concatenate(check))
        if distance > MAX_PRIMITIVE_CHAMFER:
            raise RejectedSample(
                f"{obj.category}/{obj.variant}: primitive assembly chamfer {distance:.3f} > "
                f"{MAX_PRIMITIVE_CHAMFER}"
            )
        # re-canonicalise the primitives so their frames follow the same convention
        inner = [primitive_frame(np.ptp(piece.mesh.vertices, axis=0)) for piece in parts]
        parts = [piece.transformed(invert_pose(f)) for piece, f in zip(parts, inner, strict=True)]
        frames = [frame @ f for frame, f in zip(frames, inner, strict=True)]
        equiv = renumber(np.array(keys))
    else:
        parts = local
        equiv = equivalence_classes(obj.labels, extents)

    # Target from the exact parts, labelled by source part.
    face_part = np.repeat(np.arange(len(local)), [len(p.mesh.faces) for p in local])
    dense, faces = sample_surface(world, config.target_points * config.dense_factor, rng)
    keep = farthest_point_sample(dense, config.target_points)
    target, labels = dense[keep], face_part[faces[keep]]
    center = target.mean(axis=0)
    target = target - center

    gt_poses = np.stack([make_pose(f[:3, :3], f[:3, 3] - center) for f in frames])
    part_points = np.stack([_sample_part(p, config, rng) for p in parts])
    rotation = np.eye(4)
    if scenario.random_pose:
        rotation = make_pose(random_rotation(pose_rng or rng), np.zeros(3))
        target = apply_pose(rotation, target)
        gt_poses = rotation @ gt_poses

    meshes = tuple(
        Piece(
            Mesh(p.mesh.vertices.astype(np.float32), p.mesh.faces.astype(np.int64)),
            tuple(h.astype(np.float32) for h in p.hulls),
        )
        for p in parts
    )
    scanned = {}
    if scan is not None:  # the exact parts where the target is, seen by the scanner
        placed = [
            p.mesh.transformed(rotation @ make_pose(f[:3, :3], f[:3, 3] - center))
            for p, f in zip(local, exact_frames, strict=True)
        ]
        complete = target
        target, labels = scan_meshes(placed, rotation[:3, :3], scan, config.target_points,
                                     scan_rng or rng)  # fmt: skip
        scanned = {"target_kind": "scan", "scan_config": scan.to_dict(),
                   "complete_points": complete.astype(np.float32),
                   "viewpoints": scan_viewpoints(placed, rotation[:3, :3],
                                                 scan).astype(np.float32)}  # fmt: skip
    return AssemblySample(
        target_points=target.astype(np.float32),
        target_labels=labels.astype(np.int64),
        part_points=part_points.astype(np.float32),
        gt_poses=gt_poses.astype(np.float32),
        equiv=equiv,
        part_labels=tuple(obj.labels),
        category=obj.category,
        variant=obj.variant,
        scale=1.0 / to_units,
        random_pose=scenario.random_pose,
        non_exact=scenario.non_exact,
        meshes=meshes,
        target_rotation=rotation[:3, :3].astype(np.float32),
        **scanned,
    )
