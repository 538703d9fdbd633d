"""The assembly sample: the one value every stage of the pipeline speaks, and its file format.

On disk a sample is one ``.npz`` file (no pickles) holding

======================  ==============  ==========================================================
key                     shape, dtype    meaning
======================  ==============  ==========================================================
``format_version``      () int64        :data:`FORMAT_VERSION`
``target_points``       (M, 3) float32  target cloud, in the (possibly rotated) target frame
``target_labels``       (M,) int64      index of the part each target point came from, -1 = none
``part_points``         (N, P, 3) f32   part clouds, each in its own canonical frame
``gt_poses``            (N, 4, 4) f32   canonical part frame -> target frame
``equiv``               (N,) int64      geometric-equivalence class of each part (0..C-1)
``part_labels``         (N,) str        semantic label (PartNet level-3 leaf name)
``category``            () str          object category
``variant``             () str          structural variant ('' when unknown)
``scale``               () float64      metres per normalised unit (1.0 when unknown)
``random_pose``         () bool         target rotated uniformly on SO(3)
``non_exact``           () bool         parts replaced by primitives
``target_rotation``     (3, 3) f32      upright object frame -> target frame (optional; identity
                                        for canonical targets)
``target_kind``         () str          how the target was made: ``complete`` (a surface
                                        sample; the default) or ``scan`` (:mod:`gpat_env.data.scan`)
``scan_config``         () str          the scan's :class:`~gpat_env.data.scan.ScanConfig` as JSON
                                        (scans only)
``complete_points``     (K, 3) f32      the complete target, for pictures and the env's ghost
                                        (scans only)
``viewpoints``          (C, 3) f32      the scan's camera positions in the target frame (scans
                                        only; absent from files written before them)
``mesh_vertices``       (V, 3) float32  part meshes in canonical frames, concatenated (optional)
``mesh_faces``          (F, 3) int64    faces, indices local to each part's vertices
``mesh_vertex_counts``  (N,) int64      vertices per part
``mesh_face_counts``    (N,) int64      faces per part
``hull_vertices``       (H, 3) float32  vertices of the convex pieces, concatenated
``hull_vertex_counts``  (K,) int64      vertices per convex piece
``hull_counts``         (N,) int64      convex pieces per part
======================  ==============  ==========================================================

All lengths are in normalised units: the largest extent of the largest part's box is 1.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gpat_env.data.geometry import Mesh
from gpat_env.data.shapes.primitives import Piece

FORMAT_VERSION = 1

_REQUIRED = {
    "target_points": (np.float32, 2),
    "target_labels": (np.int64, 1),
    "part_points": (np.float32, 3),
    "gt_poses": (np.float32, 3),
    "equiv": (np.int64, 1),
}
_MESH_KEYS = (
    "mesh_vertices",
    "mesh_faces",
    "mesh_vertex_counts",
    "mesh_face_counts",
    "hull_vertices",
    "hull_vertex_counts",
    "hull_counts",
)


class SampleFormatError(ValueError):
    """A sample file or array is missing a key, or has the wrong shape or dtype."""


@dataclass(frozen=True, eq=False)
class AssemblySample:
    """A target cloud with its part-level segmentation and the parts that can build it."""

    target_points: np.ndarray
    target_labels: np.ndarray
    part_points: np.ndarray
    gt_poses: np.ndarray
    equiv: np.ndarray
    part_labels: tuple[str, ...]
    category: str
    variant: str = ""
    scale: float = 1.0
    random_pose: bool = False
    non_exact: bool = False
    meshes: tuple[Piece, ...] | None = field(default=None)
    target_rotation: np.ndarray | None = None
    target_kind: str = "complete"  # or "scan"
    scan_config: dict | None = None  # a scan's ScanConfig, as a dict
    complete_points: np.ndarray | None = None  # a scan's complete target (K, 3)
    viewpoints: np.ndarray | None = None  # a scan's camera positions (C, 3), target frame

    def __post_init__(self) -> None:
        validate_arrays(self.__dict__, where="AssemblySample")
        n = len(self.part_points)
        if len(self.part_labels) != n:
            raise SampleFormatError(
                f"AssemblySample: part_labels has {len(self.part_labels)} entries, expected {n}"
            )
        if self.target_rotation is not None:
            check_rotation(self.target_rotation, "AssemblySample")
        if self.meshes is not None and len(self.meshes) != n:
            raise SampleFormatError(
                f"AssemblySample: meshes has {len(self.meshes)} entries, expected {n}"
            )
        check_target_kind(self.target_kind, self.scan_config, self.complete_points,
                          "AssemblySample")  # fmt: skip
        check_viewpoints(self.target_kind, self.viewpoints, "AssemblySample")

    @property
    def num_parts(self) -> int:
        return len(self.part_points)

    @property
    def shape_points(self) -> np.ndarray:
        """The cloud the shape CD compares an assembly with: the complete target, also for
        a scan (which shows a robot a part of it, not what it must build)."""
        return self.target_points if self.complete_points is None else self.complete_points

    def upright_rotation(self) -> np.ndarray:
        """(3, 3) rotation from the upright object frame to the target frame.

        Raises :class:`SampleFormatError` for a random-pose sample that does not record it.
        """
        if self.target_rotation is not None:
            return np.asarray(self.target_rotation, dtype=float)
        if self.random_pose:
            raise SampleFormatError(
                "AssemblySample: random-pose sample without 'target_rotation'; regenerate it"
            )
        return np.eye(3)

    @property
    def scenario(self) -> str:
        pose = "random" if self.random_pose else "canonical"
        parts = "nonexact" if self.non_exact else "exact"
        return f"{pose}_{parts}"

    def save(self, path: str | Path) -> Path:
        """Write the sample to ``path`` (``.npz``, compressed); returns the path written."""
        path = Path(path)
        arrays: dict[str, np.ndarray] = {
            "format_version": np.int64(FORMAT_VERSION),
            "target_points": self.target_points,
            "target_labels": self.target_labels,
            "part_points": self.part_points,
            "gt_poses": self.gt_poses,
            "equiv": self.equiv,
            "part_labels": np.array(self.part_labels, dtype=np.str_),
            "category": np.array(self.category),
            "variant": np.array(self.variant),
            "scale": np.float64(self.scale),
            "random_pose": np.bool_(self.random_pose),
            "non_exact": np.bool_(self.non_exact),
        }
        if self.target_rotation is not None:
            arrays["target_rotation"] = np.asarray(self.target_rotation, dtype=np.float32)
        if self.meshes is not None:
            arrays.update(_pack_meshes(self.meshes))
        arrays["target_kind"] = np.array(self.target_kind)
        if self.target_kind == "scan":
            arrays["scan_config"] = np.array(json.dumps(self.scan_config, sort_keys=True))
            arrays["complete_points"] = np.asarray(self.complete_points, dtype=np.float32)
            if self.viewpoints is not None:
                arrays["viewpoints"] = np.asarray(self.viewpoints, dtype=np.float32)
        np.savez_compressed(path, **arrays)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")


def validate_arrays(arrays: dict, where: str) -> None:
    """Check the required arrays' presence, dtypes and mutually consistent shapes."""
    for key, (dtype, ndim) in _REQUIRED.items():
        if key not in arrays:
            raise SampleFormatError(f"{where}: missing key '{key}'")
        value = arrays[key]
        if not isinstance(value, np.ndarray) or value.dtype != dtype or value.ndim != ndim:
            got = f"{getattr(value, 'dtype', type(value).__name__)} with {np.ndim(value)} dims"
            raise SampleFormatError(
                f"{where}: '{key}' must be {np.dtype(dtype).name} with {ndim} dims, got {got}"
            )
    m = len(arrays["target_points"])
    n, p = arrays["part_points"].shape[:2]
    if n < 1 or p < 1 or m < 1:
        raise SampleFormatError(
            f"{where}: a sample needs at least 1 part of 1 point and 1 target point, got "
            f"'part_points' {arrays['part_points'].shape} and 'target_points' {(m, 3)}"
        )
    expected = {
        "target_points": (m, 3),
        "target_labels": (m,),
        "part_points": (n, p, 3),
        "gt_poses": (n, 4, 4),
        "equiv": (n,),
    }
    for key, shape in expected.items():
        if arrays[key].shape != shape:
            raise SampleFormatError(
                f"{where}: '{key}' has shape {arrays[key].shape}, expected {shape}"
            )
    labels = arrays["target_labels"]
    if labels.size and (labels.min() < -1 or labels.max() >= n):
        raise SampleFormatError(
            f"{where}: 'target_labels' must lie in [-1, {n - 1}], got [{labels.min()}, "
            f"{labels.max()}]"
        )
    for key in ("target_points", "part_points", "gt_poses"):
        if not np.all(np.isfinite(arrays[key])):
            raise SampleFormatError(f"{where}: '{key}' contains non-finite values")
    equiv = arrays["equiv"]
    if equiv.min() < 0:
        raise SampleFormatError(f"{where}: 'equiv' must be class ids >= 0, got {equiv.min()}")
    check_rigid(arrays["gt_poses"], "gt_poses", where)


