import json
from dataclasses import replace

import numpy as np
import pytest

from gpat_env.data.categories import (
    COMPOSED_CATEGORIES,
    EXTRA_CATEGORIES,
    SPLITS,
    parse_categories,
    seed_split,
    split_seed,
)
from gpat_env.data.dataset import (
    SampleSpec,
    dataset_specs,
    generate_dataset,
    make_sample,
    sample_files,
)
from gpat_env.data.prepare import Scenario
from gpat_env.data.sample import load_sample


def test_splits_are_disjoint_by_construction():
    seeds = {split: {split_seed(split, i) for i in range(1000)} for split in SPLITS}
    assert not seeds["train"] & seeds["val"] and not seeds["train"] & seeds["test"]
    assert not seeds["val"] & seeds["test"]
    assert all(seed_split(split_seed(s, 7)) == s for s in SPLITS)


def test_same_spec_same_sample(small_config):
    spec = SampleSpec("chair", "val", 3, Scenario(random_pose=True, non_exact=True), small_config)
    a, b = make_sample(spec), make_sample(spec)
    np.testing.assert_array_equal(a.target_points, b.target_points)
    np.testing.assert_array_equal(a.gt_poses, b.gt_poses)


def test_unknown_names_list_the_valid_ones():
    with pytest.raises(ValueError, match="chair, lamp, faucet"):
        parse_categories("chair,sofa")
    with pytest.raises(ValueError, match="train, val, test"):
        make_sample(SampleSpec("chair", "dev", 0))
    with pytest.raises(ValueError, match="canonical_exact"):
        Scenario.from_name("upside_down")
    assert parse_categories("train") == ("chair", "lamp", "faucet")


def test_generate_writes_index_and_resumes(tmp_path, small_config):
    specs = dataset_specs("test", ("chair",), 3, seed=0, config=small_config)
    index = generate_dataset(specs, tmp_path, progress=False)
    entries = json.loads(index.read_text())["samples"]
    assert [e["instance"] for e in entries] == [0, 1, 2]
    files = sample_files(tmp_path)
    assert len(files) == 3
    first = load_sample(files[0])
    # a corrupt file is regenerated, complete files are kept
    files[1].write_bytes(b"not a zip")
    stamp = files[0].stat().st_mtime_ns
    generate_dataset(specs, tmp_path, progress=False)
    assert files[0].stat().st_mtime_ns == stamp
    load_sample(files[1])
    np.testing.assert_array_equal(load_sample(files[0]).target_points, first.target_points)


def test_generate_refuses_a_directory_of_other_point_counts(tmp_path, small_config):
    specs = dataset_specs("test", ("chair",), 1, seed=0, config=small_config)
    generate_dataset(specs, tmp_path, progress=False)
    stamp = sample_files(tmp_path)[0].stat().st_mtime_ns
    denser = replace(small_config, target_points=2 * small_config.target_points)
    with pytest.raises(ValueError, match=r"target and \d+ part points, not the \d+ and"):
        generate_dataset(dataset_specs("test", ("chair",), 1, config=denser), tmp_path,
                         progress=False)  # fmt: skip
    assert sample_files(tmp_path)[0].stat().st_mtime_ns == stamp  # nothing overwritten
    with pytest.raises(ValueError, match="categories is empty"):
        dataset_specs("test", (), 1)


