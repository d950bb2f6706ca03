"""Learning pipeline: labels, features, network, checkpoints, training, data generation."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest
import torch

from agents.learning import checkpoint, features, generate, labels, model, train
from agents.learning.estimator import SubgoalEstimator, images_to_tensor
from mrlsp_env import subgoals

SQRT2 = math.sqrt(2.0)


# ---- labels on hand-built maps ------------------------------------------------------


def _hallway_world() -> tuple[np.ndarray, np.ndarray]:
    """True map and observed map of a hallway with a dead-end room (see the test below).

    True map (rows 0-6, cols 0-19): hallway row 4 from col 1; from col 11 on the hallway
    is rows 3-5 wide with a pillar at rows 3-4, col 14; a room rows 1-2, cols 5-9 opens
    on the hallway through a door at (3, 7). The robot at (4, 1) has seen the hallway up
    to col 10 and the walls beside it, but neither the door nor the room.
    """
    true = np.ones((7, 20), dtype=np.int8)
    true[4, 1:19] = 0
    true[3:6, 11:19] = 0
    true[3:5, 14] = 1
    true[1:3, 5:10] = 0
    true[3, 7] = 0
    known = np.full(true.shape, -1, dtype=np.int8)
    known[4, 0:11] = true[4, 0:11]
    known[3, 0:11] = 1
    known[5, 0:11] = 1
    known[4, 0] = 1
    known[3, 7] = -1  # the door is not seen yet
    return true, known


def test_labels_dead_end_room_and_hallway_to_goal():
    true, known = _hallway_world()
    frontiers = subgoals.extract_frontiers(known)
    points = {f.point: f for f in frontiers}
    assert set(points) == {(3, 7), (4, 11)}
    goal = (4, 18)
    robot = (4, 1)
    dist = subgoals.subgoal_distances(known, [robot], frontiers, goal)
    got = labels.subgoal_labels(true, known, frontiers, robot, goal, dist.frontier_to_goal)
    door = [k for k, f in enumerate(frontiers) if f.point == (3, 7)][0]
    hall = [k for k, f in enumerate(frontiers) if f.point == (4, 11)][0]
    # The room is a dead end: P_S = 0. The robot reaches the door at 5 + sqrt2 (five
    # steps along the hallway and one diagonal) and the room's far corners (1, 5) and
    # (1, 9) two diagonals later: R_E = 2 (max - min) = 2 * 2 sqrt2.
    assert got.prob_feasible[door] == 0
    assert got.exploration_cost[door] == pytest.approx(4 * SQRT2, abs=1e-5)
    assert got.success_cost[door] == 0
    # The hallway leads to the goal: P_S = 1. Optimistically the goal is 7 cells straight
    # ahead; the pillar forces 3 + sqrt2 + sqrt2 + 2, so R_S = 2 sqrt2 - 2.
    assert dist.frontier_to_goal[hall] == pytest.approx(7.0)
    assert got.prob_feasible[hall] == 1
    assert got.success_cost[hall] == pytest.approx(2 * SQRT2 - 2, abs=1e-5)
    # One positive and one negative: both classes weigh n / (2 n_class) = 1.
    assert got.positive_weight[hall] == 1 and got.negative_weight[hall] == 0
    assert got.negative_weight[door] == 1 and got.positive_weight[door] == 0


def test_labels_frontier_whose_point_is_a_wall_cell():
    # A 5-wide hallway (rows 2-6) seen up to col 10; a pillar fills rows 3-5, cols 11-12.
    # The frontier across the hallway end is col 11, rows 1-7; its point (4, 11) is a
    # pillar cell, but its cells (2, 11) and (6, 11) are free and lead to the goal.
    true = np.ones((9, 20), dtype=np.int8)
    true[2:7, 1:19] = 0
    true[3:6, 11:13] = 1
    known = np.full(true.shape, -1, dtype=np.int8)
    known[1:8, 0:11] = true[1:8, 0:11]
    frontiers = subgoals.extract_frontiers(known)
    assert [f.point for f in frontiers] == [(4, 11)]
    goal, robot = (4, 18), (4, 2)
    dist = subgoals.subgoal_distances(known, [robot], frontiers, goal)
    got = labels.subgoal_labels(true, known, frontiers, robot, goal, dist.frontier_to_goal)
    assert got.prob_feasible[0] == 1
    # Goal -> (2, 11): two diagonals and five side steps; then 2 along the frontier to its
    # point; minus the optimistic 7 straight through the unknown pillar.
    assert dist.frontier_to_goal[0] == pytest.approx(7.0)
    assert got.success_cost[0] == pytest.approx(2 * SQRT2, abs=1e-5)


def test_labels_class_weights_balance_each_step():
    true, known = _hallway_world()
    # A second dead end: open a closet below the hallway at (5, 3), unseen.
    true[5, 3] = 0
    known[5, 3] = -1
    frontiers = subgoals.extract_frontiers(known)
    dist = subgoals.subgoal_distances(known, [(4, 1)], frontiers, (4, 18))
    got = labels.subgoal_labels(true, known, frontiers, (4, 1), (4, 18), dist.frontier_to_goal)
    assert sorted(got.prob_feasible.tolist()) == [0, 0, 1]
    pos = got.prob_feasible == 1
    assert got.positive_weight[pos] == pytest.approx(3 / 2)
    assert got.negative_weight[~pos] == pytest.approx(3 / 4)
    # Weighted classes carry equal total weight.
    assert got.positive_weight.sum() == pytest.approx(got.negative_weight.sum())


def test_labels_reject_mismatched_inputs():
    true, known = _hallway_world()
    frontiers = subgoals.extract_frontiers(known)
    with pytest.raises(ValueError, match="frontier_to_goal"):
        labels.subgoal_labels(true, known, frontiers, (4, 1), (4, 18), [1.0])
    with pytest.raises(ValueError, match="shape"):
        labels.subgoal_labels(true[:, :5], known, frontiers, (4, 1), (4, 18), [1.0, 2.0])


# ---- features -----------------------------------------------------------------------


def test_subgoal_inputs_roll_the_subgoal_to_the_centre_column():
    width = 512
    panorama = np.zeros((8, width, 3), dtype=np.uint8)
    panorama[:, :, 0] = (np.arange(width) % 256)[None, :]
    panorama[:, :, 1] = (np.arange(width) // 256)[None, :]
    robot = np.array([50.0, 50.0])
    # Subgoal straight "down" the rows: bearing atan2(+rows, 0) = pi / 2 -> column 127.5.
    images, positions = features.subgoal_inputs(
        panorama, robot, [(80, 50)], (50, 90), image_shape=(8, width)
    )
    centre = images[0, 0, width // 2]
    column = int(centre[0]) + 256 * int(centre[1])
    assert column in (127, 128)
    # Rolled frame: subgoal at (30 cells, ~0); the goal 40 cells along +col is 90 degrees
    # clockwise of the subgoal direction, i.e. at (0, -40) (y is counter-clockwise).
    sx, sy, gx, gy = positions[0] * features.POSITION_SCALE_CELLS
    assert sx == pytest.approx(30.0, abs=0.2) and abs(sy) < 0.2
    assert gx == pytest.approx(0.0, abs=0.3) and gy == pytest.approx(-40.0, abs=0.3)


def test_subgoal_inputs_shrink_by_area_and_check_input():
    panorama = np.full((128, 512, 3), 200, dtype=np.uint8)
    images, positions = features.subgoal_inputs(panorama, (0.0, 0.0), [(1, 1), (2, 0)], (5, 5))
    assert images.shape == (2, *features.IMAGE_SHAPE, 3) and positions.shape == (2, 4)
    assert (images == 200).all()
    with pytest.raises(ValueError, match="panorama"):
        features.subgoal_inputs(panorama[..., 0], (0.0, 0.0), [(1, 1)], (5, 5))


def test_images_to_tensor_is_area_averaging():
    rng = np.random.default_rng(0)
    images = rng.integers(0, 256, size=(3, 32, 128, 3), dtype=np.uint8)
    x = images_to_tensor(images, (16, 64))
    expected = images.astype(np.float64).reshape(3, 16, 2, 64, 2, 3).mean(axis=(2, 4)) / 255.0
    np.testing.assert_allclose(x.permute(0, 2, 3, 1).numpy(), expected, atol=1e-6)
    with pytest.raises(ValueError, match="integer factor"):
        images_to_tensor(images[:, :30], (16, 64))


# ---- network and checkpoints --------------------------------------------------------


def test_net_shapes_and_loss_terms():
    net = model.SubgoalNet(model.NetConfig())
    out = net(torch.zeros(4, 3, 16, 64), torch.zeros(4, 4))
    assert out.shape == (4, 3)
    # Loss terms by hand: logit 0 -> log 2 per sample in the cross-entropy.
    output = torch.tensor([[0.0, 110.0, 0.0], [0.0, 0.0, 400.0]])
    labels = {
        "prob_feasible": torch.tensor([1.0, 0.0]),
        "success_cost": torch.tensor([10.0, 0.0]),
        "exploration_cost": torch.tensor([0.0, 0.0]),
        "positive_weight": torch.tensor([2.0, 0.0]),
        "negative_weight": torch.tensor([0.0, 0.5]),
    }
    loss = model.subgoal_loss(output, **labels)
    expected = (2 * math.log(2) + 1.0 + 0.5 * math.log(2) + 0.5 * 4.0) / 2
    assert float(loss) == pytest.approx(expected, rel=1e-6)
    # success_weight scales the R_S term alone: (110 - 10)^2 / 100^2 = 1.0 becomes 3.0.
    weighted = model.subgoal_loss(output, **labels, success_weight=3.0)
    assert float(weighted) == pytest.approx(expected + 2.0 / 2, rel=1e-6)
    for bad in (0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="success_weight"):
            train.TrainSettings(success_weight=bad)
    with pytest.raises(ValueError, match="divisible"):
        model.NetConfig(image_shape=(16, 60))
    with pytest.raises(ValueError, match="unknown NetConfig"):
        model.NetConfig.from_dict({"colour": 3})


def test_stride_two_stem_reads_the_stored_images_and_matches_area_averaging():
    # Hand-worked equivalence: a stride-1 first convolution that only uses its centre tap
    # on the area-averaged image equals a 4 x 4, stride-2 stem whose centre 2 x 2 taps hold
    # a quarter of that weight each, on the full image. All other layers are shared.
    from agents.learning.train import _net_config

    small = model.NetConfig()
    big = _net_config(small, 2)
    assert big.image_shape == (32, 128) and big.stem_stride == 2 and big.pools == small.pools
    torch.manual_seed(0)
    net1, net2 = model.SubgoalNet(small).eval(), model.SubgoalNet(big).eval()
    state = net1.state_dict()
    centre = state["early.0.0.weight"][:, :, 1, 1].clone()
    state["early.0.0.weight"].zero_()
    state["early.0.0.weight"][:, :, 1, 1] = centre
    stem = torch.zeros(net2.state_dict()["early.0.0.weight"].shape)
    stem[:, :, 1:3, 1:3] = centre[:, :, None, None] / 4.0
    net1.load_state_dict(state)
    net2.load_state_dict({**state, "early.0.0.weight": stem})
    rng = np.random.default_rng(1)
    images = rng.integers(0, 256, size=(3, 32, 128, 3), dtype=np.uint8)
    positions = torch.rand(3, 4)
    with torch.no_grad():
        out1 = net1(images_to_tensor(images, small.image_shape), positions)
        out2 = net2(images_to_tensor(images, big.image_shape), positions)
    np.testing.assert_allclose(out2.numpy(), out1.numpy(), rtol=1e-4, atol=1e-3)
    assert model.NetConfig.from_dict(big.to_dict()) == big
    with pytest.raises(ValueError, match="stem_stride"):
        model.NetConfig(stem_stride=3)
    with pytest.raises(ValueError, match="divisible"):
        model.NetConfig(image_shape=(32, 130), stem_stride=2)


def _saved(tmp_path, config: model.NetConfig | None = None):
    torch.manual_seed(0)
    net = model.SubgoalNet(config or model.NetConfig(late_channels=(8, 8, 8), hidden=(8,)))
    path = tmp_path / "net.pt"
    checkpoint.save_checkpoint(path, net, "office", {"note": "test"})
    return net, path


def test_checkpoint_round_trip_is_weights_only(tmp_path):
    net, path = _saved(tmp_path)
    payload = torch.load(path, weights_only=True)
    assert payload["format"] == "mrlsp-subgoalnet" and len(payload["sha256"]) == 64
    loaded, info = checkpoint.load_checkpoint(path)
    assert info["world"] == "office" and info["metadata"] == {"note": "test"}
    x, p = torch.rand(2, 3, 16, 64), torch.rand(2, 4)
    net.eval()
    with torch.no_grad():
        torch.testing.assert_close(loaded(x, p), net(x, p))


def test_checkpoint_refuses_corrupt_truncated_tampered_and_pickled(tmp_path):
    _, path = _saved(tmp_path)
    data = path.read_bytes()
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(checkpoint.CheckpointError, match="corrupt or truncated"):
        checkpoint.load_checkpoint(truncated)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a checkpoint at all" * 10)
    with pytest.raises(checkpoint.CheckpointError, match="corrupt or truncated"):
        checkpoint.load_checkpoint(garbage)
    # Weights changed after saving: the checksum catches it.
    payload = torch.load(path, weights_only=True)
    first = sorted(payload["state_dict"])[0]
    payload["state_dict"][first] = payload["state_dict"][first] + 1.0
    tampered = tmp_path / "tampered.pt"
    torch.save(payload, tampered)
    with pytest.raises(checkpoint.CheckpointError, match="checksum"):
        checkpoint.load_checkpoint(tampered)
    # A file that needs pickled objects is refused, and nothing in it runs.
    pickled = tmp_path / "pickled.pt"
    buffer = io.BytesIO()
    torch.save({"format": "mrlsp-subgoalnet", "thing": _Pickled()}, buffer)
    pickled.write_bytes(buffer.getvalue())
    with pytest.raises(checkpoint.CheckpointError, match="weights-only"):
        checkpoint.load_checkpoint(pickled)
    with pytest.raises(FileNotFoundError):
        checkpoint.load_checkpoint(tmp_path / "missing.pt")


class _Pickled:
    """An object torch.load(weights_only=True) must refuse."""

    def __reduce__(self):
        return (print, ("this must never run",))


def test_checkpoint_refuses_another_architecture(tmp_path):
    _, path = _saved(tmp_path)
    payload = torch.load(path, weights_only=True)
    # Claim a wider network than the weights hold (checksum still valid).
    config = json.loads(payload["net_config"])
    config["hidden"] = [16]
    payload["net_config"] = json.dumps(config)
    wrong = tmp_path / "wrong.pt"
    torch.save(payload, wrong)
    with pytest.raises(checkpoint.CheckpointError, match="do not fit"):
        checkpoint.load_checkpoint(wrong)
    payload["format"] = "something-else"
    torch.save(payload, wrong)
    with pytest.raises(checkpoint.CheckpointError, match="not a mrlsp-subgoalnet"):
        checkpoint.load_checkpoint(wrong)


def test_checkpoint_refuses_weights_of_another_world_version(tmp_path, monkeypatch):
    from mrlsp_env import maps

    _, path = _saved(tmp_path)
    payload = torch.load(path, weights_only=True)
    assert payload["world_version"] == maps.generator_version("office")
    # A file written before versions were recorded counts as version 1.
    del payload["world_version"]
    old = tmp_path / "old.pt"
    torch.save(payload, old)
    monkeypatch.setitem(maps.GENERATOR_VERSIONS, "office", 2)
    with pytest.raises(checkpoint.CheckpointError, match="generator version 1.*version 2"):
        checkpoint.load_checkpoint(old)
    monkeypatch.setitem(maps.GENERATOR_VERSIONS, "office", 1)
    checkpoint.load_checkpoint(old)
    # And a file of this version is refused once the generator moves on.
    monkeypatch.setitem(maps.GENERATOR_VERSIONS, "office", 5)
    with pytest.raises(checkpoint.CheckpointError, match="retrain"):
        checkpoint.load_checkpoint(path)


# ---- training helpers ---------------------------------------------------------------


def test_roc_auc_matches_pair_counting():
    rng = np.random.default_rng(1)
    for _ in range(20):
        n = int(rng.integers(2, 40))
        y = rng.integers(0, 2, n).astype(bool)
        s = rng.integers(0, 5, n).astype(float)  # many ties
        if y.all() or (~y).all():
            assert math.isnan(train.roc_auc(y, s))
            continue
        pos, neg = s[y], s[~y]
        pairs = (pos[:, None] > neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum()
        assert train.roc_auc(y, s) == pytest.approx(pairs / (len(pos) * len(neg)))


def test_split_by_map_is_disjoint_and_seeded():
    seeds = list(range(1000, 1050))
    tr, va = train.split_maps(seeds, 0.1, seed=3)
    assert len(va) == 5 and not set(tr) & set(va) and sorted(tr + va) == seeds
    assert train.split_maps(seeds, 0.1, seed=3) == (tr, va)
    assert train.split_maps(seeds, 0.1, seed=4) != (tr, va)
    with pytest.raises(ValueError, match="at least 2 maps"):
        train.split_maps([1000], 0.1, 0)


# ---- data generation ----------------------------------------------------------------


def test_generator_refuses_test_seeds_and_other_settings(tmp_path):
    small = generate.GenerateSettings(world="office", small=True, max_cycles=60)
    with pytest.raises(ValueError, match="test maps"):
        generate.generate(small, [1000, 2005], tmp_path, workers=0, progress=False)
    generate.generate(small, [1000], tmp_path, workers=0, progress=False)
    other = generate.GenerateSettings(world="office", small=True, max_cycles=61)
    before = (tmp_path / "manifest.json").read_bytes()
    with pytest.raises(ValueError, match="other settings"):
        generate.generate(other, [1001], tmp_path, workers=0, progress=False)
    assert (tmp_path / "manifest.json").read_bytes() == before
    assert not generate.shard_path(tmp_path, 1001).exists()


@pytest.mark.parametrize("inflated", [False, True])
def test_generator_samples_the_frontiers_it_is_told_to(inflated):
    # Independent reference: the first step's frontiers of the same observation, taken
    # straight from extract_frontiers (inflated by the driver's radius, not grouped).
    from agents.navigation import team_view
    from agents.protocol import TaskInfo

    settings = generate.GenerateSettings(
        world="office", small=True, max_cycles=1, inflated_frontiers=inflated
    )
    out = generate.generate_map(settings, 1001)
    env = generate._make_env(settings)
    observations, _ = env.reset(seed=1001)
    view = team_view(observations, TaskInfo.from_env(env))
    env.close()
    expected = {}
    for radius in (0.0, 1.0):
        frontiers = subgoals.extract_frontiers(view.known, radius, group_radius=0.0)
        dist = subgoals.subgoal_distances(view.known, view.cells, frontiers, view.goal_cell)
        to_frontier = np.asarray(dist.robot_to_frontier)[0]
        usable = np.isfinite(dist.frontier_to_goal) & np.isfinite(to_frontier)
        expected[radius] = np.sort(to_frontier[usable])
    assert not np.array_equal(expected[0.0], expected[1.0])  # the two kinds differ here
    got = np.sort(out["robot_distance"])
    np.testing.assert_allclose(got, expected[1.0 if inflated else 0.0], atol=1e-4)
    assert settings.to_json().get("frontiers") == ("inflated, not grouped" if inflated else None)


def test_generator_refuses_to_mix_frontier_kinds(tmp_path):
    raw = generate.GenerateSettings(world="office", small=True, max_cycles=5)
    generate.generate(raw, [1000], tmp_path, workers=0, progress=False)
    inflated = generate.GenerateSettings(
        world="office", small=True, max_cycles=5, inflated_frontiers=True
    )
    with pytest.raises(ValueError, match="other settings"):
        generate.generate(inflated, [1001], tmp_path, workers=0, progress=False)
    with pytest.raises(TypeError, match="inflated_frontiers must be True or False"):
        generate.GenerateSettings(inflated_frontiers=1)


def test_data_of_another_world_version_is_refused(tmp_path, monkeypatch):
    from mrlsp_env import maps

    small = generate.GenerateSettings(world="office", small=True, max_cycles=60)
    generate.generate(small, [1000], tmp_path, workers=0, progress=False)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["settings"]["world_version"] == maps.generator_version("office")
    assert len(generate.load_shards(tmp_path)["seed"]) > 0
    # The generator moves on: loading, training and resuming all refuse the old data.
    monkeypatch.setitem(maps.GENERATOR_VERSIONS, "office", 99)
    with pytest.raises(ValueError, match="generator version .* regenerate"):
        generate.load_shards(tmp_path)
    with pytest.raises(ValueError, match="generator version"):
        train.train(tmp_path, tmp_path / "net.pt", train.TrainSettings(epochs=1), False)
    with pytest.raises(ValueError, match="generator version"):
        generate.generate(small, [1001], tmp_path, workers=0, progress=False)
    assert not (tmp_path / "net.pt").exists()


# ---- shipped weights ----------------------------------------------------------------


@pytest.mark.parametrize("world", ["office", "maze"])
def test_shipped_weights_load_weights_only_and_meet_the_validation_target(world):
    from agents.learning.estimator import SubgoalEstimator, shipped_weights

    path = shipped_weights(world)
    assert path.stat().st_size < 20e6
    torch.load(path, weights_only=True)
    net, info = checkpoint.load_checkpoint(path)
    meta = info["metadata"]
    assert info["world"] == world == meta["world"]
    # Trained on training maps only, validated on held-out maps.
    lo, hi = meta["data"]["seed_range"]
    assert 2099 < lo or hi < 2000
    assert not set(meta["split"]["val_maps"]) & set(range(2000, 2100))
    assert meta["final"]["val_auc"] >= 0.85
    estimator = SubgoalEstimator.load(world)
    panorama = np.zeros((128, 512, 3), dtype=np.uint8)
    images, positions = features.subgoal_inputs(panorama, (10.0, 10.0), [(20, 20)], (50, 50))
    prob, success, exploration = estimator.estimate(images, positions)
    assert 0 <= prob[0] <= 1 and success[0] >= 0 and exploration[0] >= 0


def test_model_card_matches_the_shipped_weights():
    from agents.learning.card import model_card
    from agents.learning.estimator import WEIGHTS_DIR

    card = (WEIGHTS_DIR / "README.md").read_text(encoding="utf-8")
    generated = model_card()
    # The card on disk is the generated one (plus optional notes appended after it).
    sections = [line for line in generated.splitlines() if line.startswith("| ")]
    for line in sections:
        assert line in card


def test_estimates_do_not_depend_on_which_frontiers_share_a_batch():
    # In float32 a batch and its images one by one differed by up to 2e-3 cells, enough to
    # flip a near-tie; the float64 rounded estimates are bit-equal.
    estimator = SubgoalEstimator.load("office")
    height, width = estimator.net.config.image_shape
    rng = np.random.default_rng(3)
    images = rng.integers(0, 256, size=(7, 2 * height, 2 * width, 3), dtype=np.uint8)
    positions = (rng.normal(size=(7, 4)) * 20).astype(np.float32)
    batch = estimator.estimate(images, positions)
    for i in range(7):
        alone = estimator.estimate(images[i : i + 1], positions[i : i + 1])
        for j in range(3):
            assert alone[j][0] == batch[j][i]
    # The copy is float64 and independent of later changes to the wrapped net.
    assert next(estimator._run.parameters()).dtype == torch.float64
    assert next(estimator.net.parameters()).dtype == torch.float32


def test_ensemble_estimate_is_the_mean_of_its_members():
    from pathlib import Path

    from agents.learning.estimator import EnsembleEstimator

    sweeps = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "sweeps"
    shipped = SubgoalEstimator.load("office")
    other = SubgoalEstimator.load(sweeps / "stem_office" / "office_s1.pt")
    height, width = shipped.net.config.image_shape
    rng = np.random.default_rng(5)
    images = rng.integers(0, 256, size=(6, 2 * height, 2 * width, 3), dtype=np.uint8)
    positions = (rng.normal(size=(6, 4)) * 20).astype(np.float32)
    a, b = shipped.estimate(images, positions), other.estimate(images, positions)
    assert not np.allclose(a[0], b[0])  # two different networks
    mean = EnsembleEstimator([shipped, other]).estimate(images, positions)
    for k in range(3):
        np.testing.assert_array_equal(mean[k], (a[k] + b[k]) / 2)
    alone = EnsembleEstimator([shipped]).estimate(images, positions)
    for k in range(3):
        np.testing.assert_array_equal(alone[k], a[k])
    empty = EnsembleEstimator([shipped]).estimate(images[:0], positions[:0])
    assert [len(v) for v in empty] == [0, 0, 0]
    with pytest.raises(ValueError, match="at least one"):
        EnsembleEstimator([])
    with pytest.raises(ValueError, match="different worlds"):
        EnsembleEstimator([shipped, SubgoalEstimator.load("maze")])
    with_map = SubgoalEstimator.load(sweeps / "map_office" / "office_map_s0.pt")
    with pytest.raises(ValueError, match="map input"):
        EnsembleEstimator([shipped, with_map])


def test_pair_max_pool_equals_max_pool_and_the_float64_copy_is_exact():
    import copy

    from agents.learning.estimator import PairMaxPool

    g = torch.Generator().manual_seed(3)
    pool = PairMaxPool()
    # Odd sizes drop their last row and column, as nn.MaxPool2d(2) does; ties and
    # negative values included.
    for shape in [(2, 3, 4, 8), (1, 2, 5, 7), (3, 1, 2, 2), (1, 1, 3, 3)]:
        x = torch.randint(-3, 3, shape, generator=g).to(torch.float64)
        assert torch.equal(pool(x), torch.nn.MaxPool2d(2)(x)), shape
    # The estimator's float64 copy gives the plain float64 network's outputs bit for bit,
    # for the shipped nets of both worlds and a stem-2 net (whose poolings differ).
    from pathlib import Path

    stem = Path(__file__).resolve().parents[1] / "benchmarks/results/sweeps/stem_office"
    sources = ["office", "maze", *sorted(stem.glob("office_stem2*.pt"))[:1]]
    for source in sources:
        estimator = SubgoalEstimator.load(source)
        assert any(isinstance(m, PairMaxPool) for m in estimator._run.modules())
        assert not any(isinstance(m, torch.nn.MaxPool2d) for m in estimator._run.modules())
        plain = copy.deepcopy(estimator.net).double().eval()
        height, width = estimator.net.config.image_shape
        for k in (1, 4, 9):
            x = torch.rand(k, 3, height, width, dtype=torch.float64, generator=g)
            p = torch.randn(k, 4, dtype=torch.float64, generator=g) * 40
            with torch.inference_mode():
                assert torch.equal(estimator._run(x, p), plain(x, p)), (source, k)


def test_float32_estimates_are_close_to_float64_and_bad_precision_is_refused():
    # The fast precision runs the trained net itself; it agrees with the float64 copy to
    # float32 accuracy (a logit within 1e-3 makes P_S agree to 2.5e-4).
    wide = SubgoalEstimator.load("office")
    fast = SubgoalEstimator.load("office", precision="float32")
    assert next(fast._run.parameters()).dtype == torch.float32
    height, width = wide.net.config.image_shape
    rng = np.random.default_rng(5)
    images = rng.integers(0, 256, size=(5, 2 * height, 2 * width, 3), dtype=np.uint8)
    positions = (rng.normal(size=(5, 4)) * 20).astype(np.float32)
    for a, b, tol in zip(
        wide.estimate(images, positions),
        fast.estimate(images, positions),
        (3e-4, 5e-2, 5e-2),
        strict=True,
    ):
        assert a.dtype == b.dtype == np.float64
        np.testing.assert_allclose(a, b, atol=tol, rtol=1e-4)
    with pytest.raises(ValueError, match="precision must be one of"):
        SubgoalEstimator.load("office", precision="half")
    with pytest.raises(ValueError, match="precision must be one of"):
        SubgoalEstimator(wide.net, precision="bfloat16")


def test_model_card_takes_generation_times_only_from_the_weights_own_data(tmp_path):
    from agents.learning.card import model_card
    from agents.learning.estimator import shipped_weights

    meta = checkpoint.load_checkpoint(shipped_weights("maze"))[1]["metadata"]
    if meta["data"].get("generation") is not None:
        pytest.skip("these weights record their generation time themselves")
    run = {"wall_s": 600.0, "workers": 3, "maps": 1, "command": "x"}
    (tmp_path / "maze").mkdir()
    manifest = tmp_path / "maze" / "manifest.json"
    for total, shown in ((meta["data"]["samples_total"], True), (1, False)):
        manifest.write_text(json.dumps({"total_samples": total, "last_run": run}))
        card = model_card(["maze"], data_root=tmp_path)
        assert ("10.0 min wall with 3 worker processes" in card) is shown
