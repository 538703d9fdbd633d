"""Shape augmentations keep the ground truth exact (planner/gpat/augment.py)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from gpat_env.data.dataset import SampleSpec, make_sample, sample_files
from gpat_env.data.geometry import make_pose
from gpat_env.data.prepare import Scenario
from gpat_env.data.sample import load_sample
from planner.gpat.augment import (
    AXIS_ROTATIONS,
    Augmentation,
    arrayed,
    detail_piece,
    detailed,
    detailed_at_random,
    merged,
    outward_normal,
    part_subset,
    scrambled,
    scrambled_at_random,
    standing_on,
    stretched,
    with_target_points,
)
from planner.gpat.data import Item, TrainingSet, build_cache, prefix, stored_points


@pytest.fixture(scope="module")
def chair() -> Item:
    sample = make_sample(SampleSpec("chair", "train", 3, Scenario(False, False)))
    return Item.from_sample(sample, 3072, 128)


def worst_fit(item: Item) -> float:
    """Largest over parts of the mean distance of the posed part to its labelled target points."""
    errors = []
    for k in range(len(item.parts)):
        posed = item.parts[k] @ item.gt_poses[k, :3, :3].T + item.gt_poses[k, :3, 3]
        errors.append(cKDTree(item.target[item.labels == k]).query(posed)[0].mean())
    return float(max(errors))


@settings(max_examples=10, deadline=None)
@given(st.lists(st.floats(0.5, 2.0), min_size=3, max_size=3))
def test_stretch_keeps_the_ground_truth(chair: Item, factors: list[float]) -> None:
    out = stretched(chair, np.array(factors))
    # posed parts still cover their labelled target points (the exact sample fits to ~2 %)
    assert worst_fit(out) < 0.03
    assert np.ptp(out.parts, axis=1).max() == pytest.approx(1.0, abs=1e-5)
    assert np.abs(out.target.mean(axis=0)).max() < 1e-5
    assert (out.labels == chair.labels).all()


def test_stretch_by_known_factors(chair: Item) -> None:
    out = stretched(chair, np.array([2.0, 1.0, 1.0]))
    centred = chair.target - chair.target.mean(axis=0)
    # x doubled relative to y and z, whatever the renormalisation
    ratio = np.ptp(out.target, axis=0) / np.ptp(centred, axis=0)
    assert ratio[0] / ratio[1] == pytest.approx(2.0, rel=1e-4)
    assert ratio[2] / ratio[1] == pytest.approx(1.0, rel=1e-4)
    identity = stretched(chair, np.ones(3))
    assert np.allclose(identity.target, centred * (1 / np.ptp(chair.parts, 1).max()), atol=1e-5)


def test_part_subset_keeps_the_chosen_parts(chair: Item) -> None:
    keep = np.array([0, 2, 3])
    out = part_subset(chair, keep)
    assert len(out.parts) == 3 and set(np.unique(out.labels)) == {0, 1, 2}
    assert len(out.target) == sum((chair.labels == k).sum() for k in keep)
    assert (out.equiv == chair.equiv[keep]).all()
    assert worst_fit(out) < 0.03
    assert np.abs(out.target.mean(axis=0)).max() < 1e-5


@pytest.fixture(scope="module")
def lamp() -> Item:
    sample = make_sample(SampleSpec("lamp", "train", 5, Scenario(False, False)))
    return Item.from_sample(sample, 3072, 128)


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2**31))
def test_merge_keeps_both_ground_truths(chair: Item, lamp: Item, seed: int) -> None:
    augmentation = Augmentation(merge=1.0, max_parts=20)
    out = augmentation.merged_with(lamp, chair, np.random.default_rng(seed))
    n = len(lamp.parts)
    assert n < len(out.parts) <= 20  # the 16-part chair is cut to fit
    # every posed part covers its labelled target points (sparser: two objects share the points)
    assert worst_fit(out) < 0.045
    assert np.ptp(out.parts, axis=1).max() == pytest.approx(1.0, abs=1e-5)
    assert np.abs(out.target.mean(axis=0)).max() < 1e-5
    assert len(out.target) == len(lamp.target) and set(np.unique(out.labels)) == set(
        range(len(out.parts))
    )
    assert set(out.equiv[:n]).isdisjoint(out.equiv[n:])  # no part of one equals one of the other
    # the partner sits beside the first object: their target boxes barely overlap
    first, second = out.target[out.labels < n], out.target[out.labels >= n]
    overlap = np.minimum(first.max(0), second.max(0)) - np.maximum(first.min(0), second.min(0))
    assert overlap.min() <= 1e-6


def test_merge_by_a_known_transform(chair: Item, lamp: Item) -> None:
    rotation = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])  # 90 degrees about z
    out = merged(lamp, chair, rotation, 0.5, np.array([5.0, 0, 0]))
    n = len(lamp.parts)
    # the chair's part shapes are halved before the renormalisation, the lamp's unchanged
    ratio = np.ptp(out.parts[n:], axis=1) / np.ptp(chair.parts, axis=1)
    base = np.ptp(out.parts[:n], axis=1) / np.ptp(lamp.parts, axis=1)
    assert np.allclose(ratio / base.mean(), 0.5, rtol=1e-4) and np.allclose(base, base.mean())
    # its pose rotations are turned by the rotation
    assert np.allclose(out.gt_poses[n:, :3, :3], rotation @ chair.gt_poses[:, :3, :3], atol=1e-5)
    # the two objects are 5 (renormalised) apart along x
    first, second = out.target[out.labels < n], out.target[out.labels >= n]
    gap = second.mean(0) - first.mean(0)
    assert gap[0] > 4 * base.mean() and abs(gap[2]) < gap[0] / 5


def test_merge_keeps_unlabelled_points_unlabelled(chair: Item, lamp: Item) -> None:
    partner = replace(
        chair, labels=np.where(np.arange(len(chair.labels)) % 7 == 0, -1, chair.labels)
    )
    out = merged(lamp, partner, np.eye(3), 1.0, np.array([5.0, 0, 0]))
    second = out.target[:, 0] > out.target[:, 0].mean()  # the partner: 5 apart along x
    assert (out.labels[second] == -1).sum() > 0 and (out.labels[~second] == -1).sum() == 0
    assert set(out.labels[second]) - {-1} <= set(range(len(lamp.parts), len(out.parts)))


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2**31))
def test_array_keeps_the_ground_truth(chair: Item, seed: int) -> None:
    out = Augmentation.arrayed_at_random(chair, np.random.default_rng(seed), 4)
    n, copies = len(chair.parts), len(out.parts) - len(chair.parts)
    assert 1 <= copies <= 4 and len(out.target) == len(chair.target)
    # the copies are of one part, in its equivalence class
    source = int(np.flatnonzero((chair.parts == out.parts[n]).all(axis=(1, 2)))[0])
    assert (out.parts[n:] == chair.parts[source]).all() and (
        out.equiv[n:] == chair.equiv[source]
    ).all()
    assert (out.equiv[:n] == chair.equiv).all() and np.abs(out.target.mean(axis=0)).max() < 1e-5

    # exact ground truth: every labelled point, carried into its part's frame by its pose,
    # is one of the source part's own points there (FPS only thins them: a copy crossing
    # another part can keep few points, so coverage is not asserted)
    def in_part_frame(item: Item, k: int) -> np.ndarray:
        pose = item.gt_poses[k].astype(np.float64)
        return (item.target[item.labels == k] - pose[:3, 3]) @ pose[:3, :3]

    for k, origin in enumerate([*range(n), *[source] * copies]):
        own = cKDTree(in_part_frame(chair, origin))
        assert own.query(in_part_frame(out, k))[0].max() < 1e-5


def test_array_copies_only_parts_with_target_points(chair: Item) -> None:
    # a merged item's small part may have no points in the prefix: it is never copied
    emptied = replace(chair, labels=np.where(chair.labels == 0, 1, chair.labels))
    for seed in range(30):
        out = Augmentation.arrayed_at_random(emptied, np.random.default_rng(seed), 2)
        assert not (out.parts[len(chair.parts) :] == chair.parts[0]).all(axis=(1, 2)).any()


def test_array_by_a_known_shift(chair: Item) -> None:
    # one part extent and a gap apart along z: the copies overlap nothing of the part
    shift = np.array([0.0, 0.0, np.ptp(chair.target[chair.labels == 3, 2]) + 0.3])
    out = arrayed(chair, 3, shift, 2)
    n = len(chair.parts)
    # copy j sits j shifts from the part, in pose and in target points
    steps = out.gt_poses[n:, :3, 3] - out.gt_poses[3, :3, 3]
    assert np.allclose(steps, [shift, 2 * shift], atol=1e-5)
    assert np.allclose(out.gt_poses[n:, :3, :3], chair.gt_poses[3, :3, :3])
    centres = [out.target[out.labels == k].mean(axis=0) for k in (3, n, n + 1)]
    assert np.allclose(centres[1] - centres[0], shift, atol=0.02)
    assert np.allclose(centres[2] - centres[0], 2 * shift, atol=0.02)
    # the other parts keep their poses relative to the part
    relative = chair.gt_poses[:, :3, 3] - chair.gt_poses[3, :3, 3]
    assert np.allclose(out.gt_poses[:n, :3, 3] - out.gt_poses[3, :3, 3], relative, atol=1e-5)


def boxes(item: Item) -> np.ndarray:
    """(N, 2, 3) corners of each part's labelled target points."""
    return np.stack([[item.target[item.labels == k].min(0), item.target[item.labels == k].max(0)]
                     for k in range(len(item.parts))])  # fmt: skip


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_scramble_keeps_the_ground_truth_and_the_parts(chair: Item, seed: int) -> None:
    out = scrambled_at_random(chair, np.random.default_rng(seed))
    assert worst_fit(out) < 0.03
    assert (out.parts == chair.parts).all() and (out.equiv == chair.equiv).all()
    assert np.abs(out.target.mean(axis=0)).max() < 1e-5
    assert (np.bincount(out.labels) == np.bincount(chair.labels)).all()  # labels kept
    # each part turned by an axis rotation: its box keeps its extents up to a permutation
    for before, after in zip(boxes(chair), boxes(out), strict=True):
        assert np.allclose(np.sort(np.ptp(before, 0)), np.sort(np.ptp(after, 0)), atol=1e-5)
    # every part touches (within the largest gap, 0.05) the box of some other part
    corners = boxes(out)
    for k in range(len(corners)):
        others = np.delete(corners, k, axis=0)
        apart = np.maximum(others[:, 0] - corners[k, 1], corners[k, 0] - others[:, 1])
        assert apart.max(axis=1).min() <= 0.05 + 1e-5


