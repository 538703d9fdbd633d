"""The GPAT model, its loss, training loop and checkpoints, on tiny configurations."""

import itertools
import os

import numpy as np
import pytest
import torch

from planner.gpat.checkpoint import CheckpointError, load_model, read_checkpoint, save_checkpoint
from planner.gpat.config import GPATConfig, preset
from planner.gpat.data import Batch, BatchStream, Item, TrainingSet, collate
from planner.gpat.loss import match_labels, regression_loss, segmentation_loss
from planner.gpat.model import (
    GPAT,
    LocalAttention,
    LocalShape,
    Neighbourhood,
    gather_rows,
    point_logits,
    rotation_from_6d,
)
from planner.gpat.planner import GPATPlanner, pick_device

TINY = dict(hidden=32, heads=2, k_schedule=(8, 16, 64), num_tokens=64, target_input_points=128,
            part_input_points=32, pointnet_widths=(16, 32), max_parts=20)  # fmt: skip


def tiny(kind="gpat") -> GPATConfig:
    return GPATConfig(kind=kind, **TINY)


def _batch(b=2, n=4, seed=0):
    rng = np.random.default_rng(seed)
    items = []
    for k in range(b):
        count = n - k  # different part counts: padding
        sizes = np.array([[0.3, 0.1, 0.1], [0.3, 0.1, 0.1], [0.1, 0.3, 0.05], [0.05, 0.05, 0.4]])
        parts = (rng.normal(size=(count, 32, 3)) * sizes[:count, None]).astype(np.float32)
        offsets = rng.normal(size=(count, 3))
        poses = np.tile(np.eye(4, dtype=np.float32), (count, 1, 1))
        poses[:, :3, 3] = offsets
        target = np.concatenate([p + o for p, o in zip(parts, offsets)]).astype(np.float32)
        labels = np.repeat(np.arange(count), 32)
        order = (
            rng.permutation(len(target))[:128]
            if len(target) >= 128
            else rng.permutation(len(target))
        )
        target, labels = target[order], labels[order]
        if len(target) < 128:  # pad by repetition
            reps = int(np.ceil(128 / len(target)))
            target, labels = np.tile(target, (reps, 1))[:128], np.tile(labels, reps)[:128]
        equiv = np.arange(count)
        equiv[:2] = 0  # the first two parts are equivalent
        items.append(Item(target, labels.astype(np.int64), parts, poses, equiv.astype(np.int64)))
    return collate(items)


@pytest.mark.parametrize("kind", ["gpat", "tf", "reg"])
def test_output_shapes(kind):
    model = GPAT(tiny(kind)).eval()
    batch = _batch()
    out = model(batch.target, batch.parts, batch.part_mask)
    b, n = batch.part_mask.shape
    assert out.token_xyz.shape == (b, 64, 3)
    if kind == "reg":
        assert out.pose.shape == (b, n, 9) and out.logits is None
    else:
        assert out.logits.shape == (b, 64, n)
        assert torch.isinf(out.logits[1, :, -1]).all()  # the padded part is masked
        assert point_logits(out, batch.target).shape == (b, 128, n)


def test_the_local_shape_branch_sees_relative_positions_and_grows_a_model_unchanged(tmp_path):
    """``LocalShape`` is blind to a translation of the points with their tokens and not to a
    change of shape; a model grown with it from a checkpoint without it gives the same logits
    (the branch starts at zero) until it is trained; other configurations are refused."""
    from dataclasses import replace

    from planner.gpat.train import load_initial_weights

    torch.manual_seed(0)
    branch = LocalShape((8, 16), 32)
    torch.nn.init.normal_(branch.project.weight)  # a trained branch: not zero
    points = torch.randn(1, 40, 3)
    groups = torch.randint(0, 40, (1, 6, 5))
    centres = points[:, :6]
    feature = branch(points, centres, groups)
    shift = torch.tensor([0.3, -2.0, 5.0])
    torch.testing.assert_close(branch(points + shift, centres + shift, groups), feature)
    stretched = points * torch.tensor([1.0, 1.0, 3.0])
    assert not torch.allclose(branch(stretched, stretched[:, :6], groups), feature)
    assert torch.count_nonzero(LocalShape((8, 16), 32)(points, centres, groups)) == 0

    plain = GPAT(tiny()).eval()
    save_checkpoint(tmp_path / "plain.pt", plain)
    grown = GPAT(replace(tiny(), local_shape=True)).eval()
    load_initial_weights(grown, tmp_path / "plain.pt")
    batch = _batch()
    torch.testing.assert_close(
        grown(batch.target, batch.parts, batch.part_mask).logits,
        plain(batch.target, batch.parts, batch.part_mask).logits,
    )
    save_checkpoint(tmp_path / "grown.pt", grown)
    with pytest.raises(ValueError, match=r"grown.pt has another configuration than the run"):
        load_initial_weights(GPAT(tiny()), tmp_path / "grown.pt")  # a branch is never dropped
    with pytest.raises(ValueError, match=r"plain.pt has another configuration than the run"):
        load_initial_weights(GPAT(replace(tiny(), hidden=16)), tmp_path / "plain.pt")


