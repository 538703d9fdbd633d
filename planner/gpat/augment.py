"""Shape augmentations of training items, beyond the paper's SO(3) rotation.

The training categories (chairs, lamps, faucets) each have typical proportions, part counts
and layouts; a model trained on them alone learns where a seat usually is rather than which
region of the target a part's shape fits. Six augmentations of the canonical-pose item break
those priors while keeping every ground truth exact:

- ``stretched``: the whole assembly under an axis-aligned stretch ``S = diag(s)``. A world
  point ``x = R p + t`` of a part becomes ``S x = R (R^T S R p) + S t``: the target is
  ``S x``, the part's local points ``R^T S R p`` (a stretched, possibly sheared, part) and its
  pose keeps ``R`` with translation ``S t``. The result is recentred and rescaled so that the
  largest part extent is 1 again (the sample convention).
- ``part_subset``: the assembly of a subset of the parts: their target points (kept in FPS
  order, so a prefix is still a spread-out sample), labels renumbered, equivalence classes
  kept, recentred.

- ``merged``: two assemblies as one, the second turned by a random rotation, scaled and set
  beside the first along a random axis (a gap in ``[0, 0.1]``, offset sideways): more parts
  and layouts than any one training object has (storage furniture has up to 20 parts). A
  point ``x`` of the second becomes ``c R x + o``: its parts' local points ``c p``, poses
  ``(R R_k, c R t_k + o)``; the union is renormalised; FPS reorders the joint target; parts
  beyond ``max_parts`` are dropped from the second (with their target points).
- ``arrayed``: a row of copies of one part, the ``j``-th shifted by ``j d`` (``d`` along a
  random axis, the part's extent along it plus a gap in ``[0.02, 0.3]``), sharing the part's
  equivalence class: shelves, slats and rows of legs, which real assemblies repeat far more
  than the training categories do. Copy ``j`` has the pose ``(R_k, t_k + j d)`` and the part's
  target points shifted by ``j d``; FPS reorders the joint target. Copies clear their own
  part but may overlap others (their points keep their own labels). Only parts with target
  points are copied (a small part of a merged item may have none in the prefix), and only
  within ``max_parts``: after a merge, which often reaches it, there is rarely room.
- ``scrambled``: the same parts in a new, random layout. Each part ``k`` moves rigidly by
  ``x -> Q_k x + o_k``, its pose becoming ``(Q_k R_k, Q_k t_k + o_k)``; at random ``Q_k`` is
  one of the 24 rotations that map the axes onto the axes (boards stay square to each other,
  as in built things), and each part in a random order is set against a random part already
  placed, box to box along a random axis (a gap in ``[0, 0.05]``, offset sideways within the
  other's box). No category's layout survives: only a part's shape says where it went.
- ``detailed``: 1 to ``detail_copies`` copies of one small part (a box, an ellipsoid or a
  cylinder, longest side 0.04-0.2 in the sample's unit) set on the surfaces of the others:
  the handles, knobs, feet and casters that real assemblies carry and the training
  categories rarely do (a quarter of the test parts of the held-out categories have under
  1 % of the target's points, one in twenty-two of the training categories'). A copy touches
  its host at a random target point ``x`` of the host, one of its axes along the outward
  normal ``n`` of the host's box face nearest ``x`` (the box of the host's cloud, posed by
  its ground truth: exact on boards and legs, whatever their thickness), turned about ``n``
  at random, and sunk into the host by up to 40 % of its height ``h`` along ``n``: its pose
  is ``(R, x + u h n)``, ``u`` in ``[0.1, 0.5]``. Its target points are surface samples of
  the posed part (256, more than its share of the target), then FPS keeps the target's
  size; the copies form one equivalence class.
- ``partially_seen``: the target as a depth scan sees it (issue 34): only the points visible
  from 1 to ``partial_views`` viewpoints (:mod:`gpat_env.data.visibility`, hidden point removal),
  placed as the scanner's cameras are (:func:`gpat_env.data.scan.camera_positions`: around and
  above the object, evenly spaced in azimuth from a random start, at an elevation drawn in
  ``[10, 60]`` degrees, 3 bounding radii from its centre), with Gaussian noise of
  ``partial_noise`` bounding radii on every kept point, recentred. Every part stays, seen or
  not, as on a scan; the ground truth is unchanged. Drawn last: the camera sees the object
  that the other augmentations made.

All apply before the random rotation, on items that hold a longer target prefix than the
model reads (:attr:`Augmentation.reserve`), so that a subset still has enough points.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from gpat_env.data.geometry import (
    axis_rotations,
    farthest_point_sample,
    make_pose,
    random_rotation,
    rotation_about,
    sample_surface,
)
from gpat_env.data.scan import ScanConfig, camera_positions
from gpat_env.data.shapes import primitives as P
from gpat_env.data.visibility import visible_from_any

if TYPE_CHECKING:
    from planner.gpat.data import Item


@dataclass(frozen=True)
class Augmentation:
    """How often and how strongly items are augmented (0 disables each).

    ``stretch``: probability of a stretch; its factors are log-uniform in
    ``[1/(1+stretch_range), 1+stretch_range]`` per axis. ``subset``: probability of keeping
    only a random subset of at least ``max(2, ceil(subset_keep * N))`` of the ``N`` parts.
    ``merge``: probability of merging the item with a second one (the caller's ``partner``),
    scaled by a log-uniform factor in ``[1/merge_scale, merge_scale]``, at most ``max_parts``
    parts in all. ``repeat``: probability of adding a row of 1 to ``repeat_copies`` copies of
    a random part (within ``max_parts``). ``scramble``: probability of a random new layout of
    the parts. ``detail``: probability of adding 1 to ``detail_copies`` small parts on the
    parts' surfaces (within ``max_parts``). ``partial``: probability of keeping only what 1 to
    ``partial_views`` viewpoints see, with ``partial_noise`` bounding radii of noise.
    ``max_parts``: the most parts an item may reach.
    ``reserve``: how many times the model's target points an augmented item keeps, so that a
    part subset still has enough (:func:`planner.gpat.data.stored_points`). :meth:`apply`
    draws them in this order: merge, repeat, scramble, subset, detail, stretch, partial.
    """

    stretch: float = 0.0
    stretch_range: float = 0.5
    subset: float = 0.0
    subset_keep: float = 0.5
    merge: float = 0.0
    merge_scale: float = 1.5
    repeat: float = 0.0
    repeat_copies: int = 4
    scramble: float = 0.0
    detail: float = 0.0
    detail_copies: int = 4
    partial: float = 0.0
    partial_views: int = 3
    partial_noise: float = 0.003
    max_parts: int = 20
    reserve: int = 3

    def __post_init__(self) -> None:
        names = ("stretch", "subset", "subset_keep", "merge", "repeat", "scramble", "detail",
                 "partial")  # fmt: skip
        for name in names:
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"augmentation {name}={value}: expected a value in [0, 1]")
        if self.stretch_range < 0:
            raise ValueError(f"stretch_range={self.stretch_range}: expected >= 0")
        if self.reserve < 1:
            raise ValueError(f"reserve={self.reserve}: expected >= 1")
        if self.merge_scale < 1:
            raise ValueError(f"merge_scale={self.merge_scale}: expected >= 1")
        if self.max_parts < 2:
            raise ValueError(f"max_parts={self.max_parts}: expected >= 2")
        if self.repeat_copies < 1:
            raise ValueError(f"repeat_copies={self.repeat_copies}: expected >= 1")
        if self.detail_copies < 1:
            raise ValueError(f"detail_copies={self.detail_copies}: expected >= 1")
        if self.partial_views < 1:
            raise ValueError(f"partial_views={self.partial_views}: expected >= 1")
        if not (np.isfinite(self.partial_noise) and self.partial_noise >= 0):
            raise ValueError(f"partial_noise={self.partial_noise}: expected a finite value >= 0")

    @property
    def active(self) -> bool:
        chances = (self.stretch, self.subset, self.merge, self.repeat, self.scramble, self.detail,
                   self.partial)  # fmt: skip
        return any(p > 0 for p in chances)

    def wants_partner(self, item: Item, rng: np.random.Generator) -> bool:
        """Whether this draw merges ``item`` with a second item (draws from ``rng``)."""
        return self.merge > 0 and len(item.parts) < self.max_parts and rng.random() < self.merge

    def apply(self, item: Item, rng: np.random.Generator, partner: Item | None = None) -> Item:
        """``item`` (canonical pose) with the drawn augmentations, merged with ``partner``
        when one is given (see :meth:`wants_partner`)."""
        if partner is not None:
            item = self.merged_with(item, partner, rng)
        room = self.max_parts - len(item.parts)
        if self.repeat > 0 and room > 0 and rng.random() < self.repeat:
            item = self.arrayed_at_random(item, rng, min(room, self.repeat_copies))
        if self.scramble > 0 and rng.random() < self.scramble:
            item = scrambled_at_random(item, rng)
        if self.subset > 0 and len(item.parts) > 2 and rng.random() < self.subset:
            least = max(2, int(np.ceil(self.subset_keep * len(item.parts))))
            count = int(rng.integers(least, len(item.parts) + 1))
            keep = np.sort(rng.choice(len(item.parts), count, replace=False))
            item = part_subset(item, with_target_points(item, keep, rng))
        room = self.max_parts - len(item.parts)
        if self.detail > 0 and room > 0 and rng.random() < self.detail:
            item = detailed_at_random(item, rng, min(room, self.detail_copies))
        if self.stretch > 0 and rng.random() < self.stretch:
            bound = np.log1p(self.stretch_range)
            item = stretched(item, np.exp(rng.uniform(-bound, bound, size=3)))
        if self.partial > 0 and rng.random() < self.partial:
            item = self.seen_at_random(item, rng)
        return item

    def seen_at_random(self, item: Item, rng: np.random.Generator) -> Item:
        """``item`` as 1 to ``partial_views`` scanner-like viewpoints see it (see module)."""
        views = int(rng.integers(1, self.partial_views + 1))
        cameras = ScanConfig(views=views, elevation=float(rng.uniform(10.0, 60.0)),
                             azimuth=float(rng.uniform(0.0, 360.0)))  # fmt: skip
        centre, radius = bounding_sphere(item.target)
        viewpoints = camera_positions(centre, radius, np.eye(3), cameras)
        return partially_seen(item, viewpoints, self.partial_noise * radius, rng)

    def merged_with(self, item: Item, partner: Item, rng: np.random.Generator) -> Item:
        """``item`` and ``partner`` as one assembly, placed at random (see module)."""
        room = self.max_parts - len(item.parts)
        if room < 1:
            raise ValueError(f"merge: {len(item.parts)} parts leave no room under {self.max_parts}")
        if len(partner.parts) > room:
            keep = np.sort(rng.choice(len(partner.parts), room, False))
            partner = part_subset(partner, with_target_points(partner, keep, rng))
        rotation = random_rotation(rng)
        scale = float(np.exp(rng.uniform(-1.0, 1.0) * np.log(self.merge_scale)))
        turned = (partner.target @ rotation.T) * scale
        low, high = item.target.min(axis=0), item.target.max(axis=0)
        axis, side = int(rng.integers(3)), float(rng.choice([-1.0, 1.0]))
        # box centres: the partner's lands near the item's, sideways jittered, then along
        # ``axis`` half of both boxes plus a gap away
        centre = (low + high) / 2 + rng.uniform(-0.25, 0.25, size=3) * (high - low)
        reach = (high[axis] - low[axis] + np.ptp(turned[:, axis])) / 2 + rng.uniform(0.0, 0.1)
        centre[axis] = (low[axis] + high[axis]) / 2 + side * reach
        offset = centre - (turned.min(axis=0) + turned.max(axis=0)) / 2
        return merged(item, partner, rotation, scale, offset)

    @staticmethod
    def arrayed_at_random(item: Item, rng: np.random.Generator, most: int) -> Item:
        """``item`` with a row of 1 to ``most`` copies of a random part with target points."""
        if most < 1:
            raise ValueError(f"array of at most {most} copies: expected at least 1")
        part = int(rng.choice(np.unique(item.labels[item.labels >= 0])))
        axis = int(rng.integers(3))
        extent = float(np.ptp(item.target[item.labels == part, axis]))
        shift = np.zeros(3)
        shift[axis] = float(rng.choice([-1.0, 1.0])) * (extent + rng.uniform(0.02, 0.3))
        return arrayed(item, part, shift, int(rng.integers(1, most + 1)))


def merged(
    first: Item, second: Item, rotation: np.ndarray, scale: float, offset: np.ndarray
) -> Item:
    """The union of ``first`` and ``second`` mapped by ``x -> scale R x + offset``,
    renormalised (largest part extent 1), target FPS-ordered, recentred."""
    rotation = np.asarray(rotation, dtype=np.float64)
    message = f"merge rotation {rotation.tolist()}: expected a 3x3 rotation matrix"
    if rotation.shape != (3, 3):
        raise ValueError(message)
    _check_rotations(rotation[None], message)  # a reflection would mirror the parts
    if not scale > 0:
        raise ValueError(f"merge scale {scale}: expected > 0")
    transform = np.eye(4)
    transform[:3, :3], transform[:3, 3] = scale * rotation, offset
    poses = transform @ second.gt_poses.astype(np.float64)
    poses[:, :3, :3] /= scale  # the scale goes into the part's local points
    parts = np.concatenate([first.parts, second.parts * scale]).astype(np.float64)
    target = np.concatenate([first.target, second.target @ (scale * rotation.T) + offset])
    norm = 1.0 / float(np.ptp(parts, axis=1).max())
    all_poses = np.concatenate([first.gt_poses, poses]).astype(np.float64)
    all_poses[:, :3, 3] *= norm
    order = farthest_point_sample(target, len(first.target))
    out = replace(
        first,
        target=(target[order] * norm).astype(np.float32),
        labels=np.concatenate([first.labels, _shifted(second.labels, len(first.parts))])[order],
        parts=(parts * norm).astype(np.float32),
        gt_poses=all_poses.astype(np.float32),
        equiv=np.concatenate([first.equiv, second.equiv + first.equiv.max() + 1]),
    )
    return _recentred(out)


def arrayed(item: Item, part: int, shift: np.ndarray, copies: int) -> Item:
    """``item`` with ``copies`` more copies of part ``part``, copy ``j`` (from 1) shifted by
    ``j * shift``, in the part's equivalence class; target FPS-ordered, recentred."""
    shift = np.asarray(shift, dtype=np.float64)
    if not 0 <= part < len(item.parts):
        raise ValueError(f"array of part {part}: expected an index in [0, {len(item.parts)})")
    if shift.shape != (3,) or copies < 1:
        raise ValueError(f"array shift {shift.tolist()} x {copies}: expected 3 numbers, >= 1 copy")
    own = item.target[item.labels == part]
    if len(own) == 0:
        raise ValueError(f"array of part {part}: it has no target points")
    steps = np.arange(1, copies + 1)[:, None] * shift  # (copies, 3)
    poses = np.repeat(item.gt_poses[part : part + 1], copies, axis=0).astype(np.float64)
    poses[:, :3, 3] += steps
    return _with_new_parts(
        item,
        (own[None] + steps[:, None]).reshape(-1, 3),
        np.repeat(len(item.parts) + np.arange(copies), len(own)),
        np.repeat(item.parts[part : part + 1], copies, 0),
        poses,
        np.full(copies, item.equiv[part]),
    )


def _with_new_parts(
    item: Item,
    points: np.ndarray,
    point_labels: np.ndarray,
    parts: np.ndarray,
    poses: np.ndarray,
    equiv: np.ndarray,
) -> Item:
    """``item`` with ``parts`` (K, P, 3), their ``poses`` (K, 4, 4) and classes ``equiv`` (K,)
    appended and their target ``points`` (labelled ``point_labels``) joined to its target,
    FPS-ordered to the target's size, recentred."""
    target = np.concatenate([item.target, points])
    labels = np.concatenate([item.labels, point_labels])
    order = farthest_point_sample(target, len(item.target))
    out = replace(
        item,
        target=target[order].astype(np.float32),
        labels=labels[order],
        parts=np.concatenate([item.parts, parts]).astype(np.float32),
        gt_poses=np.concatenate([item.gt_poses, poses.astype(np.float32)]),
        equiv=np.concatenate([item.equiv, equiv]),
    )
    return _recentred(out)


def scrambled_at_random(item: Item, rng: np.random.Generator) -> Item:
    """``item`` with its parts in a random layout of axis-aligned turns (see module)."""
    count = len(item.parts)
    turns = AXIS_ROTATIONS[rng.integers(len(AXIS_ROTATIONS), size=count)]
    offsets = np.zeros((count, 3))
    low, high = np.zeros((count, 3)), np.zeros((count, 3))  # boxes as placed
    order = rng.permutation(count)
    for rank, k in enumerate(order):
        own = _part_points(item, k) @ turns[k].T
        own_low, own_high = own.min(axis=0), own.max(axis=0)
        centre = np.zeros(3)
        if rank > 0:
            anchor = order[rng.integers(rank)]
            middle, half = (low[anchor] + high[anchor]) / 2, (high[anchor] - low[anchor]) / 2
            centre = middle + rng.uniform(-1.0, 1.0, size=3) * half
            axis, side = int(rng.integers(3)), float(rng.choice([-1.0, 1.0]))
            reach = half[axis] + (own_high[axis] - own_low[axis]) / 2 + rng.uniform(0.0, 0.05)
            centre[axis] = middle[axis] + side * reach
        offsets[k] = centre - (own_low + own_high) / 2
        low[k], high[k] = own_low + offsets[k], own_high + offsets[k]
    return scrambled(item, turns, offsets)


def _part_points(item: Item, part: int) -> np.ndarray:
    """The part's labelled target points, or its posed points when it has under 3."""
    own = item.target[item.labels == part].astype(np.float64)
    if len(own) >= 3:
        return own
    pose = item.gt_poses[part].astype(np.float64)
    return item.parts[part].astype(np.float64) @ pose[:3, :3].T + pose[:3, 3]


def scrambled(item: Item, rotations: np.ndarray, offsets: np.ndarray) -> Item:
    """``item`` with part ``k`` moved by ``x -> rotations[k] x + offsets[k]`` (its target
    points and its pose); unlabelled target points dropped, target FPS-ordered, recentred."""
    rotations = np.asarray(rotations, dtype=np.float64)
    offsets = np.asarray(offsets, dtype=np.float64)
    count = len(item.parts)
    if rotations.shape != (count, 3, 3) or offsets.shape != (count, 3):
        raise ValueError(
            f"scramble of {count} parts with rotations {rotations.shape} and offsets "
            f"{offsets.shape}: expected ({count}, 3, 3) and ({count}, 3)"
        )
    _check_rotations(rotations, "scramble rotations: expected rotation matrices")
    labelled = item.labels >= 0
    labels = item.labels[labelled]
    target = np.einsum("mij,mj->mi", rotations[labels], item.target[labelled]) + offsets[labels]
    transforms = np.repeat(np.eye(4)[None], count, axis=0)
    transforms[:, :3, :3], transforms[:, :3, 3] = rotations, offsets
    poses = transforms @ item.gt_poses.astype(np.float64)
    order = farthest_point_sample(target, len(target))
    out = replace(
        item,
        target=target[order].astype(np.float32),
        labels=labels[order],
        gt_poses=poses.astype(np.float32),
    )
    return _recentred(out)


def _check_rotations(rotations: np.ndarray, message: str) -> None:
    """A ValueError with ``message`` unless ``rotations`` (K, 3, 3) are all proper rotations."""
    products = rotations @ rotations.transpose(0, 2, 1)
    if not np.allclose(products, np.eye(3), atol=1e-5) or not np.all(np.linalg.det(rotations) > 0):
        raise ValueError(message)


AXIS_ROTATIONS = axis_rotations()  # the scramble's turns
DETAIL_KINDS = ("box", "ellipsoid", "cylinder")
DETAIL_SIZE = (0.04, 0.2)  # range of a detail's longest side, in the sample's unit
DETAIL_SINK = (0.1, 0.5)  # its centre's height above the host surface, in its heights
DETAIL_SAMPLES = 256  # surface samples per copy offered to the target's FPS (more than
# its share of a 3072-point target unless the item is a few small parts)


def detail_piece(kind: str, extents: np.ndarray) -> P.Piece:
    """A small part centred at the origin with sorted ``extents`` (3,) along x, y, z (its
    canonical frame: principal axes by decreasing extent, origin at the box centre). A
    cylinder's axis is the odd one of its extents: a rod ``(a, b, b)`` along x when ``a - b >
    b - c``, else a disc ``(a, a, c)`` about z."""
    a, b, c = np.sort(np.asarray(extents, dtype=np.float64))[::-1]
    if kind == "box":
        return P.box((a, b, c))
    if kind == "ellipsoid":
        return P.ellipsoid((a, b, c))
    if kind == "cylinder":  # a rod (along x) when long, a disc (axis z) when flat
        if a - b > b - c:
            rod = P.cylinder(b / 2, a)  # along z, turned onto x
            return rod.transformed(make_pose(rotation_about("y", np.pi / 2), np.zeros(3)))
        return P.cylinder(a / 2, c)
    raise ValueError(f"detail kind {kind!r}: expected one of {DETAIL_KINDS}")


def detailed_at_random(item: Item, rng: np.random.Generator, most: int) -> Item:
    """``item`` with 1 to ``most`` copies of a random small part on its parts (see module)."""
    if most < 1:
        raise ValueError(f"detail of at most {most} copies: expected at least 1")
    extents = rng.uniform(*DETAIL_SIZE) * np.array([1.0, rng.uniform(0.3, 1.0), 1.0])
    extents[2] = extents[1] * rng.uniform(0.2, 1.0)
    piece = detail_piece(str(rng.choice(DETAIL_KINDS)), extents)
    size = np.ptp(piece.mesh.vertices, axis=0)  # along its axes x, y, z
    copies = int(rng.integers(1, most + 1))
    poses = np.zeros((copies, 4, 4))
    for k, anchor in enumerate(rng.choice(np.flatnonzero(item.labels >= 0), copies)):
        normal = outward_normal(item, int(anchor))
        axis = int(rng.integers(3))  # the axis that stands along the normal
        rotation = standing_on(normal, axis, rng.uniform(0.0, 2 * np.pi))
        height = rng.uniform(*DETAIL_SINK) * size[axis]
        poses[k] = make_pose(rotation, item.target[anchor] + height * normal)
    return detailed(item, piece, poses, rng)


def outward_normal(item: Item, anchor: int) -> np.ndarray:
    """The outward unit normal of the face of its part's box nearest target point
    ``anchor``: the box of the part's cloud in its own frame, posed by its ground truth
    (``x_local = R^T (x - t)``; the face is the one the point is nearest to along its axis)."""
    part = int(item.labels[anchor])
    if part < 0:
        raise ValueError(f"normal at target point {anchor}: it belongs to no part")
    pose = item.gt_poses[part].astype(np.float64)
    local = (item.target[anchor] - pose[:3, 3]) @ pose[:3, :3]
    cloud = item.parts[part].astype(np.float64)
    centre = (cloud.min(axis=0) + cloud.max(axis=0)) / 2
    half = (cloud.max(axis=0) - cloud.min(axis=0)) / 2
    axis = int(np.argmin(half - np.abs(local - centre)))  # the nearest pair of faces
    side = 1.0 if local[axis] >= centre[axis] else -1.0
    return side * pose[:3, axis]


def standing_on(normal: np.ndarray, axis: int, angle: float) -> np.ndarray:
    """The rotation whose column ``axis`` is the unit ``normal`` and whose other two columns
    (cyclically after it) span the tangent plane, turned by ``angle`` about the normal."""
    normal = np.asarray(normal, dtype=np.float64)
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    u = np.cross(normal, helper)
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)  # (normal, u, v) is right-handed
    u, v = np.cos(angle) * u + np.sin(angle) * v, np.cos(angle) * v - np.sin(angle) * u
    rotation = np.empty((3, 3))
    for offset, column in enumerate((normal, u, v)):
        rotation[:, (axis + offset) % 3] = column
    return rotation


