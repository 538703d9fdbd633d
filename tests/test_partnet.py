"""The PartNet loader on a tiny PartNet-format fixture written here."""

import json

import numpy as np
import pytest

from gpat_env.data.partnet import PartNetSource, level3_leaf_names, read_split


def _write_obj(path, size, offset):
    half = np.asarray(size) / 2
    corners = [[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)] * half + offset
    faces = [[1, 2, 4], [1, 4, 3], [5, 7, 8], [5, 8, 6], [1, 5, 6], [1, 6, 2],
             [3, 4, 8], [3, 8, 7], [1, 3, 7], [1, 7, 5], [2, 6, 8], [2, 8, 4]]  # fmt: skip
    lines = [f"v {x} {y} {z}" for x, y, z in corners] + [f"f {a} {b} {c}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture()
def partnet_root(tmp_path):
    """One stool: a seat and four legs, each leg made of two meshes (merged into one part)."""
    folder = tmp_path / "data" / "1234"
    (folder / "objs").mkdir(parents=True)
    _write_obj(folder / "objs" / "seat.obj", (0.5, 0.05, 0.5), (0, 0.45, 0))  # y-up
    legs = []
    for k, (x, z) in enumerate([(-0.2, -0.2), (0.2, -0.2), (-0.2, 0.2), (0.2, 0.2)]):
        _write_obj(folder / "objs" / f"leg{k}a.obj", (0.04, 0.2, 0.04), (x, 0.1, z))
        _write_obj(folder / "objs" / f"leg{k}b.obj", (0.04, 0.2, 0.04), (x, 0.3, z))
        legs.append({"name": "leg", "id": 10 + k, "objs": [f"leg{k}a", f"leg{k}b"]})
    hierarchy = [{"name": "chair", "id": 0, "children": [
        {"name": "chair_seat", "id": 1, "children": [
            {"name": "seat_surface", "id": 2, "children": [
                {"name": "seat_single_surface", "id": 3, "objs": ["seat"]}]}]},
        {"name": "chair_base", "id": 4, "children": [
            {"name": "regular_leg_base", "id": 5, "children": legs}]},
    ]}]  # fmt: skip
    (folder / "result_after_merging.json").write_text(json.dumps(hierarchy))
    (tmp_path / "Chair.test.json").write_text(json.dumps([{"anno_id": "1234", "model_id": "x"}]))
    return tmp_path


def test_loads_level3_parts_merged_and_z_up(partnet_root):
    source = PartNetSource.open(partnet_root / "data", "chair")
    obj = source.load_object("1234")
    assert sorted(obj.labels) == ["leg"] * 4 + ["seat_single_surface"]
    seat = obj.parts[obj.labels.index("seat_single_surface")]
    assert np.ptp(seat.mesh.vertices, axis=0) == pytest.approx([0.5, 0.5, 0.05])  # z-up now
    leg = obj.parts[obj.labels.index("leg")]
    assert len(leg.mesh.vertices) == 16 and np.ptp(leg.mesh.vertices[:, 2]) == pytest.approx(0.4)


def test_yields_the_same_samples(partnet_root, small_config):
    source = PartNetSource.open(partnet_root / "data", "chair")
    ids = read_split(partnet_root / "Chair.test.json")
    (sample,) = list(source.samples(ids, config=small_config))
    assert sample.num_parts == 5 and sample.category == "chair"
    legs = [k for k, label in enumerate(sample.part_labels) if label == "leg"]
    assert len(set(sample.equiv[legs])) == 1  # the four legs are one class


def test_errors_name_what_is_missing(partnet_root):
    source = PartNetSource.open(partnet_root / "data", "chair")
    with pytest.raises(FileNotFoundError, match="9999"):
        source.load_object("9999")
    with pytest.raises(ValueError, match="sofa"):
        PartNetSource.open(partnet_root / "data", "sofa")


def test_shipped_vocabularies():
    assert {"leg", "seat_single_surface", "wheel"} <= level3_leaf_names("chair")
    assert "display_screen" in level3_leaf_names("display")


def test_bad_annotations_are_skipped_with_their_reasons(partnet_root, small_config):
    """A part without meshes and a missing folder do not end the run; each is reported."""
    broken = partnet_root / "data" / "5678"
    (broken / "objs").mkdir(parents=True)
    hierarchy = json.loads(
        (partnet_root / "data" / "1234" / "result_after_merging.json").read_text()
    )
    hierarchy[0]["children"][0]["children"][0]["children"][0]["objs"] = []  # the seat's meshes
    (broken / "result_after_merging.json").write_text(json.dumps(hierarchy))
    source = PartNetSource.open(partnet_root / "data", "chair")
    skipped: list[str] = []
    samples = list(source.samples(["5678", "9999", "1234"], config=small_config, skipped=skipped))
    assert [s.variant for s in samples] == ["partnet/1234"]
    assert len(skipped) == 2
    assert skipped[0].startswith("5678: ") and "has no meshes" in skipped[0]
    assert skipped[1].startswith("9999: ") and "does not exist" in skipped[1]


def test_the_dataset_partnet_command_writes_samples_and_reports_skips(partnet_root, tmp_path):
    """``gpat dataset partnet`` end to end: the stool is written, the missing 9999 skipped."""
    from gpat_env.cli import main
    from gpat_env.data.sample import load_sample

    out = tmp_path / "out"
    assert main(["dataset", "partnet", "--root", str(partnet_root / "data"), "--category",
                 "chair", "--anno-ids", "1234,9999", "--out", str(out)]) == 0  # fmt: skip
    files = sorted(out.glob("*.npz"))
    assert len(files) == 1
    sample = load_sample(files[0])
    assert sample.num_parts == 5 and sample.category == "chair"
    assert sample.variant == "partnet/1234"
    index = json.loads((out / "index.json").read_text())
    assert len(index["samples"]) == 1 and index["samples"][0]["file"] == files[0].name
    assert index["samples"][0]["num_parts"] == 5
    assert len(index["skipped"]) == 1 and index["skipped"][0].startswith("9999: ")