def test_a_rejected_non_exact_object_is_replaced_by_the_next_of_its_split(
    monkeypatch, small_config
):
    import zlib

    from gpat_env.data import dataset
    from gpat_env.data.categories import generate_object
    from gpat_env.data.prepare import RejectedSample

    real = dataset.prepare_sample
    calls = []

    def reject_first(obj, scenario, rng, config, pose_rng, scan, scan_rng):
        calls.append(obj)
        if len(calls) == 1:
            raise RejectedSample("primitive assembly too far from its target")
        return real(obj, scenario, rng, config, pose_rng, scan, scan_rng)

    scenario = Scenario(random_pose=True, non_exact=True)
    spec = SampleSpec("lamp", "val", 2, scenario, small_config)
    monkeypatch.setattr(dataset, "prepare_sample", reject_first)
    retried = make_sample(spec)
    assert len(calls) == 2
    # attempt 1: the object of instance 2 + stride, with that seed's generators
    seed = split_seed("val", 2 + dataset._RETRY_STRIDE)
    key = zlib.crc32(b"lamp")
    direct = real(
        generate_object("lamp", seed), scenario, np.random.default_rng([seed, key, 1]),
        small_config, np.random.default_rng([seed, key, 2]),
    )  # fmt: skip
    assert retried.num_parts == direct.num_parts
    np.testing.assert_array_equal(retried.target_points, direct.target_points)
    np.testing.assert_array_equal(retried.gt_poses, direct.gt_poses)
    np.testing.assert_array_equal(retried.part_points, direct.part_points)
    # attempt 0 got the instance's own object, attempt 1 the retried seed's, another object
    own, other = generate_object("lamp", split_seed("val", 2)), generate_object("lamp", seed)
    for got, want in ((calls[0], own), (calls[1], other)):
        assert len(got.parts) == len(want.parts)
        for a, b in zip(got.parts, want.parts):
            np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    assert not np.array_equal(
        np.concatenate([p.mesh.vertices for p in own.parts]),
        np.concatenate([p.mesh.vertices for p in other.parts]),
    )


def test_every_attempt_rejected_names_the_sample(monkeypatch, small_config):
    from gpat_env.data import dataset
    from gpat_env.data.prepare import RejectedSample

    calls = []

    def reject(obj, scenario, rng, config, pose_rng, scan, scan_rng):
        calls.append(obj)
        raise RejectedSample("primitive assembly too far from its target")

    monkeypatch.setattr(dataset, "prepare_sample", reject)
    spec = SampleSpec("faucet", "test", 5, Scenario(non_exact=True), small_config)
    message = (
        rf"faucet test instance 5: every one of {dataset.MAX_ATTEMPTS} objects was rejected "
        r"for scenario canonical_nonexact"
    )
    with pytest.raises(RuntimeError, match=message):
        make_sample(spec)
    assert len(calls) == dataset.MAX_ATTEMPTS == 20


@pytest.mark.parametrize("category", [*EXTRA_CATEGORIES, *COMPOSED_CATEGORIES])
def test_training_only_categories_make_samples_in_every_split_and_scenario(category, small_config):
    """Each training-only category gives valid samples of every split and scenario: 2 to 20
    parts of its own vocabulary, every target point labelled with one of them, the ground
    truth placing the exact part clouds on the target."""
    from scipy.spatial import cKDTree

    from gpat_env.data.categories import part_vocabulary
    from gpat_env.data.geometry import apply_poses

    vocabulary = part_vocabulary(category)
    for split in ("train", "val", "test"):
        for random_pose in (False, True):
            for non_exact in (False, True):
                spec = SampleSpec(category, split, 2, Scenario(random_pose, non_exact),
                                  small_config)  # fmt: skip
                sample = make_sample(spec)
                n = sample.num_parts
                assert 2 <= n <= 20 and set(sample.part_labels) <= vocabulary
                assert sample.equiv.shape == (n,)
                assert sample.target_labels.min() >= 0 and sample.target_labels.max() < n
                if not non_exact:  # exact parts lie on the target where the truth puts them
                    posed = apply_poses(sample.gt_poses, sample.part_points).reshape(-1, 3)
                    tree = cKDTree(sample.target_points)
                    spacing = np.median(tree.query(sample.target_points, k=2)[0][:, 1])
                    gap = np.median(tree.query(posed)[0])  # as far as the target's own points
                    assert gap < 1.5 * spacing, (split, random_pose, gap, spacing)
