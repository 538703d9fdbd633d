"""Scanned targets (gpat_env/data/scan.py): known geometry, labels, determinism, and the sample,
dataset, benchmark and env paths that carry them."""

import json
from dataclasses import replace

import numpy as np
import pytest

from gpat_env.cli import main
from gpat_env.data.dataset import SampleSpec, make_sample
from gpat_env.data.prepare import Scenario
from gpat_env.data.sample import SampleFormatError, load_sample
from gpat_env.data.scan import ScanConfig, scan_meshes
from gpat_env.data.shapes.primitives import box, placed

SIDE = 0.5  # half the edge of the test boxes


def _box(centre) -> object:
    return placed(box((2 * SIDE, 2 * SIDE, 2 * SIDE)), centre).mesh


def _face_distance(points: np.ndarray, centre) -> np.ndarray:
    """Distance of each point to the surface of the cube at ``centre``."""
    local = np.abs(points - np.asarray(centre)) - SIDE
    outside = np.linalg.norm(np.maximum(local, 0), axis=1)
    return outside + np.minimum(local.max(axis=1), 0) * -1.0 * (local.max(axis=1) < 0)


def test_a_scanned_box_lies_on_its_faces_and_its_bottom_is_not_seen():
    """Cameras 30 degrees above the horizon: every point within the noise of a face (3
    sigma of the largest depth), none on the bottom face, points on the top and the sides."""
    config = ScanConfig(views=4, noise=0.001)
    points, labels = scan_meshes([_box((0, 0, 0))], np.eye(3), config, 3000,
                                 np.random.default_rng(0))  # fmt: skip
    radius = np.sqrt(3) * SIDE
    sigma = config.noise * radius * ((config.distance + 1) / config.distance) ** 2
    assert points.shape == (3000, 3) and np.all(labels == 0)
    assert np.abs(_face_distance(points, (0, 0, 0))).max() < 3 * sigma + 1e-6
    bottom = np.abs(points[:, 2] + SIDE) < 3 * sigma
    top = np.abs(points[:, 2] - SIDE) < 3 * sigma
    assert not bottom.any() and top.sum() > 300
    for axis in (0, 1):  # four cameras round it: each side is seen
        for sign in (-1, 1):
            assert (np.abs(points[:, axis] - sign * SIDE) < 3 * sigma).sum() > 100


def test_labels_of_scanned_points_are_the_part_they_lie_on():
    centres = [(-0.6, 0, 0), (0.6, 0, 0)]
    points, labels = scan_meshes([_box(c) for c in centres], np.eye(3), ScanConfig(noise=0.0),
                                 4000, np.random.default_rng(0))  # fmt: skip
    nearest = np.argmin([np.abs(_face_distance(points, c)) for c in centres], axis=0)
    assert set(labels.tolist()) == {0, 1}
    assert np.mean(labels == nearest) > 0.999


def test_the_same_seed_gives_the_same_scan_and_another_seed_other_noise():
    meshes, config = [_box((0, 0, 0))], ScanConfig()
    a, la = scan_meshes(meshes, np.eye(3), config, 1000, np.random.default_rng(5))
    b, lb = scan_meshes(meshes, np.eye(3), config, 1000, np.random.default_rng(5))
    c, _ = scan_meshes(meshes, np.eye(3), config, 1000, np.random.default_rng(6))
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(la, lb)
    assert not np.array_equal(a, c)


def test_a_turned_object_is_scanned_from_its_upright_frame():
    """The cameras follow the upright frame: a cube turned by R scans as the cube scanned
    upright, turned (the same surface; farthest point sampling picks other points of it)."""
    from scipy.spatial.transform import Rotation

    rotation = Rotation.from_euler("xyz", [0.4, -1.1, 2.0]).as_matrix()
    config = ScanConfig(noise=0.0)
    upright, _ = scan_meshes([_box((0, 0, 0))], np.eye(3), config, 2000,
                             np.random.default_rng(0))  # fmt: skip
    turned_box = _box((0, 0, 0))
    turned_box = type(turned_box)(turned_box.vertices @ rotation.T, turned_box.faces)
    turned, _ = scan_meshes([turned_box], rotation, config, 2000, np.random.default_rng(0))
    back = turned @ rotation  # into the upright frame
    assert not (np.abs(back[:, 2] + SIDE) < 1e-3).any()  # still no bottom
    from scipy.spatial import cKDTree

    spacing = 2 * SIDE / np.sqrt(2000 / 5)  # five faces seen
    assert cKDTree(upright).query(back)[0].mean() < 0.5 * spacing
    assert cKDTree(back).query(upright)[0].mean() < 0.5 * spacing


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"views": 0}, r"scan views=0: expected an integer >= 1"),
        ({"noise": -1.0}, r"scan noise=-1\.0: expected >= 0"),
        ({"fov": 200.0}, r"scan fov=200\.0: expected \(0\.0, 180\.0\]"),
        ({"distance": 1.5}, r"scan distance=1\.5: the object's bounding sphere does not fit"),
        ({"edge": float("nan")}, r"scan edge=nan: expected a finite number"),
    ],
)
def test_scan_options_are_checked(fields, message):
    with pytest.raises(ValueError, match=message):
        ScanConfig(**fields)