def test_scramble_by_a_known_move(chair: Item) -> None:
    count, turn = len(chair.parts), AXIS_ROTATIONS[5]
    rotations, offsets = np.repeat(np.eye(3)[None], count, axis=0), np.zeros((count, 3))
    rotations[2], offsets[2] = turn, [0.0, 3.0, 0.0]
    out = scrambled(chair, rotations, offsets)

    def centre(item: Item, k: int) -> np.ndarray:
        return item.target[item.labels == k].mean(axis=0)

    recentring = centre(chair, 0) - centre(out, 0)  # part 0 stays; only the recentring moves it
    for k in range(count):
        expected = centre(chair, k) if k != 2 else turn @ centre(chair, 2) + offsets[2]
        assert np.allclose(centre(out, k) + recentring, expected, atol=1e-5)
        pose = chair.gt_poses[k].astype(np.float64)
        if k == 2:
            pose[:3, :3], pose[:3, 3] = turn @ pose[:3, :3], turn @ pose[:3, 3] + offsets[2]
        assert np.allclose(out.gt_poses[k, :3, :3], pose[:3, :3], atol=1e-6)
        assert np.allclose(out.gt_poses[k, :3, 3] + recentring, pose[:3, 3], atol=1e-5)


def test_bad_augmentation_input_is_named(chair: Item) -> None:
    with pytest.raises(ValueError, match="stretch factors"):
        stretched(chair, np.array([1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="part subset"):
        part_subset(chair, np.array([0, 0]))
    with pytest.raises(ValueError, match="subset=1.5"):
        Augmentation(subset=1.5)
    with pytest.raises(ValueError, match="merge rotation"):
        merged(chair, chair, 2 * np.eye(3), 1.0, np.zeros(3))
    with pytest.raises(ValueError, match="merge rotation"):  # a reflection
        merged(chair, chair, np.diag([1.0, 1.0, -1.0]), 1.0, np.zeros(3))
    with pytest.raises(ValueError, match="array of part 16"):
        arrayed(chair, 16, np.zeros(3), 1)
    with pytest.raises(ValueError, match=r"x 0: expected 3 numbers"):
        arrayed(chair, 0, np.ones(3), 0)
    with pytest.raises(ValueError, match="at most 0 copies"):
        Augmentation.arrayed_at_random(chair, np.random.default_rng(0), 0)
    with pytest.raises(ValueError, match="repeat_copies=0"):
        Augmentation(repeat=1.0, repeat_copies=0)
    count = len(chair.parts)
    with pytest.raises(ValueError, match=r"scramble of 16 parts with rotations \(3, 3\)"):
        scrambled(chair, np.eye(3), np.zeros((count, 3)))
    with pytest.raises(ValueError, match="scramble rotations"):
        scrambled(chair, -np.repeat(np.eye(3)[None], count, 0), np.zeros((count, 3)))
    with pytest.raises(ValueError, match="scramble=-0.1"):
        Augmentation(scramble=-0.1)
    with pytest.raises(ValueError, match="no room under 16"):
        Augmentation(merge=1.0, max_parts=16).merged_with(chair, chair, np.random.default_rng(0))


def test_augmented_draws_have_the_model_sizes(chair: Item) -> None:
    data = TrainingSet([chair], [chair], 1024, augmentation=Augmentation(stretch=1.0, subset=1.0))
    batch = data.draw(4, np.random.default_rng(0))
    assert batch.target.shape == (4, 1024, 3)
    counts = batch.part_mask.sum(dim=1)
    assert (counts >= 8).all() and (counts <= 16).all() and counts.min() < 16  # 16-part chair
    for b in range(4):  # every label names a real part of its item
        assert int(batch.labels[b].max()) < int(counts[b])
    merging = TrainingSet([chair], [chair], 1024, augmentation=Augmentation(merge=1.0))
    merged_batch = merging.draw(3, np.random.default_rng(0))
    assert merged_batch.target.shape == (3, 1024, 3) and (merged_batch.part_mask.sum(1) == 20).all()
    rows = TrainingSet([chair], [chair], 1024, augmentation=Augmentation(repeat=1.0))
    counts = rows.draw(4, np.random.default_rng(0)).part_mask.sum(dim=1)
    assert ((counts > 16) & (counts <= 20)).all()  # 1-4 copies added to the 16 parts
    layouts = TrainingSet([chair], [chair], 1024, augmentation=Augmentation(scramble=1.0))
    scrambled_batch = layouts.draw(2, np.random.default_rng(0))
    assert (
        scrambled_batch.target.shape == (2, 1024, 3)
        and (scrambled_batch.part_mask.sum(1) == 16).all()
    )
    short = prefix(chair, 5000)
    assert len(short.target) == 5000 and (short.target[3072:4000] == chair.target[:928]).all()


def test_training_with_augmentation_resumes_and_keeps_its_options(tmp_path):
    from planner.gpat.checkpoint import read_checkpoint
    from planner.gpat.train import TrainConfig, train

    options = TrainConfig(steps=2, batch_size=2, cache_instances=2, val_every=100,
                          val_samples=3, ckpt_every=1, workers=1, stretch=0.5, subset=0.5,
                          merge=0.5, repeat=0.5, scramble=0.5,
                          cache_dir=str(tmp_path / "cache"))  # fmt: skip
    train(options, tmp_path / "run", progress=False)
    longer = TrainConfig(**{**options.__dict__, "steps": 3})
    final = train(longer, tmp_path / "run", resume=True, progress=False)
    assert final.exists()
    for path in (final, tmp_path / "run" / "last.pt"):  # it went on from step 2 to step 3
        assert read_checkpoint(path)["step"] == 3
    # a record at each run's last step (validation every 100 steps): the first's kept
    history = read_checkpoint(final)["history"]
    assert [record["step"] for record in history] == [2, 3]
    assert json.loads((tmp_path / "run" / "history.json").read_text())[-1]["step"] == 3
    changed = TrainConfig(**{**options.__dict__, "steps": 4, "subset": 0.0})
    with pytest.raises(ValueError, match=r"\['subset'\]"):
        train(changed, tmp_path / "run", resume=True, progress=False)


def test_detail_by_a_known_pose(chair: Item) -> None:
    piece = detail_piece("box", np.array([0.05, 0.1, 0.02]))
    assert np.allclose(np.ptp(piece.mesh.vertices, axis=0), [0.1, 0.05, 0.02])  # sorted
    poses = np.stack([make_pose(np.eye(3), [2.0, 0.0, 0.0]), make_pose(np.eye(3), [0, 3.0, 0])])
    out = detailed(chair, piece, poses, np.random.default_rng(0))
    n = len(chair.parts)
    assert len(out.parts) == n + 2 and len(out.target) == len(chair.target)
    assert (out.equiv[n:] == chair.equiv.max() + 1).all() and (out.equiv[:n] == chair.equiv).all()
    assert np.allclose(np.ptp(out.parts[n], axis=0), [0.1, 0.05, 0.02], atol=0.01)
    assert worst_fit(out) < 0.03  # every part, old and new, on its own target points
    # the copies sit where their poses put them, relative to the chair's parts
    shift = out.gt_poses[0, :3, 3] - chair.gt_poses[0, :3, 3]  # the recentring
    assert np.allclose(out.gt_poses[n:, :3, 3] - shift, poses[:, :3, 3], atol=1e-5)
    centres = np.stack([out.target[out.labels == k].mean(axis=0) for k in (n, n + 1)])
    assert np.allclose(centres - shift, poses[:, :3, 3], atol=0.01)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_details_sit_on_the_parts(chair: Item, seed: int) -> None:
    out = detailed_at_random(chair, np.random.default_rng(seed), 4)
    n = len(chair.parts)
    assert n + 1 <= len(out.parts) <= n + 4 and len(set(out.equiv[n:])) == 1
    assert worst_fit(replace(out, parts=out.parts[:n], gt_poses=out.gt_poses[:n])) < 0.03
    shift = out.gt_poses[0, :3, 3] - chair.gt_poses[0, :3, 3]  # the recentring
    surface = cKDTree(chair.target + shift)  # the parts' points before the FPS dropped some
    for k in range(n, len(out.parts)):
        assert np.ptp(out.parts[k], axis=0).max() <= 0.2 + 1e-6  # a small part
        posed = out.parts[k] @ out.gt_poses[k, :3, :3].T + out.gt_poses[k, :3, 3]
        own = out.target[out.labels == k]
        # its target points lie on it: inside its cloud's box, grown by 5 % of the box's
        # longest side for a curved side's sampling (1500 seeds: at most 3.5 %); a mean
        # distance to them is no test where the FPS left one or two (a flat detail may keep
        # none)
        local = (own - out.gt_poses[k, :3, 3]) @ out.gt_poses[k, :3, :3]
        grow = 0.05 * np.ptp(out.parts[k], axis=0).max()
        assert (local >= out.parts[k].min(axis=0) - grow).all()
        assert (local <= out.parts[k].max(axis=0) + grow).all()
        # it touches a part: one of its points lies within 0.02 of that part's surface
        # (300 seeds: at most 0.0195; the target's spacing is about 0.036)
        assert surface.query(posed)[0].min() < 0.025


def board_item() -> Item:
    """A 1.2 x 1.2 board, 0.1 thick (its cloud: the box corners), of which the target holds
    the middle of the top face (z = 0.05, points 0-399) and of the bottom one (400-799)."""
    grid = np.stack(np.meshgrid(np.linspace(0, 1, 20), np.linspace(0, 1, 20)), -1).reshape(-1, 2)
    top, bottom = np.c_[grid, np.full(len(grid), 0.05)], np.c_[grid, np.full(len(grid), -0.05)]
    board = np.concatenate([top, bottom]).astype(np.float32)
    corners = np.array([[x, y, z] for x in (-0.1, 1.1) for y in (-0.1, 1.1) for z in (-0.05, 0.05)])
    return Item(board, np.zeros(len(board), dtype=np.int64), corners[None].astype(np.float32),
                np.eye(4, dtype=np.float32)[None], np.zeros(1, dtype=np.int64))  # fmt: skip


@pytest.mark.parametrize("seed", range(6))
def test_a_detail_stands_on_the_surface_it_touches(seed: int) -> None:
    board = board_item()
    out = detailed_at_random(board, np.random.default_rng(seed), 1)
    pose = out.gt_poses[1].astype(np.float64)
    pose[:3, 3] -= out.gt_poses[0, :3, 3]  # undo the recentring: the board's frame
    extents = np.ptp(out.parts[1], axis=0)  # along the detail's axes
    # one of its axes lies along the board's normal (z): that is the axis it stands on
    along = np.abs(pose[2, :3])
    axis = int(np.argmax(along))
    assert np.isclose(along[axis], 1.0, atol=1e-5)
    # its centre is 0.1-0.5 of its height above the face it touches (sunk 0-40 %)
    height = abs(pose[2, 3]) - 0.05
    assert 0.1 * extents[axis] - 0.01 <= height <= 0.5 * extents[axis] + 0.01


@pytest.mark.parametrize("kind", ["box", "ellipsoid", "cylinder"])
@pytest.mark.parametrize("extents", [(0.2, 0.05, 0.04), (0.1, 0.09, 0.02), (0.1, 0.1, 0.1)])
def test_detail_pieces_are_in_their_canonical_frame(kind: str, extents) -> None:
    vertices = detail_piece(kind, np.array(extents)).mesh.vertices
    size = np.ptp(vertices, axis=0)
    assert size[0] >= size[1] - 1e-9 >= size[2] - 2e-9  # decreasing along x, y, z
    assert np.allclose(vertices.min(axis=0) + vertices.max(axis=0), 0.0, atol=1e-9)  # centred
    assert np.isclose(size[0], max(extents), rtol=0.02)


def test_outward_normal_of_a_posed_box() -> None:
    # a 0.6 x 0.4 x 0.1 box cloud, turned 90 degrees about z and moved to (1, 2, 3)
    corners = np.array([[x, y, z] for x in (-0.3, 0.3) for y in (-0.2, 0.2) for z in (-0.05, 0.05)])
    turn = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    pose = make_pose(turn, [1.0, 2.0, 3.0])
    # target points: on the top face (z), on the +x end (turned onto +y), on the -y side
    # (turned onto +x), each a little inside its face
    local = np.array([[0.1, 0.05, 0.049], [0.29, 0.0, 0.0], [0.0, -0.19, 0.01]])
    world = (local @ turn.T + pose[:3, 3]).astype(np.float32)
    item = Item(world, np.zeros(3, dtype=np.int64), corners[None].astype(np.float32),
                pose[None].astype(np.float32), np.zeros(1, dtype=np.int64))  # fmt: skip
    for anchor, normal in enumerate(([0, 0, 1], [0, 1, 0], [1, 0, 0])):
        assert np.allclose(outward_normal(item, anchor), normal, atol=1e-6)
    with pytest.raises(ValueError, match="target point 0: it belongs to no part"):
        outward_normal(replace(item, labels=np.array([-1, 0, 0])), 0)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=3, max_size=3), st.integers(0, 2),
       st.floats(0, 2 * np.pi))  # fmt: skip
