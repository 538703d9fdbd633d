import numpy as np
import pytest

from gpat_env.data.shapes import primitives as P


def _signed_volume(mesh) -> float:
    a, b, c = (mesh.vertices[mesh.faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def _is_closed(mesh) -> bool:
    edges = np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]], mesh.faces[:, [2, 0]]])
    directed = {tuple(e) for e in edges.tolist()}
    return len(directed) == len(edges) and all((b, a) in directed for a, b in directed)


PIECES = {
    "box": (P.box((1, 2, 3)), 6.0),
    "cylinder": (P.cylinder(0.5, 2.0, segments=64), np.pi * 0.25 * 2),
    "sphere": (P.sphere(1.0, segments=64), 4 / 3 * np.pi),
    "cone": (P.cone(1.0, 3.0, segments=64), np.pi),
    "torus": (P.torus(1.0, 0.2), 2 * np.pi**2 * 1.0 * 0.04),
    "ellipsoid": (P.ellipsoid((1, 2, 3), segments=64), 4 / 3 * np.pi * 0.5 * 1 * 1.5),
    "bevelled": (P.bevelled_box((1, 1, 1), 0.1), None),
    "rounded": (P.rounded_box((1, 1, 0.3)), None),
    "tube": (P.tube(P.bent_path((0.5, 0.5), 0.2, np.pi / 2), 0.05), None),
}


@pytest.mark.parametrize("name", sorted(PIECES))
def test_pieces_are_closed_outward_and_of_the_right_volume(name):
    piece, volume = PIECES[name]
    assert _is_closed(piece.mesh), name
    got = _signed_volume(piece.mesh)
    assert got > 0, f"{name} faces point inward"
    if volume is not None:
        assert got == pytest.approx(volume, rel=0.05)  # polygonal approximation


def test_swept_pieces_have_one_convex_hull_per_segment():
    path = P.bent_path((0.5, 0.5), 0.2, np.pi / 2)
    piece = P.tube(path, 0.05)
    assert len(piece.hulls) == len(path) - 1
    assert len(P.box((1, 1, 1)).hulls) == 1


def test_lathe_rejects_non_increasing_heights():
    with pytest.raises(ValueError, match="increase"):
        P.lathe(np.array([1.0, 1.0]), np.array([1.0, 0.0]))