def test_a_scan_sample_is_its_complete_twin_with_another_target(tmp_path, small_config):
    spec = SampleSpec("chair", "val", 1, Scenario(random_pose=True, non_exact=True), small_config)
    complete = make_sample(spec)
    scanned = make_sample(replace(spec, scan=ScanConfig()))
    np.testing.assert_array_equal(scanned.gt_poses, complete.gt_poses)
    np.testing.assert_array_equal(scanned.part_points, complete.part_points)
    np.testing.assert_array_equal(scanned.complete_points, complete.target_points)
    assert scanned.target_kind == "scan" and complete.target_kind == "complete"
    assert len(scanned.target_points) == len(complete.target_points)
    loaded = load_sample(scanned.save(tmp_path / "scan.npz"))
    assert loaded.scan_config == ScanConfig().to_dict()
    np.testing.assert_array_equal(loaded.target_points, scanned.target_points)
    # its cameras, in the target frame: 3 of them, alike far from the object's centre
    assert complete.viewpoints is None and scanned.viewpoints.shape == (3, 3)
    np.testing.assert_array_equal(loaded.viewpoints, scanned.viewpoints)
    middle = 0.5 * (scanned.complete_points.min(axis=0) + scanned.complete_points.max(axis=0))
    distances = np.linalg.norm(scanned.viewpoints - middle, axis=1)
    assert np.ptp(distances) < 0.02 * distances.min()
    with pytest.raises(SampleFormatError, match="a complete target has no 'viewpoints'"):
        replace(complete, viewpoints=scanned.viewpoints)
    # the picture shows the scan beside the complete target
    assert main(["dataset", "show", str(tmp_path / "scan.npz"), "--out",
                 str(tmp_path / "scan.png")]) == 0  # fmt: skip
    assert (tmp_path / "scan.png").stat().st_size > 10_000


def _scan_bench(out, scenario: str, num: int, flags: list[str]) -> dict:
    """``gpat bench`` of the oracle on ``num`` scans of ``scenario`` with ``flags``: its
    results' config, and the scenario's PA as ``pa``."""
    assert main(["bench", "--planners", "oracle", "--num", str(num), "--scenarios", scenario,
                 "--target", "scan", *flags, "--out", str(out)]) == 0  # fmt: skip
    run = json.loads((out / "results.json").read_text())
    return {"config": run["config"], "pa": run["planners"]["oracle"]["scenarios"][scenario]["pa"]}