def detailed(item: Item, piece: P.Piece, poses: np.ndarray, rng: np.random.Generator) -> Item:
    """``item`` with one copy of the small ``piece`` (in its canonical frame) per pose in
    ``poses`` (K, 4, 4), one equivalence class; each copy's part cloud and target points are
    surface samples (``rng``), the target FPS-ordered to its size, recentred."""
    poses = np.asarray(poses, dtype=np.float64)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4) or len(poses) < 1:
        raise ValueError(f"detail poses {poses.shape}: expected (K, 4, 4) with K >= 1")
    rotations = poses[:, :3, :3]
    _check_rotations(rotations, "detail poses: expected rotations in their upper-left blocks")
    count = item.parts.shape[1]
    dense, _ = sample_surface(piece.mesh, 4 * count, rng)
    local = dense[farthest_point_sample(dense, count)]  # the part cloud, FPS-ordered
    samples = np.stack([sample_surface(piece.mesh, DETAIL_SAMPLES, rng)[0] for _ in poses])
    posed = np.einsum("kij,kpj->kpi", rotations, samples) + poses[:, None, :3, 3]
    return _with_new_parts(
        item,
        posed.reshape(-1, 3),
        np.repeat(len(item.parts) + np.arange(len(poses)), DETAIL_SAMPLES),
        np.repeat(local[None], len(poses), axis=0),
        poses,
        np.full(len(poses), item.equiv.max() + 1),
    )