def test_local_attention_equals_the_dense_masked_definition():
    """Bias MLP on the K neighbour offsets, scattered, = MLP(p_i - p_j) on all pairs, masked."""
    torch.manual_seed(0)
    attention = LocalAttention(hidden=16, heads=2, dropout=0.0).eval()
    x, xyz = torch.randn(2, 40, 16), torch.randn(2, 40, 3)
    distances = torch.cdist(xyz, xyz)
    got = attention.forward_local(x, Neighbourhood.of(xyz, distances, 8))
    inside = torch.zeros_like(distances, dtype=torch.bool)
    inside.scatter_(2, distances.topk(8, dim=-1, largest=False).indices, True)
    bias = attention.position(xyz.unsqueeze(2) - xyz.unsqueeze(1)).permute(0, 3, 1, 2)
    bias = bias.masked_fill(~inside[:, None], float("-inf"))
    q, k, v = (attention._split(f(x)) for f in (attention.query, attention.key, attention.value))
    out = torch.nn.functional.scaled_dot_product_attention(q, k, v, attn_mask=bias)
    expected = attention.out(out.transpose(-3, -2).flatten(-2))
    torch.testing.assert_close(got, expected, rtol=1e-5, atol=1e-6)
    # a token's output ignores tokens outside its neighbourhood
    far = distances[0, 0].argmax()
    moved = x.clone()
    moved[0, far] += 10.0
    changed = attention.forward_local(moved, Neighbourhood.of(xyz, distances, 8))
    torch.testing.assert_close(changed[0, 0], got[0, 0])


def test_a_neighbourhoods_prefix_is_the_smaller_neighbourhood_and_rows_gather_exactly():
    torch.manual_seed(0)
    xyz = torch.randn(2, 50, 3)
    distances = torch.cdist(xyz, xyz)
    wide, narrow = Neighbourhood.of(xyz, distances, 16), Neighbourhood.of(xyz, distances, 5)
    assert torch.equal(wide.nearest(5).index, narrow.index)
    assert torch.equal(wide.nearest(5).relative, narrow.relative)
    assert torch.equal(narrow.index[..., 0], torch.arange(50).expand(2, -1))  # itself first
    with pytest.raises(ValueError, match="17 nearest of 16"):
        wide.nearest(17)
    values, index = torch.randn(2, 50, 7), narrow.index
    expected = torch.stack([values[b][index[b]] for b in range(2)])  # (B, T, K, C)
    assert torch.equal(gather_rows(values, index), expected)


def test_tf_ablation_is_global_and_presets_match_the_paper():
    assert all(not layer.local for layer in GPAT(tiny("tf")).layers)
    assert [layer.local for layer in GPAT(tiny("gpat")).layers] == [True, True, False]
    paper = preset("paper")
    assert (paper.hidden, paper.heads, paper.layers, paper.num_tokens) == (256, 4, 8, 500)
    assert paper.k_schedule == (16, 16, 32, 32, 64, 64, 500, 500)
    with pytest.raises(ValueError, match="preset"):
        preset("huge")


def test_permuting_parts_permutes_the_segmentation():
    torch.manual_seed(0)
    model = GPAT(tiny()).eval()
    batch = _batch(b=1, n=4)
    slots = torch.arange(4)[None]
    out = model(batch.target, batch.parts, batch.part_mask, slots)
    perm = torch.tensor([2, 0, 3, 1])
    out_p = model(batch.target, batch.parts[:, perm], batch.part_mask[:, perm], slots[:, perm])
    torch.testing.assert_close(out_p.logits, out.logits[..., perm], atol=1e-4, rtol=1e-4)