def test_generate_bench_and_env_run_on_scanned_targets(tmp_path, capsys):
    out = tmp_path / "data"
    assert main(["dataset", "generate", "--categories", "table", "--num", "1", "--split", "test",
                 "--target", "scan", "--scan-views", "2", "--out", str(out)]) == 0  # fmt: skip
    (entry,) = json.loads((out / "index.json").read_text())["samples"]
    assert entry["target"] == "scan" and entry["file"].endswith("_scan.npz")
    assert main(["dataset", "generate", "--num", "1", "--scan-views", "2", "--out",
                 str(tmp_path / "x")]) == 2  # fmt: skip
    assert "--scan-views without --target scan would do nothing" in capsys.readouterr().err
    assert main(["bench", "--planners", "oracle", "--num", "1", "--scenarios",
                 "unseen_category_random_nonexact", "--target", "scan", "--out",
                 str(tmp_path / "bench")]) == 0  # fmt: skip
    results = json.loads((tmp_path / "bench" / "results.json").read_text())
    assert results["config"]["scan"]["views"] == 3
    cell = results["planners"]["oracle"]["scenarios"]["unseen_category_random_nonexact"]
    assert 0.5 <= cell["pa"] <= 1.0 and cell["seg_acc"] == 1.0
    table = (tmp_path / "bench" / "results.md").read_text()
    assert "targets: scans (3 views" in table and "parts no camera saw placed" in table
    # a chair and a lamp whose bulb no camera sees: placed, it is accurate; left, it is not
    hidden = _scan_bench(tmp_path / "placed", "unseen_instance_canonical_exact", 2, [])
    unused = _scan_bench(tmp_path / "unused", "unseen_instance_canonical_exact", 2,
                         ["--no-hidden-parts"])  # fmt: skip
    assert hidden["config"]["hidden_parts"] is True and unused["config"]["hidden_parts"] is False
    assert "parts no camera saw left unused" in (tmp_path / "unused" / "results.md").read_text()
    assert hidden["pa"] > unused["pa"]
    # a bed's and a cabinet's boards seen in part: fit to what the cameras saw, more are right
    fit = _scan_bench(tmp_path / "fit", "unseen_category_random_nonexact", 4, [])
    boxes = _scan_bench(tmp_path / "boxes", "unseen_category_random_nonexact", 4,
                        ["--no-scan-fit"])  # fmt: skip
    assert fit["config"]["scan_fit"] is True and boxes["config"]["scan_fit"] is False
    assert "poses fit to what the cameras saw" in (tmp_path / "fit" / "results.md").read_text()
    assert "box poses, not fit" in (tmp_path / "boxes" / "results.md").read_text()
    assert fit["pa"] > boxes["pa"]
    import gymnasium as gym

    env = gym.make("GPATAssembly-v0", control_mode="plan", target="scan", num_parts=(2, 4),
                   scan=ScanConfig(views=2))  # fmt: skip
    obs, info = env.reset(seed=3)
    sample = env.unwrapped.sample
    assert sample.target_kind == "scan" and sample.scan_config["views"] == 2
    np.testing.assert_array_equal(info["viewpoints"], sample.viewpoints)  # its 2 cameras
    assert info["viewpoints"].shape == (2, 3)
    np.testing.assert_array_equal(obs["target_points"], sample.target_points)
    env.close()
    with pytest.raises(ValueError, match=r"with target='complete' would do nothing"):
        gym.make("GPATAssembly-v0", scan=ScanConfig(views=2))


def test_the_side_by_side_table_gives_each_scenarios_ratio():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parent.parent / "benchmarks" / "bench_scan.py"
    spec = importlib.util.spec_from_file_location("bench_scan", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    cell = {"unseen_instance_canonical_exact": {"pa": 0.8}}
    table = bench.side_by_side({"planners": {"gpat": {"scenarios": cell}}},
                               {"planners": {"gpat": {"scenarios": {
                                   "unseen_instance_canonical_exact": {"pa": 0.6}}}}})  # fmt: skip
    assert "| gpat | 80.0 -> 60.0 (0.75) | - |" in table


def test_a_rollout_on_a_scan_places_the_part_no_camera_saw():
    """The env gives the scan's cameras in ``info``; the rollout fits the seen parts' poses to
    the scan and hands the plan's unused part (this lamp's bulb, inside its shade) to
    planner/hidden.py, which places it."""
    import gymnasium as gym

    from gpat_env.evaluation.rollout import run_episode
    from planner import load_planner

    env = gym.make("GPATAssembly-v0", control_mode="plan", target="scan", categories=["lamp"],
                   num_parts=(4, 6))  # fmt: skip
    seen = {}
    record = run_episode(env, load_planner("oracle"), 2, on_plan=lambda s, p: seen.update(plan=p))
    sample = env.unwrapped.sample
    hidden = seen["plan"].info["hidden_parts"]
    assert hidden and all(np.sum(sample.target_labels == k) < 3 for k in hidden)
    assert seen["plan"].used.all() and record["num_parts"] == sample.num_parts
    # the parts the cameras saw were fit to the scan first (planner/scan_fit.py)
    seen_parts = [k for k in range(sample.num_parts) if k not in hidden]
    assert seen["plan"].info["scan_fit_parts"] == seen_parts
    env.close()
