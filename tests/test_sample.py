import numpy as np
import pytest

from gpat_env.data.sample import AssemblySample, SampleFormatError, load_sample


def _arrays_equal(a: AssemblySample, b: AssemblySample) -> None:
    for key in ("target_points", "target_labels", "part_points", "gt_poses", "equiv"):
        got, want = getattr(a, key), getattr(b, key)
        assert got.dtype == want.dtype
        np.testing.assert_array_equal(got, want)
    assert a.part_labels == b.part_labels and a.category == b.category
    assert (a.variant, a.scale, a.random_pose, a.non_exact) == (
        b.variant,
        b.scale,
        b.random_pose,
        b.non_exact,
    )


def test_round_trip_is_exact(chair_sample, tmp_path):
    path = chair_sample.save(tmp_path / "s.npz")
    loaded = load_sample(path)
    _arrays_equal(loaded, chair_sample)
    assert len(loaded.meshes) == chair_sample.num_parts
    for got, want in zip(loaded.meshes, chair_sample.meshes):
        np.testing.assert_array_equal(got.mesh.vertices, want.mesh.vertices)
        np.testing.assert_array_equal(got.mesh.faces, want.mesh.faces)
        assert len(got.hulls) == len(want.hulls)
        for h, w in zip(got.hulls, want.hulls):
            np.testing.assert_array_equal(h, w)


def _rewrite(src, dst, drop=(), **replace):
    with np.load(src) as data:
        arrays = {k: data[k] for k in data.files if k not in drop}
    arrays.update(replace)
    np.savez(dst, **arrays)
    return dst


def test_missing_key_names_file_and_key(chair_sample, tmp_path):
    path = chair_sample.save(tmp_path / "s.npz")
    bad = _rewrite(path, tmp_path / "bad.npz", drop=("gt_poses",))
    with pytest.raises(SampleFormatError, match=r"bad\.npz.*gt_poses"):
        load_sample(bad)


def test_wrong_dtype_and_shape_are_named(chair_sample, tmp_path):
    path = chair_sample.save(tmp_path / "s.npz")
    bad = _rewrite(
        path, tmp_path / "dtype.npz", target_points=chair_sample.target_points.astype(np.float64)
    )
    with pytest.raises(SampleFormatError, match="target_points.*float32"):
        load_sample(bad)
    bad = _rewrite(path, tmp_path / "shape.npz", equiv=chair_sample.equiv[:-1])
    with pytest.raises(SampleFormatError, match="equiv.*shape"):
        load_sample(bad)
    bad = _rewrite(path, tmp_path / "mesh.npz", drop=("hull_counts",))
    with pytest.raises(SampleFormatError, match="hull_counts"):
        load_sample(bad)


def test_truncated_file_is_reported(chair_sample, tmp_path):
    path = chair_sample.save(tmp_path / "s.npz")
    data = path.read_bytes()
    cut = tmp_path / "cut.npz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(SampleFormatError, match=r"cut\.npz"):
        load_sample(cut)


def test_construction_validates(chair_sample):
    with pytest.raises(SampleFormatError, match="target_labels"):
        AssemblySample(
            target_points=chair_sample.target_points,
            target_labels=np.full(len(chair_sample.target_points), 99, dtype=np.int64),
            part_points=chair_sample.part_points,
            gt_poses=chair_sample.gt_poses,
            equiv=chair_sample.equiv,
            part_labels=chair_sample.part_labels,
            category="chair",
        )


def _bad_poses(kind, poses):
    poses = poses.copy()
    if kind == "sheared":
        poses[0, 0, 1] += 0.1
    elif kind == "mirrored":
        poses[0, :3, 0] *= -1
    else:  # a projective last row
        poses[0, 3, 0] = 0.5
    return poses


@pytest.mark.parametrize("kind", ["sheared", "mirrored", "last row"])
def test_a_pose_that_is_not_rigid_is_refused_naming_file_and_key(chair_sample, tmp_path, kind):
    src = chair_sample.save(tmp_path / "s.npz")
    bad = _rewrite(src, tmp_path / "bad.npz", gt_poses=_bad_poses(kind, chair_sample.gt_poses))
    with pytest.raises(SampleFormatError, match=r"bad\.npz: 'gt_poses'\[0\] is not a rigid pose"):
        load_sample(bad)


def test_meshes_rotations_and_part_counts_are_validated_at_load(chair_sample, tmp_path):
    src = chair_sample.save(tmp_path / "s.npz")
    with np.load(src) as data:
        faces, vertices = data["mesh_faces"], data["mesh_vertices"]
    cases = {
        "faces": ({"mesh_faces": faces.astype(np.float32)}, r"'mesh_faces' must be integers"),
        "negative": ({"mesh_faces": -faces}, r"'mesh_faces' must be >= 0"),
        "nan": ({"mesh_vertices": np.where(vertices == vertices[0], np.nan, vertices)},
                r"'mesh_vertices' contains non-finite values"),
        "rotation": ({"target_rotation": np.diag([1.0, 1.0, -1.0]).astype(np.float32)},
                     r"case\.npz: 'target_rotation'\[0\] is not a rigid pose"),
        "empty": ({"part_points": np.zeros((0, 10, 3), np.float32),
                   "gt_poses": np.zeros((0, 4, 4), np.float32), "equiv": np.zeros(0, np.int64),
                   "target_labels": np.full(len(chair_sample.target_points), -1)},
                  r"a sample needs at least 1 part"),
        "equiv": ({"equiv": np.full(chair_sample.num_parts, -2)}, r"'equiv' must be class ids"),
    }  # fmt: skip
    for replace, message in cases.values():
        case = _rewrite(src, tmp_path / "case.npz", **replace)
        with pytest.raises(SampleFormatError, match=message):
            load_sample(case)