def test_equivalence_aware_loss_ignores_permutations_of_equivalent_labels():
    torch.manual_seed(0)
    logits = torch.randn(1, 50, 3)
    labels = torch.tensor([[0] * 20 + [1] * 20 + [2] * 10])
    swapped = torch.tensor([[1] * 20 + [0] * 20 + [2] * 10])
    equiv = torch.tensor([[0, 0, 1]])
    a, _ = segmentation_loss(logits, labels, equiv)
    b, _ = segmentation_loss(logits, swapped, equiv)
    assert torch.isclose(a, b)
    plain = [segmentation_loss(logits, y, torch.tensor([[0, 1, 2]]))[0] for y in (labels, swapped)]
    assert not torch.isclose(plain[0], plain[1])
    assert torch.isclose(a, torch.minimum(*plain))  # the cheaper of the two labellings
    # the matched labels are the cheapest assignment
    log_probs = np.log(np.array([[0.9, 0.1], [0.9, 0.1], [0.1, 0.9]]))
    np.testing.assert_array_equal(
        match_labels(log_probs, np.array([1, 1, 0]), np.array([0, 0])), [0, 0, 1]
    )


def test_part_balanced_loss_weighs_every_part_alike():
    torch.manual_seed(1)
    logits = torch.randn(2, 40, 3)
    labels = torch.tensor([[0] * 30 + [1] * 8 + [2] * 2, [1] * 25 + [0] * 10 + [-1] * 5])
    equiv = torch.tensor([[0, 1, 2], [0, 1, -1]])  # the second sample has two parts
    terms = -torch.log_softmax(logits, -1).gather(2, labels.clamp(min=0)[..., None])[..., 0]
    # known answers: a = 0 the mean over the 75 labelled points, a = 1 the mean over the five
    # (sample, part) pairs of each part's mean term
    per_point = terms[labels >= 0].mean()
    per_part = torch.stack(
        [terms[b][labels[b] == i].mean() for b, n in ((0, 3), (1, 2)) for i in range(n)]
    ).mean()
    torch.testing.assert_close(segmentation_loss(logits, labels, equiv)[0], per_point)
    torch.testing.assert_close(segmentation_loss(logits, labels, equiv, 1.0)[0], per_part)
    half = segmentation_loss(logits, labels, equiv, 0.5)[0]
    weights = torch.cat([labels[b][labels[b] >= 0].bincount()[labels[b][labels[b] >= 0]]
                         for b in range(2)]).float() ** -0.5  # fmt: skip
    torch.testing.assert_close(half, (weights * terms[labels >= 0]).sum() / weights.sum())
    # still blind to permutations of equivalent labels
    same = torch.tensor([[0, 0, 1], [0, 1, -1]])
    swapped = labels.clone()
    swapped[0, :30], swapped[0, 30:38] = 1, 0
    a = segmentation_loss(logits, labels, same, 1.0)[0]
    b = segmentation_loss(logits, swapped, same, 1.0)[0]
    torch.testing.assert_close(a, b)
    for bad in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="part_balance"):
            segmentation_loss(logits, labels, equiv, bad)
    from planner.gpat.train import TrainConfig

    with pytest.raises(ValueError, match="part_balance=2.0"):
        TrainConfig(part_balance=2.0)  # refused before any training


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("steps", 0, "steps=0: expected an integer >= 1"),
        ("batch_size", 2.5, "batch_size=2.5: expected an integer >= 1"),
        ("val_every", -1, "val_every=-1: expected an integer >= 1"),
        ("lr", float("nan"), "lr=nan: expected a finite value > 0"),
        ("lr", 0.0, "lr=0.0: expected a finite value > 0"),
        ("nonexact_fraction", 1.5, r"nonexact_fraction=1.5: expected \[0, 1\]"),
        ("merge", 1.5, r"augmentation merge=1.5: expected a value in \[0, 1\]"),
        ("seed", -1, "seed=-1: expected an integer >= 0"),
        ("preset", "huge", "unknown preset 'huge'; expected one of paper, small"),
        ("model", "cnn", "unknown model kind 'cnn'"),
    ],
)
def test_training_options_are_checked(option, value, message):
    from planner.gpat.train import TrainConfig

    with pytest.raises(ValueError, match=message):
        TrainConfig(**{option: value})


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("heads", 0, "heads=0: expected an integer >= 1"),
        ("pool_neighbours", 0, "pool_neighbours=0: expected an integer >= 1"),
        ("pointnet_widths", (), r"pointnet_widths=\(\): expected widths >= 1"),
        ("k_schedule", (0, 500), r"k_schedule=\(0, 500\): expected one k >= 1 per layer"),
        ("dropout", 1.0, r"dropout=1.0: expected \[0, 1\)"),
        ("hidden", 130, r"hidden \(130\) must be divisible by heads \(4\)"),
    ],
)
def test_model_sizes_are_checked(option, value, message):
    with pytest.raises(ValueError, match=message):
        GPATConfig(**{option: value})