def test_standing_on_puts_an_axis_along_the_normal(vector, axis, angle) -> None:
    vector = np.asarray(vector)
    if np.linalg.norm(vector) < 1e-3:
        return
    normal = vector / np.linalg.norm(vector)
    rotation = standing_on(normal, axis, angle)
    assert np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9)
    assert np.isclose(np.linalg.det(rotation), 1.0)
    assert np.allclose(rotation[:, axis], normal)


def test_outward_normal_of_a_board() -> None:
    item = board_item()
    for anchor in (0, 19, 210, 399):  # corners and middle of the top face's points
        assert np.allclose(outward_normal(item, anchor), [0, 0, 1], atol=1e-6)
        assert np.allclose(outward_normal(item, 400 + anchor), [0, 0, -1], atol=1e-6)


def test_bad_detail_input_is_named(chair: Item) -> None:
    piece = detail_piece("ellipsoid", np.array([0.1, 0.05, 0.05]))
    with pytest.raises(ValueError, match=r"detail poses \(4, 4\)"):
        detailed(chair, piece, np.eye(4), np.random.default_rng(0))
    with pytest.raises(ValueError, match="detail poses: expected rotations"):
        detailed(chair, piece, np.diag([1.0, 1.0, -1.0, 1.0])[None], np.random.default_rng(0))
    with pytest.raises(ValueError, match="detail kind 'cone'"):
        detail_piece("cone", np.ones(3))
    with pytest.raises(ValueError, match="at most 0 copies"):
        detailed_at_random(chair, np.random.default_rng(0), 0)
    with pytest.raises(ValueError, match="detail=1.5"):
        Augmentation(detail=1.5)
    with pytest.raises(ValueError, match="detail_copies=0"):
        Augmentation(detail=1.0, detail_copies=0)