TARGET_KINDS = ("complete", "scan")


def check_viewpoints(kind: str, viewpoints: np.ndarray | None, where: str) -> None:
    """A scan's camera positions: None (a file from before them) or a finite (C, 3) array with
    C >= 1; none for a complete target. A SampleFormatError naming ``where`` otherwise."""
    if viewpoints is None:
        return
    if kind != "scan":
        raise SampleFormatError(f"{where}: a {kind} target has no 'viewpoints'")
    cameras = np.asarray(viewpoints)
    if cameras.ndim != 2 or cameras.shape[1] != 3 or len(cameras) == 0 or not np.all(
        np.isfinite(cameras)
    ):
        raise SampleFormatError(
            f"{where}: 'viewpoints' must be a finite (C, 3) array with C >= 1, got "
            f"{cameras.shape}"
        )


def check_target_kind(
    kind: str, scan_config: dict | None, complete_points: np.ndarray | None, where: str
) -> None:
    """A target ``kind`` of :data:`TARGET_KINDS`, with a scan's config and complete target
    (and neither for a complete target); a SampleFormatError naming ``where`` otherwise."""
    if kind not in TARGET_KINDS:
        raise SampleFormatError(
            f"{where}: 'target_kind' is {kind!r}, expected one of {', '.join(TARGET_KINDS)}"
        )
    scan = kind == "scan"
    if scan != (scan_config is not None) or scan != (complete_points is not None):
        raise SampleFormatError(
            f"{where}: a {kind} target {'needs' if scan else 'has no'} 'scan_config' and "
            f"'complete_points'"
        )
    if scan:
        points = np.asarray(complete_points)
        if points.ndim != 2 or points.shape[1] != 3 or not np.all(np.isfinite(points)):
            raise SampleFormatError(
                f"{where}: 'complete_points' must be a finite (K, 3) array, got {points.shape}"
            )