def test_bad_training_options_are_refused_before_any_work(tmp_path, capsys):
    from gpat_env.cli import main

    for flags in (["--steps", "0"], ["--merge", "1.5"]):
        assert main(["train", "--out", str(tmp_path / "run"), *flags]) == 2
        assert f"{flags[0][2:]}={flags[1]}" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()  # no cache built, nothing written


def test_regression_loss_is_zero_on_truth_and_matches_equivalents():
    poses = torch.eye(4).repeat(1, 3, 1, 1)
    poses[0, :, :3, 3] = torch.tensor([[0.0, 0, 0], [1, 0, 0], [0, 2, 0]])
    pred = torch.zeros(1, 3, 9)
    pred[0, :, :3] = poses[0, :, :3, 3]
    pred[0, :, 3:] = torch.tensor([1.0, 0, 0, 0, 1, 0])  # identity rotation in 6-D
    equiv = torch.tensor([[0, 0, 1]])
    assert regression_loss(pred, poses, equiv) < 1e-10
    assert regression_loss(pred[:, [1, 0, 2]], poses, equiv) < 1e-10  # equivalent swap is free
    assert regression_loss(pred[:, [2, 1, 0]], poses, equiv) > 0.1
    torch.testing.assert_close(rotation_from_6d(pred[0, 0, 3:]), torch.eye(3))


def test_a_few_training_steps_reduce_the_loss():
    torch.manual_seed(0)
    model = GPAT(tiny())
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    batch = _batch()
    losses = []
    for _ in range(150):
        out = model(batch.target, batch.parts, batch.part_mask)
        loss, _ = segmentation_loss(point_logits(out, batch.target), batch.labels, batch.equiv)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        losses.append(loss.item())
    assert np.mean(losses[-10:]) < 0.6 * losses[0]


def test_checkpoint_round_trip_gives_identical_predictions(tmp_path, chair_sample):
    torch.manual_seed(0)
    model = GPAT(tiny()).eval()
    path = save_checkpoint(tmp_path / "m.pt", model)
    loaded = load_model(path, "gpat")
    batch = _batch()
    torch.testing.assert_close(loaded(batch.target, batch.parts, batch.part_mask).logits,
                               model(batch.target, batch.parts, batch.part_mask).logits)  # fmt: skip
    planner = GPATPlanner(kind="gpat", checkpoint=path, device="cpu")
    a = planner.plan(chair_sample.target_points, chair_sample.part_points)
    b = GPATPlanner.from_model(model).plan(chair_sample.target_points, chair_sample.part_points)
    np.testing.assert_array_equal(a.labels, b.labels)
    np.testing.assert_allclose(a.poses, b.poses)
    assert a.labels.shape == (len(chair_sample.target_points),)


