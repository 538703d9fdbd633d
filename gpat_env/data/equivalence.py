"""Geometric equivalence of parts (the official rule).

Two parts are equivalent when they carry the same semantic label and their oriented-box sizes,
sorted, agree within 10 % relative: ``|a_k - b_k| <= rtol * max(a_k, b_k)`` for k = 1..3.
Classes are the connected components of that relation, numbered in order of first appearance.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

EQUIVALENCE_RTOL = 0.1


def equivalence_classes(
    labels: Sequence[str], extents: np.ndarray, rtol: float = EQUIVALENCE_RTOL
) -> np.ndarray:
    """Class id (N,) int64 of each part from its label and its (N, 3) box extents."""
    extents = np.asarray(extents, dtype=float)
    if extents.shape != (len(labels), 3):
        raise ValueError(f"extents must have shape ({len(labels)}, 3), got {extents.shape}")
    extents = np.sort(extents, axis=1)
    same_label = np.array(labels)[:, None] == np.array(labels)[None, :]
    a, b = extents[:, None, :], extents[None, :, :]
    close = np.all(np.abs(a - b) <= rtol * np.maximum(a, b), axis=-1)
    _, components = connected_components(csr_matrix(same_label & close), directed=False)
    return renumber(components)


def renumber(classes: np.ndarray) -> np.ndarray:
    """Relabel class ids 0, 1, 2, ... in order of first appearance."""
    _, first, inverse = np.unique(classes, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    return order[inverse].astype(np.int64)