def _shifted(labels: np.ndarray, count: int) -> np.ndarray:
    """Part labels moved past ``count`` other parts; unlabelled points (-1) stay -1."""
    return np.where(labels >= 0, labels + count, labels)


def _recentred(item: Item) -> Item:
    center = item.target.mean(axis=0)
    poses = item.gt_poses.copy()
    poses[:, :3, 3] -= center
    return replace(item, target=(item.target - center).astype(np.float32), gt_poses=poses)


def stretched(item: Item, factors: np.ndarray) -> Item:
    """The item under the axis-aligned stretch ``diag(factors)``, renormalised (see module)."""
    factors = np.asarray(factors, dtype=np.float64)
    if factors.shape != (3,) or not np.all(factors > 0):
        raise ValueError(f"stretch factors {factors}: expected three positive numbers")
    rotations = item.gt_poses[:, :3, :3].astype(np.float64)
    # local map per part: R^T S R, applied to row vectors as p @ (R^T S R)^T = p @ R^T S R
    local = np.einsum("nji,j,njk->nik", rotations, factors, rotations)
    parts = np.einsum("npi,nki->npk", item.parts.astype(np.float64), local)
    scale = 1.0 / float(np.ptp(parts, axis=1).max())
    poses = item.gt_poses.astype(np.float64).copy()
    poses[:, :3, 3] *= factors * scale
    out = replace(
        item,
        target=(item.target * (factors * scale)).astype(np.float32),
        parts=(parts * scale).astype(np.float32),
        gt_poses=poses.astype(np.float32),
    )
    return _recentred(out)