def test_devices_are_checked_by_name():
    assert pick_device("cpu") == torch.device("cpu")
    assert pick_device("auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    with pytest.raises(ValueError, match=r"device='gpu0': expected 'auto', 'cpu' or 'cuda\[:N\]'"):
        pick_device("gpu0")
    missing = "cuda:99" if torch.cuda.is_available() else "cuda"
    with pytest.raises(ValueError, match=f"device='{missing}': this machine has"):
        GPATPlanner("gpat", device=missing)


def test_wrong_checkpoints_are_refused(tmp_path):
    model = GPAT(tiny("tf"))
    path = save_checkpoint(tmp_path / "tf.pt", model)
    with pytest.raises(CheckpointError, match="'tf' model, expected 'gpat'"):
        read_checkpoint(path, "gpat")
    payload = torch.load(path, weights_only=True)
    payload["version"] = 99
    torch.save(payload, tmp_path / "old.pt")
    with pytest.raises(CheckpointError, match="version 99"):
        read_checkpoint(tmp_path / "old.pt")
    torch.save({"weights": torch.zeros(3)}, tmp_path / "other.pt")
    with pytest.raises(CheckpointError, match="not a GPAT checkpoint"):
        read_checkpoint(tmp_path / "other.pt")
    (tmp_path / "junk.pt").write_bytes(b"junk")
    with pytest.raises(CheckpointError, match="junk.pt"):
        read_checkpoint(tmp_path / "junk.pt")


def test_half_precision_export_loads_into_float32(tmp_path, chair_sample):
    from planner.gpat.checkpoint import export_weights

    torch.manual_seed(0)
    model = GPAT(tiny()).eval()
    full = save_checkpoint(tmp_path / "m.pt", model, optimizer={"x": torch.zeros(2)})
    half = export_weights(full, tmp_path / "half.pt")
    assert half.stat().st_size < 0.7 * full.stat().st_size
    loaded = load_model(half, "gpat")
    assert all(p.dtype == torch.float32 for p in loaded.parameters())
    batch = _batch()
    torch.testing.assert_close(loaded(batch.target, batch.parts, batch.part_mask).logits,
                               model(batch.target, batch.parts, batch.part_mask).logits,
                               atol=2e-2, rtol=2e-2)  # fmt: skip


def test_cosine_schedule_falls_from_the_base_rate_to_zero():
    from planner.gpat.train import lr_at

    rates = [lr_at(3e-4, step, 100, "cosine") for step in range(101)]
    assert rates[0] == pytest.approx(3e-4) and rates[50] == pytest.approx(1.5e-4)
    assert rates[100] == pytest.approx(0.0, abs=1e-15)
    assert all(a > b for a, b in itertools.pairwise(rates))
    assert lr_at(3e-4, 70, 100, "constant") == 3e-4
    with pytest.raises(ValueError, match="lr_schedule='linear': expected one of constant, cosine"):
        lr_at(3e-4, 0, 100, "linear")


def test_training_follows_the_schedule_and_refuses_unknown_ones(tmp_path):
    from planner.gpat.train import TrainConfig, lr_at, train

    with pytest.raises(ValueError, match=r"lr_schedule='step': expected one of constant, cosine"):
        TrainConfig(lr_schedule="step")
    options = TrainConfig(steps=2, batch_size=2, cache_instances=2, val_every=100, val_samples=2,
                          ckpt_every=1, workers=1, lr=1e-3, lr_schedule="cosine",
                          cache_dir=str(tmp_path / "cache"))  # fmt: skip
    train(options, tmp_path / "run", progress=False)
    state = read_checkpoint(tmp_path / "run" / "last.pt", "gpat")
    last_rate = state["optimizer"]["param_groups"][0]["lr"]
    assert last_rate == pytest.approx(lr_at(1e-3, 1, 2, "cosine")) == pytest.approx(5e-4)
    # a longer run would be another curve: resuming the decay with other steps is refused
    longer = TrainConfig(**{**options.__dict__, "steps": 4})
    with pytest.raises(ValueError, match="decays its learning rate over 2 steps"):
        train(longer, tmp_path / "run", resume=True, progress=False)
    # a last.pt of the trainer before batches followed from the step cannot go on exactly
    last = tmp_path / "run" / "last.pt"
    torch.save({**torch.load(last, weights_only=True), "numpy_rng": "{}"}, last)
    with pytest.raises(ValueError, match=r"last.pt was written before each step's batch "
                       r"followed from the step alone.*--init .*model.pt"):  # fmt: skip
        train(options, tmp_path / "run", resume=True, progress=False)


def test_a_steps_batch_follows_from_the_step_in_any_process(chair_sample, random_chair_sample):
    items = [Item.from_sample(s, 512, 64) for s in (chair_sample, random_chair_sample)]
    stream = BatchStream(TrainingSet(items, items, 512), batch_size=3, seed=5)
    fields = tuple(Batch.__dataclass_fields__)

    def same(a, b) -> bool:
        return all(torch.equal(getattr(a, f), getattr(b, f)) for f in fields)

    by_definition = stream.data.draw(3, np.random.default_rng([5, 0, 7]))
    assert same(stream[7], by_definition) and not same(stream[7], stream[8])
    assert not same(stream[7], BatchStream(stream.data, 3, seed=5, rank=1)[7])  # ranks differ
    here = [stream[step] for step in range(4, 8)]
    ahead = list(stream.batches(range(4, 8), workers=2))  # drawn by two loader processes
    assert len(ahead) == 4 and all(same(a, b) for a, b in zip(here, ahead, strict=True))


def test_a_resumed_run_is_the_uninterrupted_run(tmp_path):
    """Stopped after 2 steps and resumed to 4 (drawing its batches in a loader process): the
    same weights and the same logged history (losses averaged over the same window) as 4
    steps in one go."""
    from planner.gpat.train import TrainConfig, train

    options = TrainConfig(steps=4, batch_size=2, cache_instances=2, val_every=100, val_samples=2,
                          ckpt_every=1, workers=1, lr=1e-3, merge=0.5, subset=0.5,
                          cache_dir=str(tmp_path / "cache"))  # fmt: skip
    whole = train(options, tmp_path / "whole", progress=False)
    train(TrainConfig(**{**options.__dict__, "steps": 2}), tmp_path / "parts", progress=False)
    # resumed with its batches drawn by a loader process: they follow from the step alone
    drawn_ahead = TrainConfig(**{**options.__dict__, "loader_workers": 1})
    resumed = train(drawn_ahead, tmp_path / "parts", resume=True, progress=False)
    a, b = (read_checkpoint(path, "gpat") for path in (whole, resumed))
    assert all(torch.equal(a["model"][key], b["model"][key]) for key in a["model"])
    losses = [[r["loss"] for r in read_checkpoint(run / "last.pt", "gpat")["history"]]
              for run in (tmp_path / "whole", tmp_path / "parts")]  # fmt: skip
    # the step-4 record (the stopped run also logged its end, step 2)
    assert losses[0][-1] == losses[1][-1] and len(losses[1]) == 2


def test_torchrun_averages_the_ranks_gradients(tmp_path):
    """The README's torchrun command on two CPU ranks (gloo): one step of rank 0's weights is
    one step on the mean of both ranks' gradients, each rank on its own draw."""
    import subprocess
    import sys

    from planner.gpat.data import TrainingSet
    from planner.gpat.train import TrainConfig, train, training_loss

    base = TrainConfig(steps=1, batch_size=2, cache_instances=2, val_every=100, val_samples=2,
                       workers=1, lr=1e-3, seed=3, cache_dir=str(tmp_path / "cache"))  # fmt: skip
    init = train(base, tmp_path / "init", progress=False)  # some weights, and the cache
    command = [sys.executable, "-m", "torch.distributed.run", "--standalone",
               "--nproc_per_node", "2", "-m", "gpat_env.cli", "train", "--model", "gpat",
               "--preset", "small", "--init", str(init), "--steps", "1", "--batch-size", "2",
               "--lr", "1e-3", "--seed", "3", "--cache-instances", "2", "--cache-dir",
               str(tmp_path / "cache"), "--val-every", "100", "--val-samples", "2",
               "--workers", "1", "--out", str(tmp_path / "ddp")]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    trained = read_checkpoint(tmp_path / "ddp" / "model.pt", "gpat")["model"]

    config = preset("small", "gpat")
    start = read_checkpoint(init, "gpat")["model"]
    data = TrainingSet.load((tmp_path / "cache" / "exact", tmp_path / "cache" / "nonexact"),
                            config.target_input_points, config.part_input_points)  # fmt: skip
    grads = []
    for rank in range(2):  # each rank's seeds, as the trainer sets them
        torch.manual_seed(3 + rank)
        model = GPAT(config)
        model.load_state_dict(start)
        batch = data.draw(2, np.random.default_rng([3, rank, 0]))  # step 0's (BatchStream)
        training_loss(model, config, batch).backward()
        grads.append([p.grad.clone() for p in model.parameters()])
    for param, *rank_grads in zip(model.parameters(), *grads, strict=True):
        param.grad = (rank_grads[0] + rank_grads[1]) / 2
    model.load_state_dict(start)  # the weights before the step; the gradients stay
    torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
    torch.optim.Adam(model.parameters(), lr=1e-3).step()
    expected = model.state_dict()
    changed = [k for k in start if not torch.equal(start[k], trained[k])]
    assert len(changed) > len(start) / 2
    for key in start:  # (with rank 0's gradient alone this fails)
        torch.testing.assert_close(trained[key], expected[key], atol=1e-6, rtol=1e-5)


def test_the_command_lines_part_balance_reaches_the_trainers_loss(tmp_path):
    """``gpat train --part-balance 1`` (a loader process drawing the batch): its one step is the
    step on the part-balanced loss (by hand, as the trainer seeds and draws), not the one on the
    plain loss; it is recorded."""
    from gpat_env.cli import main
    from planner.gpat.data import TrainingSet
    from planner.gpat.train import training_loss

    cache = tmp_path / "cache"
    assert main(["train", "--model", "gpat", "--preset", "small", "--steps", "1",
                 "--batch-size", "2", "--lr", "1e-3", "--seed", "3", "--cache-instances", "2",
                 "--cache-dir", str(cache), "--val-every", "100", "--val-samples", "2",
                 "--workers", "1", "--loader-workers", "1", "--part-balance", "1",
                 "--out", str(tmp_path / "run")]) == 0  # fmt: skip
    saved = read_checkpoint(tmp_path / "run" / "model.pt", "gpat")
    assert saved["train_config"]["part_balance"] == 1.0
    config = preset("small", "gpat")
    data = TrainingSet.load((cache / "exact", cache / "nonexact"), config.target_input_points,
                            config.part_input_points)  # fmt: skip
    stepped = {}
    for balance in (0.0, 1.0):
        torch.manual_seed(3)
        model = GPAT(config)
        batch = data.draw(2, np.random.default_rng([3, 0, 0]))  # step 0's, as a loader draws it
        training_loss(model, config, batch, balance).backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        torch.optim.Adam(model.parameters(), lr=1e-3).step()
        stepped[balance] = model.state_dict()
    trained = saved["model"]
    assert any(not torch.allclose(trained[k], stepped[0.0][k]) for k in trained)
    for key in trained:
        torch.testing.assert_close(trained[key], stepped[1.0][key], atol=1e-6, rtol=1e-5)


def test_the_command_lines_local_shape_grows_the_init_model_and_trains_its_branch(tmp_path):
    """``gpat train --local-shape --init <a model without the branch>``: the run's model has
    the branch, trained away from zero in one step, and records the option; the weights it
    shares with the init model moved from them by that step only."""
    from gpat_env.cli import main

    cache = tmp_path / "cache"
    common = ["train", "--model", "gpat", "--preset", "small", "--steps", "1", "--batch-size",
              "2", "--lr", "1e-3", "--seed", "3", "--cache-instances", "2", "--cache-dir",
              str(cache), "--val-every", "100", "--val-samples", "2", "--workers", "1"]  # fmt: skip
    assert main([*common, "--out", str(tmp_path / "plain")]) == 0
    init = tmp_path / "plain" / "model.pt"
    assert (
        main([*common, "--local-shape", "--init", str(init), "--out", str(tmp_path / "grown")]) == 0
    )
    saved = read_checkpoint(tmp_path / "grown" / "model.pt", "gpat")
    assert saved["config"]["local_shape"] and saved["train_config"]["local_shape"]
    assert torch.count_nonzero(saved["model"]["local_shape.project.weight"]) > 0
    before = read_checkpoint(init, "gpat")["model"]
    for key, value in before.items():  # one Adam step of 1e-3 moves a weight by about 1e-3
        assert (saved["model"][key] - value).abs().max() < 2e-3, key


def test_a_run_from_init_weights_records_their_categories_and_its_own(tmp_path):
    """A run on chairs, then one on lamps from its weights: the second's checkpoint records
    both (its lineage), its export carries them, and the planner reports them; the run's own
    config still lists lamps alone."""
    from planner.gpat.checkpoint import export_weights
    from planner.gpat.train import TrainConfig, train
    from planner.registry import load_planner

    base = TrainConfig(steps=1, batch_size=2, cache_instances=6, val_every=100, val_samples=2,
                       workers=1, lr=1e-3, seed=3, cache_dir=str(tmp_path / "cache"),
                       categories=("chair",))  # fmt: skip
    chairs = train(base, tmp_path / "chairs", progress=False)
    lamps = train(TrainConfig(**{**base.__dict__, "categories": ("lamp",), "init": str(chairs)}),
                  tmp_path / "lamps", progress=False)  # fmt: skip
    saved = read_checkpoint(lamps, "gpat")
    assert saved["trained_on"] == ["chair", "lamp"]
    assert list(saved["train_config"]["categories"]) == ["lamp"]
    resumable = read_checkpoint(tmp_path / "lamps" / "last.pt", "gpat")
    assert resumable["trained_on"] == ["chair", "lamp"]
    exported = export_weights(lamps, tmp_path / "lamps.pt")
    planner = load_planner("gpat", checkpoint=str(exported), threads=1)
    assert planner.weights_info["trained_on"] == ["chair", "lamp"]


def test_training_on_some_categories_loads_and_validates_those_only(tmp_path, monkeypatch):
    """A run on chairs alone: the shared cache holds every training category, the run draws
    and validates chairs only, records its categories, and resumes with them."""
    import planner.gpat.train as trainer
    from gpat_env.data.categories import TRAIN_CATEGORIES
    from planner.gpat.data import TrainingSet
    from planner.gpat.train import TrainConfig, train, validation_items

    loaded, validated = [], []
    load, validate = TrainingSet.load, trainer.validation_items
    monkeypatch.setattr(
        TrainingSet,
        "load",
        staticmethod(lambda *a, **k: loaded.append(load(*a, **k)) or loaded[-1]),
    )
    monkeypatch.setattr(trainer, "validation_items",
                        lambda *a: validated.extend(validate(*a)) or validated)  # fmt: skip
    options = TrainConfig(steps=1, batch_size=2, cache_instances=6, val_every=1, val_samples=2,
                          ckpt_every=1, workers=1, categories=("chair",),
                          cache_dir=str(tmp_path / "cache"))  # fmt: skip
    train(options, tmp_path / "run", progress=False)
    cached = {path.name.split("_")[1] for path in (tmp_path / "cache" / "exact").glob("*.npz")}
    assert cached == set(TRAIN_CATEGORIES)  # the cache is shared by any subset
    items = loaded[0].exact + loaded[0].nonexact
    assert len(items) == 4  # two of the six instances are chairs, each exact and non-exact
    assert {s.category for s in validated} == {"chair"} and len(validated) == 2
    state = read_checkpoint(tmp_path / "run" / "last.pt", "gpat")
    assert tuple(state["train_config"]["categories"]) == ("chair",)
    train(TrainConfig(**{**options.__dict__, "steps": 2}), tmp_path / "run", resume=True,
          progress=False)  # fmt: skip
    with pytest.raises(ValueError, match="options other than those"):
        train(TrainConfig(**{**options.__dict__, "steps": 3, "categories": ("lamp",)}),
              tmp_path / "run", resume=True, progress=False)  # fmt: skip
    # the default validation set is the one it always was: the three categories in turn
    assert [s.category for s in validation_items(6)] == list(TRAIN_CATEGORIES) * 2
    assert [s.category for s in validation_items(3, ("faucet",))] == ["faucet"] * 3


@pytest.mark.parametrize("categories", [(), ("table",), ("chair", "chair"), ("chair", "bed")])
def test_training_categories_must_be_distinct_training_ones(categories):
    from planner.gpat.train import TrainConfig, validation_items

    with pytest.raises(ValueError, match=r"expected distinct trainable categories"):
        TrainConfig(categories=categories)
    with pytest.raises(ValueError, match=r"expected distinct trainable categories"):
        validation_items(2, categories)


def test_a_general_run_trains_on_the_extra_categories_in_a_cache_of_its_own(tmp_path):
    """``categories=general``: every category but the held-out four, in its own folder of a
    shared cache directory (a paper-protocol cache beside it stays as it is); validated on
    them all; a held-out category is refused by the cache and the loader."""
    from gpat_env.data.categories import EXTRA_CATEGORIES, GENERAL_CATEGORIES, parse_categories
    from planner.gpat.data import build_cache
    from planner.gpat.train import TrainConfig, train

    options = TrainConfig(steps=1, batch_size=2, cache_instances=len(GENERAL_CATEGORIES),
                          val_every=1, val_samples=len(GENERAL_CATEGORIES), workers=1,
                          categories=parse_categories("general"),
                          cache_dir=str(tmp_path / "cache"))  # fmt: skip
    train(options, tmp_path / "run", progress=False)
    cached = {p.name.split("_", 1)[1].rsplit("_train", 1)[0]
              for p in (tmp_path / "cache" / "general" / "exact").glob("*.npz")}  # fmt: skip
    assert cached == set(GENERAL_CATEGORIES) and set(EXTRA_CATEGORIES) <= cached
    assert not (tmp_path / "cache" / "exact").exists()
    state = read_checkpoint(tmp_path / "run" / "last.pt", "gpat")
    assert tuple(state["train_config"]["categories"]) == GENERAL_CATEGORIES
    assert 0 <= state["history"][-1]["pa"] <= 1
    with pytest.raises(ValueError, match=r"categories \['table'\] are held out from training"):
        build_cache(tmp_path / "bad", 1, categories=("chair", "table"))