def test_detailed_draws_add_small_parts(chair: Item) -> None:
    data = TrainingSet([chair], [chair], 1024, augmentation=Augmentation(detail=1.0))
    batch = data.draw(4, np.random.default_rng(0))
    counts = batch.part_mask.sum(dim=1)
    assert batch.target.shape == (4, 1024, 3) and ((counts > 16) & (counts <= 20)).all()


def test_the_cache_holds_the_points_an_augmented_model_reads(tmp_path):
    """A model that reads more than the default 5000 target points gets a cache of that many;
    a cache of fewer than the model and its augmentation's reserve read is refused."""
    exact, _ = build_cache(tmp_path / "cache", 1, target_points=6000)
    assert len(load_sample(sample_files(exact)[0]).target_points) == 6000
    augmentation = Augmentation(subset=0.5)
    assert stored_points(2000, augmentation) == 6000 and stored_points(2000, Augmentation()) == 2000
    folders = (tmp_path / "cache" / "exact", tmp_path / "cache" / "nonexact")
    assert (
        len(TrainingSet.load(folders, 2000, 64, augmentation=augmentation).exact[0].target) == 6000
    )
    with pytest.raises(ValueError, match=r"6000 target points, fewer than the 7500 this model"):
        TrainingSet.load(folders, 2500, 64, augmentation=augmentation)


