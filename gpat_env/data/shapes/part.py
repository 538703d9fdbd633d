"""Value types of the shape library: a labelled part and a part-segmented object."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gpat_env.data.geometry import Mesh, make_pose
from gpat_env.data.shapes.primitives import Piece


@dataclass(frozen=True)
class Part:
    """One fine-grained part: a PartNet level-3 leaf label and its solid in the object frame."""

    label: str
    piece: Piece

    @property
    def mesh(self) -> Mesh:
        return self.piece.mesh


@dataclass(frozen=True)
class ShapeObject:
    """A part-segmented object, z-up, in metres, standing on (or hanging from) z = 0."""

    category: str
    variant: str
    parts: tuple[Part, ...]

    def __post_init__(self) -> None:
        if not 2 <= len(self.parts) <= 20:
            raise ValueError(
                f"{self.category}/{self.variant} has {len(self.parts)} parts; expected 2 to 20"
            )

    @property
    def labels(self) -> list[str]:
        return [p.label for p in self.parts]


def uniform(rng: np.random.Generator, low: float, high: float) -> float:
    """One float uniform in [low, high)."""
    return float(rng.uniform(low, high))


def standing_on_floor(parts: list[Part]) -> list[Part]:
    """``parts`` moved vertically so that their lowest point is at z = 0."""
    low = min(float(p.mesh.vertices[:, 2].min()) for p in parts)
    lift = make_pose(np.eye(3), np.array([0.0, 0.0, -low]))
    return [Part(p.label, p.piece.transformed(lift)) for p in parts]