def with_target_points(item: Item, keep: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``keep`` (sorted part indices) if one of its parts has target points; else with its
    first index swapped for a random part that has some. A part can have none: one inside
    another, or too small for the target's farthest point sample (the random compositions
    make both), and a subset of such parts alone has no target."""
    seen = np.unique(item.labels[item.labels >= 0])
    if np.isin(keep, seen).any() or len(seen) == 0:
        return keep
    keep = keep.copy()
    keep[0] = int(rng.choice(seen[~np.isin(seen, keep)]))
    return np.sort(keep)


def bounding_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre of the points' box and the radius about it that holds them all (the scanner's
    measure of an object)."""
    centre = (points.min(axis=0) + points.max(axis=0)) / 2
    return centre, float(np.linalg.norm(points - centre, axis=1).max())


def partially_seen(
    item: Item, viewpoints: np.ndarray, noise: float, rng: np.random.Generator
) -> Item:
    """The item with only the target points visible from ``viewpoints`` (K, 3), each moved by
    Gaussian noise of standard deviation ``noise``, recentred; parts and poses unchanged."""
    seen = visible_from_any(item.target, viewpoints)
    target = item.target[seen] + rng.normal(0.0, noise, size=(int(seen.sum()), 3))
    out = replace(item, target=target.astype(np.float32), labels=item.labels[seen])
    return _recentred(out)


def part_subset(item: Item, keep: np.ndarray) -> Item:
    """The assembly of the parts ``keep`` (indices into the item's parts), recentred."""
    keep = np.asarray(keep, dtype=np.int64)
    if (
        len(keep) < 1
        or len(np.unique(keep)) != len(keep)
        or keep.min() < 0
        or (keep.max() >= len(item.parts))
    ):
        raise ValueError(f"part subset {keep}: expected distinct indices in [0, {len(item.parts)})")
    relabel = np.full(len(item.parts), -1, dtype=np.int64)
    relabel[keep] = np.arange(len(keep))
    inside = (item.labels >= 0) & (relabel[np.maximum(item.labels, 0)] >= 0)
    if not inside.any():
        raise ValueError(f"part subset {keep}: the kept parts have no target points")
    out = replace(
        item,
        target=item.target[inside],
        labels=relabel[item.labels[inside]],
        parts=item.parts[keep],
        gt_poses=item.gt_poses[keep],
        equiv=item.equiv[keep],
    )
    return _recentred(out)