def check_rotation(rotation: np.ndarray, where: str) -> None:
    """``rotation`` a (3, 3) rotation (orthonormal, determinant +1); a SampleFormatError
    naming the file and the key 'target_rotation' otherwise."""
    rotation = np.asarray(rotation, dtype=float)
    if rotation.shape != (3, 3) or not np.all(np.isfinite(rotation)):
        raise SampleFormatError(f"{where}: 'target_rotation' must be a finite (3, 3) rotation, "
                                f"got shape {rotation.shape}")  # fmt: skip
    pose = np.eye(4)
    pose[:3, :3] = rotation
    check_rigid(pose, "target_rotation", where)


def check_rigid(poses: np.ndarray, key: str, where: str) -> None:
    """Every (4, 4) pose of ``poses`` (.., 4, 4) rigid: an orthonormal rotation of determinant
    +1 (to float32's 1e-4) and a last row of 0 0 0 1; a SampleFormatError naming the first
    that is not, with the file and key."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 4, 4)
    rotations = poses[:, :3, :3]
    gram = np.abs(rotations @ np.swapaxes(rotations, 1, 2) - np.eye(3)).max(axis=(1, 2))
    bad = (gram > 1e-4) | (np.linalg.det(rotations) < 0)
    bad |= np.abs(poses[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1) > 1e-6
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise SampleFormatError(
            f"{where}: '{key}'[{k}] is not a rigid pose (an orthonormal rotation of "
            f"determinant 1 and a last row 0 0 0 1), got {poses[k].round(4).tolist()}"
        )


def _pack_meshes(meshes: tuple[Piece, ...]) -> dict[str, np.ndarray]:
    hulls = [h for piece in meshes for h in piece.hulls]
    return {
        "mesh_vertices": np.concatenate([p.mesh.vertices for p in meshes]).astype(np.float32),
        "mesh_faces": np.concatenate([p.mesh.faces for p in meshes]).astype(np.int64),
        "mesh_vertex_counts": np.array([len(p.mesh.vertices) for p in meshes], dtype=np.int64),
        "mesh_face_counts": np.array([len(p.mesh.faces) for p in meshes], dtype=np.int64),
        "hull_vertices": np.concatenate(hulls).astype(np.float32),
        "hull_vertex_counts": np.array([len(h) for h in hulls], dtype=np.int64),
        "hull_counts": np.array([len(p.hulls) for p in meshes], dtype=np.int64),
    }


def _unpack_meshes(arrays: dict[str, np.ndarray], n: int, where: str) -> tuple[Piece, ...]:
    counts = {k: arrays[k] for k in _MESH_KEYS if k.endswith("counts")}
    for key in ("mesh_faces", *counts):
        if not np.issubdtype(arrays[key].dtype, np.integer):
            raise SampleFormatError(f"{where}: '{key}' must be integers, got {arrays[key].dtype}")
        if arrays[key].size and arrays[key].min() < 0:
            raise SampleFormatError(f"{where}: '{key}' must be >= 0, got {arrays[key].min()}")
    for key in ("mesh_vertices", "hull_vertices"):
        if not np.all(np.isfinite(arrays[key])):
            raise SampleFormatError(f"{where}: '{key}' contains non-finite values")
    for key, value in counts.items():
        expected = int(counts["hull_counts"].sum()) if key == "hull_vertex_counts" else n
        if value.shape != (expected,):
            raise SampleFormatError(
                f"{where}: '{key}' has shape {value.shape}, expected ({expected},)"
            )
    for key, count_key in (
        ("mesh_vertices", "mesh_vertex_counts"),
        ("mesh_faces", "mesh_face_counts"),
        ("hull_vertices", "hull_vertex_counts"),
    ):
        expected = (int(counts[count_key].sum()), 3)
        if arrays[key].shape != expected:
            raise SampleFormatError(
                f"{where}: '{key}' has shape {arrays[key].shape}, expected {expected}"
            )
    vertices = np.split(arrays["mesh_vertices"], np.cumsum(counts["mesh_vertex_counts"])[:-1])
    faces = np.split(arrays["mesh_faces"], np.cumsum(counts["mesh_face_counts"])[:-1])
    hulls = np.split(arrays["hull_vertices"], np.cumsum(counts["hull_vertex_counts"])[:-1])
    hull_groups = np.split(np.arange(len(hulls)), np.cumsum(counts["hull_counts"])[:-1])
    pieces = []
    for k in range(n):
        if faces[k].size and faces[k].max() >= len(vertices[k]):
            raise SampleFormatError(f"{where}: 'mesh_faces' of part {k} index missing vertices")
        pieces.append(Piece(Mesh(vertices[k], faces[k]), tuple(hulls[i] for i in hull_groups[k])))
    return tuple(pieces)


def load_sample(path: str | Path) -> AssemblySample:
    """Read and validate a sample file written by :meth:`AssemblySample.save`.

    Raises :class:`SampleFormatError` naming the file and the key for any missing, corrupt or
    inconsistent content.
    """
    path = Path(path)
    where = str(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except FileNotFoundError:
        raise
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as error:
        raise SampleFormatError(f"{where}: not a readable sample file ({error})") from error
    version = arrays.get("format_version")
    if version is None or int(version) != FORMAT_VERSION:
        raise SampleFormatError(
            f"{where}: 'format_version' is {version}, expected {FORMAT_VERSION}"
        )
    validate_arrays(arrays, where)
    if "target_rotation" in arrays:
        check_rotation(arrays["target_rotation"], where)
    for key in ("part_labels", "category"):
        if key not in arrays:
            raise SampleFormatError(f"{where}: missing key '{key}'")
    n = len(arrays["part_points"])
    if arrays["part_labels"].shape != (n,):
        raise SampleFormatError(
            f"{where}: 'part_labels' has shape {arrays['part_labels'].shape}, expected ({n},)"
        )
    meshes = None
    present = [k for k in _MESH_KEYS if k in arrays]
    if present:
        missing = [k for k in _MESH_KEYS if k not in arrays]
        if missing:
            raise SampleFormatError(f"{where}: mesh data incomplete, missing {missing}")
        meshes = _unpack_meshes(arrays, n, where)
    return AssemblySample(
        target_points=arrays["target_points"],
        target_labels=arrays["target_labels"],
        part_points=arrays["part_points"],
        gt_poses=arrays["gt_poses"],
        equiv=arrays["equiv"],
        part_labels=tuple(str(s) for s in arrays["part_labels"]),
        category=str(arrays["category"]),
        variant=str(arrays.get("variant", "")),
        scale=float(arrays.get("scale", 1.0)),
        random_pose=bool(arrays.get("random_pose", False)),
        non_exact=bool(arrays.get("non_exact", False)),
        meshes=meshes,
        target_rotation=arrays.get("target_rotation"),
        **_target_kind(arrays, where),
    )


def _target_kind(arrays: dict[str, np.ndarray], where: str) -> dict:
    """The target-kind fields of a file's arrays (files from before them are complete)."""
    kind = str(arrays.get("target_kind", "complete"))
    scan_config = None
    if "scan_config" in arrays:
        try:
            scan_config = json.loads(str(arrays["scan_config"]))
        except json.JSONDecodeError as error:
            raise SampleFormatError(f"{where}: 'scan_config' is not JSON ({error})") from error
    complete = arrays.get("complete_points")
    check_target_kind(kind, scan_config, complete, where)
    viewpoints = arrays.get("viewpoints")
    check_viewpoints(kind, viewpoints, where)
    return {"target_kind": kind, "scan_config": scan_config, "complete_points": complete,
            "viewpoints": viewpoints}  # fmt: skip
