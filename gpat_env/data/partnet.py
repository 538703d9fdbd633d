"""PartNet v0 loader: the same samples from real CAD models, for those who have PartNet.

Expected layout (PartNet v0 as distributed):

- ``<data_root>/<anno_id>/result_after_merging.json``: the part hierarchy, a list holding the
  root node; each node has ``name``, optional ``objs`` (mesh file stems) and ``children``.
- ``<data_root>/<anno_id>/objs/<stem>.obj``: the meshes.
- A level-3 statistics file (``partnet_dataset/stats/after_merging_label_ids/Chair-level-3.txt``),
  lines ``id path kind``; copies ship in ``gpat_env/data/partnet_level3`` and are the default.
- Optionally a split file (``partnet_dataset/stats/train_val_test_split/Chair.test.json``), a
  list of ``{"anno_id": ...}``.

Mapping: a node whose path (names joined by '/') is listed in the level-3 file and that has no
listed descendant is one part; all meshes of its subtree are merged into it, labelled with the
path's last component. PartNet is y-up; meshes are turned z-up (x, y, z) -> (x, -z, y). Objects
with fewer than 2 or more than 20 parts are skipped, as in the paper.
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from gpat_env.data.geometry import Mesh, merge_meshes
from gpat_env.data.prepare import RejectedSample, SampleConfig, Scenario, prepare_sample
from gpat_env.data.sample import AssemblySample
from gpat_env.data.shapes.part import Part, ShapeObject
from gpat_env.data.shapes.primitives import Piece


class UnusableObject(ValueError):
    """A PartNet object the benchmark cannot use: fewer than 2 or more than 20 parts, or a
    part without meshes."""


_Y_UP_TO_Z_UP = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])


_SHIPPED = Path(__file__).parent / "partnet_level3"


def shipped_stats_file(category: str) -> Path:
    """The level-3 statistics file shipped with this package for a category."""
    name = "".join(word.capitalize() for word in category.split("_"))
    path = _SHIPPED / f"{name}-level-3.txt"
    if not path.exists():
        known = sorted(p.name.split("-")[0] for p in _SHIPPED.glob("*-level-3.txt"))
        raise ValueError(f"no shipped level-3 file for category {category!r}; have {known}")
    return path


def level3_leaf_names(category: str) -> frozenset[str]:
    """Last path components of a category's level-3 parts (the labels parts may carry)."""
    return frozenset(
        p.rsplit("/", 1)[-1] for p in read_level3_vocabulary(shipped_stats_file(category))
    )


def read_level3_vocabulary(stats_file: str | Path) -> frozenset[str]:
    """The level-3 part paths listed in a PartNet statistics file."""
    paths = set()
    for number, line in enumerate(Path(stats_file).read_text().splitlines(), 1):
        fields = line.split()
        if not fields:
            continue
        if len(fields) < 2:
            raise ValueError(f"{stats_file}:{number}: expected 'id path kind', got {line!r}")
        paths.add(fields[1])
    if not paths:
        raise ValueError(f"{stats_file} lists no part paths")
    return frozenset(paths)


def read_split(split_file: str | Path) -> list[str]:
    """Annotation ids of a PartNet split file."""
    return [str(entry["anno_id"]) for entry in json.loads(Path(split_file).read_text())]


def _subtree_objs(node: dict) -> list[str]:
    stems = list(node.get("objs", []))
    for child in node.get("children", []):
        stems += _subtree_objs(child)
    return list(dict.fromkeys(stems))


def _collect_parts(
    node: dict, prefix: str, vocabulary: frozenset[str]
) -> list[tuple[str, list[str]]]:
    path = f"{prefix}/{node['name']}" if prefix else node["name"]
    below = [
        p for child in node.get("children", []) for p in _collect_parts(child, path, vocabulary)
    ]
    if below:
        return below
    if path in vocabulary:
        return [(path, _subtree_objs(node))]
    return []


def _read_obj(path: Path) -> Mesh:
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist")
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except ValueError as error:
        raise UnusableObject(f"{path}: unreadable mesh ({error})") from error
    return Mesh(
        np.asarray(mesh.vertices, dtype=float) @ _Y_UP_TO_Z_UP.T,
        np.asarray(mesh.faces, dtype=np.int64),
    )


@dataclass(frozen=True)
class PartNetSource:
    """PartNet v0 objects of one category."""

    data_root: Path
    category: str
    vocabulary: frozenset[str]

    @staticmethod
    def open(
        data_root: str | Path, category: str, stats_file: str | Path | None = None
    ) -> PartNetSource:
        """Objects under ``data_root``; ``stats_file`` defaults to the shipped level-3 file."""
        root = Path(data_root)
        if not root.is_dir():
            raise FileNotFoundError(f"PartNet data root {root} is not a directory")
        stats = shipped_stats_file(category) if stats_file is None else stats_file
        return PartNetSource(root, category, read_level3_vocabulary(stats))

    def load_object(self, anno_id: str) -> ShapeObject:
        """The part-segmented object of one annotation (ValueError when unusable)."""
        folder = self.data_root / str(anno_id)
        hierarchy_file = folder / "result_after_merging.json"
        if not hierarchy_file.exists():
            raise FileNotFoundError(f"{hierarchy_file} does not exist")
        roots = json.loads(hierarchy_file.read_text())
        groups = [g for root in roots for g in _collect_parts(root, "", self.vocabulary)]
        if not 2 <= len(groups) <= 20:
            raise UnusableObject(f"{hierarchy_file}: {len(groups)} level-3 parts, expected 2 to 20")
        parts = []
        for path, stems in groups:
            if not stems:
                raise UnusableObject(f"{hierarchy_file}: part {path} has no meshes")
            meshes = [_read_obj(folder / "objs" / f"{stem}.obj") for stem in stems]
            merged = merge_meshes(meshes)
            parts.append(Part(path.rsplit("/", 1)[-1], Piece(merged, (merged.vertices,))))
        return ShapeObject(self.category, f"partnet/{anno_id}", tuple(parts))

    def samples(
        self,
        anno_ids: list[str],
        scenario: Scenario = Scenario(),
        config: SampleConfig = SampleConfig(),
        seed: int = 0,
        skipped: list[str] | None = None,
    ) -> Iterator[AssemblySample]:
        """Samples of the given annotations, skipping objects that are missing, unusable
        (:class:`UnusableObject`: part counts, a part without meshes, an unreadable mesh) or
        whose (non-exact) primitive assembly is rejected; each skip is appended to ``skipped``
        as ``"ANNO_ID: reason"``. Any other error is raised."""
        for anno_id in anno_ids:
            try:
                obj = self.load_object(anno_id)
                rng = np.random.default_rng([seed, zlib.crc32(str(anno_id).encode())])
                sample = prepare_sample(obj, scenario, rng, config)
            except (UnusableObject, RejectedSample, FileNotFoundError) as error:
                if skipped is not None:  # one bad annotation does not end a dataset's run
                    skipped.append(f"{anno_id}: {error}")
                continue
            yield sample
