"""Parts no camera saw (planner/hidden.py): the space carved from a scan's cameras on known
geometry, and a hidden part placed in it."""

import numpy as np
import pytest

from gpat_env.data.geometry import apply_pose, sample_surface
from gpat_env.data.metrics import PART_ACCURACY_THRESHOLD, chamfer_distance
from gpat_env.data.scan import ScanConfig, scan_meshes, scan_viewpoints
from gpat_env.data.shapes.primitives import box, placed
from planner.hidden import HiddenSpaceConfig, hidden_space, place_hidden
from planner.plan import Plan

HALF, WALL, INNER = 0.5, 0.04, 0.3  # the shell's half side and wall, the hidden cube's side


def _shell() -> list:
    """Six plates closing a cube of side ``2 HALF``: a box nothing inside of is seen."""
    plates = []
    for axis in range(3):
        for sign in (-1, 1):
            size = np.full(3, 2 * HALF)
            size[axis] = WALL
            centre = np.zeros(3)
            centre[axis] = sign * (HALF - WALL / 2)
            plates.append(placed(box(tuple(size)), tuple(centre)).mesh)
    return plates


def _scan(meshes: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    config = ScanConfig(noise=0.001)
    points, labels = scan_meshes(meshes, np.eye(3), config, 3000, np.random.default_rng(0))
    return points, labels, scan_viewpoints(meshes, np.eye(3), config)


def test_a_cube_inside_a_closed_shell_is_placed_inside_it():
    """The cube gets no scanned point, so the plan leaves it unused; it is placed in the
    shell's hidden inside, accurate by the paper's threshold, and the seen plates stay put."""
    cube_at = np.array([0.05, -0.05, 0.0])
    meshes = [*_shell(), placed(box((INNER, INNER, INNER)), tuple(cube_at)).mesh]
    points, labels, cameras = _scan(meshes)
    assert 6 not in labels  # no camera saw the cube
    parts = np.stack([sample_surface(m, 500, np.random.default_rng(k))[0]
                      for k, m in enumerate(meshes)])  # fmt: skip (each part in place)
    poses = np.tile(np.eye(4), (7, 1, 1))
    used = np.array([True] * 6 + [False])
    plan = place_hidden(Plan(poses, used), points, parts, cameras)
    assert plan.used.all() and plan.info["hidden_parts"] == [6]
    np.testing.assert_array_equal(plan.poses[:6], poses[:6])
    placed_cube = apply_pose(plan.poses[6], parts[6])
    assert np.linalg.norm(placed_cube.mean(axis=0) - cube_at) < 0.1
    assert chamfer_distance(placed_cube, parts[6]) < PART_ACCURACY_THRESHOLD


def test_the_hidden_space_of_a_solid_cube_is_behind_its_seen_faces():
    """Cameras 30 degrees above: the space above the top face is seen empty (beyond two voxels:
    the carving keeps a voxel's margin, and a bin at an edge holds nearer points), the cube's
    inside is not."""
    cube = placed(box((2 * HALF, 2 * HALF, 2 * HALF)), (0.0, 0.0, 0.0)).mesh
    points, _, cameras = _scan([cube])
    config = HiddenSpaceConfig()
    space = hidden_space(points, cameras, config)
    voxel = 2 * HALF / (config.resolution - 1)
    assert len(space) > 0 and space[:, 2].max() <= HALF + 2 * voxel
    assert np.linalg.norm(space, axis=1).min() <= voxel  # the centre is hidden


def test_a_plan_using_every_part_is_returned_as_it_is():
    points, _, cameras = _scan(_shell())
    plan = Plan(np.tile(np.eye(4), (2, 1, 1)), np.ones(2, dtype=bool))
    assert place_hidden(plan, points, np.zeros((2, 10, 3)), cameras) is plan


@pytest.mark.parametrize(
    ("viewpoints", "message"),
    [(np.zeros((0, 3)), r"viewpoints: expected a non-empty \(K, 3\) array, got \(0, 3\)"),
     (np.zeros(3), r"viewpoints: expected a non-empty \(K, 3\) array, got \(3,\)")],
)  # fmt: skip
def test_bad_viewpoints_are_refused(viewpoints, message):
    with pytest.raises(ValueError, match=message):
        hidden_space(np.random.default_rng(0).normal(size=(50, 3)), viewpoints)


@pytest.mark.parametrize(
    ("fields", "message"),
    [({"resolution": 1}, "resolution=1"), ({"bin_spacings": 0}, "bin_spacings=0"),
     ({"min_voxels": 0}, "min_voxels=0")],
)  # fmt: skip
def test_hidden_space_options_are_checked(fields, message):
    with pytest.raises(ValueError, match=message):
        HiddenSpaceConfig(**fields)
