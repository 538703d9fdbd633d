import numpy as np

from gpat_env.data.geometry import sample_surface
from gpat_env.data.nonexact import PRIMITIVE_SIZES, closest_size, replace_part
from gpat_env.data.shapes import primitives as P


def test_library_is_every_multiset_of_five_dimensions():
    assert PRIMITIVE_SIZES.shape == (35, 3)
    assert len({tuple(s) for s in PRIMITIVE_SIZES}) == 35
    assert np.all(np.diff(PRIMITIVE_SIZES, axis=1) <= 0)  # sorted, largest first


def test_closest_size_ignores_axis_order():
    assert tuple(PRIMITIVE_SIZES[closest_size(np.array([0.12, 0.88, 0.31]))]) == (0.9, 0.3, 0.1)


def test_boxy_part_becomes_an_aligned_cuboid_and_round_part_an_ellipsoid(rng):
    slab = P.box((0.3, 0.9, 0.1)).mesh
    points, _ = sample_surface(slab, 500, rng)
    primitive, piece, _ = replace_part(points, np.array([0.3, 0.9, 0.1]), rng)
    assert primitive.kind == "cuboid"
    np.testing.assert_allclose(np.ptp(piece.mesh.vertices, axis=0), [0.3, 0.9, 0.1])
    ball = P.sphere(0.25).mesh
    points, _ = sample_surface(ball, 500, rng)
    primitive, _, _ = replace_part(points, np.array([0.5, 0.5, 0.5]), rng)
    assert primitive.kind == "ellipsoid"