def test_a_subset_of_parts_without_target_points_gets_one_that_has_some(chair: Item) -> None:
    """A part can have no target points (inside another, or too small for the target's FPS:
    the random compositions make both); a merge or subset that drew only such parts used to
    end the run. The draw keeps its parts when one has points, else swaps one in."""
    hidden = replace(chair, labels=np.where(chair.labels == 0, -1, chair.labels))
    rng = np.random.default_rng(0)
    np.testing.assert_array_equal(with_target_points(hidden, np.array([0, 2]), rng), [0, 2])
    swapped = with_target_points(hidden, np.array([0]), rng)
    assert len(swapped) == 1 and swapped[0] != 0
    kept = part_subset(hidden, swapped)
    assert len(kept.parts) == 1 and (kept.labels == 0).all()
    with pytest.raises(ValueError, match=r"part subset \[0\]: the kept parts have no target"):
        part_subset(hidden, np.array([0]))
    # the augmentation's merge of a partner whose parts mostly lack points runs through
    partner = replace(chair, labels=np.where(chair.labels >= 1, -1, chair.labels))
    augmentation = Augmentation(merge=1.0, max_parts=len(chair.parts) + 1)
    for seed in range(20):
        merged_item = augmentation.merged_with(chair, partner, np.random.default_rng(seed))
        assert (merged_item.labels >= 0).any()
