"""The optional map-context input of the subgoal network: crops, network, data, planning."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import torch

from agents.learning import features, generate, model, train
from agents.learning.estimator import SubgoalEstimator


def _slow_crop(known, robot, point, size, scale):
    """Per-pixel reference: bilinear samples of the block means, as the docstring says."""
    rows, cols = known.shape
    blocks = {}
    for value in (0, 1):
        plane = np.zeros((-(-rows // scale), -(-cols // scale)))
        for r in range(rows):
            for c in range(cols):
                plane[r // scale, c // scale] += (known[r, c] == value) / scale**2
        blocks[value] = plane
    theta = math.atan2(point[0] - robot[0], point[1] - robot[1])
    co, si = math.cos(theta), math.sin(theta)
    centre = (size - 1) / 2
    out = np.zeros((size, size, 2))
    for k, value in enumerate((0, 1)):
        plane = blocks[value]
        for v in range(size):
            for u in range(size):
                col = (point[1] + 0.5) / scale - 0.5 + (u - centre) * co - (v - centre) * si
                row = (point[0] + 0.5) / scale - 0.5 + (u - centre) * si + (v - centre) * co
                r0, c0 = math.floor(row), math.floor(col)
                total = 0.0
                for dr, wr in ((0, 1 - (row - r0)), (1, row - r0)):
                    for dc, wc in ((0, 1 - (col - c0)), (1, col - c0)):
                        rr, cc = r0 + dr, c0 + dc
                        if 0 <= rr < plane.shape[0] and 0 <= cc < plane.shape[1]:
                            total += wr * wc * plane[rr, cc]
                out[v, u, k] = total
    return np.rint(np.clip(out, 0, 1) * 255)


def _room() -> np.ndarray:
    """A 40 x 40 map: a known free square with a wall column 6 cells east of (20, 20)."""
    known = -np.ones((40, 40), np.int8)
    known[10:30, 10:30] = 0
    known[10:30, 26] = 1
    return known


@pytest.mark.parametrize(
    ("robot", "point", "scale"),
    [((20.0, 5.0), (20, 20), 1), ((3.0, 31.0), (17, 22), 2), ((33.5, 2.0), (15, 19), 4)],
)
def test_map_context_matches_a_per_pixel_reference(robot, point, scale):
    known = _room()
    known[12, 14] = 1
    crop = features.map_context(known, robot, [point], size=12, scales=(scale,))
    assert crop.shape == (1, 12, 12, 2) and crop.dtype == np.uint8
    # One-channel float warps interpolate exactly; 1 of 255 allows a rounding at .5.
    assert np.abs(crop[0].astype(float) - _slow_crop(known, robot, point, 12, scale)).max() <= 1


def test_map_context_is_in_the_view_frame():
    known = _room()
    # Seen from the west, the wall 6 cells east of the subgoal is 6 pixels ahead (+x).
    east = features.map_context(known, (20.0, 12.0), [(20, 20)], size=15, scales=(1,))[0]
    assert east[7, 7, 0] == 255 and east[7, 13, 1] == 255 and east[7, 1:12, 1].max() == 0
    # The same room turned a quarter (the wall now north of the subgoal), seen from the
    # south: the same crop.
    turned = np.rot90(known)  # cell (r, c) -> (39 - c, r)
    north = features.map_context(turned, (39 - 12.0, 20.0), [(39 - 20, 20)], 15, (1,))[0]
    np.testing.assert_array_equal(north, east)
    # Subgoals of several robots in one call: each crop as if alone.
    both = features.map_context(known, [(20.0, 12.0), (8.0, 25.0)], [(20, 20), (20, 24)], 15, (1,))
    np.testing.assert_array_equal(both[0], east)
    alone = features.map_context(known, (8.0, 25.0), [(20, 24)], 15, (1,))[0]
    np.testing.assert_array_equal(both[1], alone)
    # Outside the map reads as unknown; bad inputs are refused.
    edge = features.map_context(known, (0.0, 0.0), [(0, 39)], size=9, scales=(1,))[0]
    assert edge[:, 5:].max() == 0
    with pytest.raises(ValueError, match="2-D"):
        features.map_context(known[None], (0, 0), [(1, 1)])
    with pytest.raises(ValueError, match=r"\[k, 2\]"):
        features.map_context(known, (0, 0), [(1, 1, 1)])
    with pytest.raises(ValueError, match="one per subgoal"):
        features.map_context(known, [(0, 0)] * 3, [(1, 1), (2, 2)])
    with pytest.raises(ValueError, match="scales"):
        features.map_context(known, (0, 0), [(1, 1)], scales=())


def _map_config() -> model.NetConfig:
    return model.NetConfig(map_channels=4, map_size=64)


def test_map_branch_joins_the_head_and_is_required():
    net = model.SubgoalNet(_map_config()).eval()
    images, positions = torch.zeros(2, 3, 16, 64), torch.zeros(2, 4)
    maps = torch.zeros(2, 4, 64, 64)
    assert tuple(net(images, positions, maps).shape) == (2, 3)
    # The map changes the output: the branch is wired in.
    other = maps.clone()
    other[1, 1, 20:40, 20:40] = 1.0
    out = net(images, positions, other)
    assert torch.equal(out[0], net(images, positions, maps)[0])
    assert not torch.equal(out[1], net(images, positions, maps)[1])
    with pytest.raises(ValueError, match="4-channel maps"):
        net(images, positions)
    with pytest.raises(ValueError, match="no map input"):
        model.SubgoalNet()(images, positions, maps)
    with pytest.raises(ValueError, match="map_size"):
        model.NetConfig(map_channels=4, map_size=50)
    assert model.NetConfig.from_dict(_map_config().to_dict()) == _map_config()
    # Checkpoints of networks without a map input still read as before.
    old = {k: v for k, v in model.NetConfig().to_dict().items() if not k.startswith("map")}
    assert model.NetConfig.from_dict(old).map_channels == 0


def test_estimator_takes_crops_exactly_when_its_network_does():
    torch.manual_seed(0)
    with_map = SubgoalEstimator(model.SubgoalNet(_map_config()))
    without = SubgoalEstimator(model.SubgoalNet())
    images = np.zeros((3, 32, 128, 3), np.uint8)
    positions = np.zeros((3, 4), np.float32)
    maps = np.zeros((3, 64, 64, 4), np.uint8)
    assert with_map.map_context and not without.map_context
    assert len(with_map.estimate(images, positions, maps)[0]) == 3
    with pytest.raises(ValueError, match="takes map crops"):
        with_map.estimate(images, positions)
    with pytest.raises(ValueError, match="no map crops"):
        without.estimate(images, positions, maps)
    with pytest.raises(ValueError, match=r"\[k, 64, 64, 4\]"):
        with_map.estimate(images, positions, maps[:, :32])


def test_map_context_data_trains_a_map_network_that_plans(tmp_path):
    from tests.test_lsa_lsp import plays_an_episode

    small = dict(world="office", small=True, max_cycles=100)
    settings = generate.GenerateSettings(**small, map_context=True)
    manifest = generate.generate(settings, [1000, 1001], tmp_path / "maps", workers=0)
    assert manifest["settings"]["map_context"] == {"size": 64, "scales": [2, 4]}
    arrays = generate.load_shards(tmp_path / "maps")
    n = len(arrays["seed"])
    assert n > 0 and arrays[generate.MAP_FIELD].shape == (n, 64, 64, 4)
    # The same maps without crops: other settings, so not one folder.
    with pytest.raises(ValueError, match="other settings"):
        generate.generate(generate.GenerateSettings(**small), [1000], tmp_path / "maps", 0)
    plain = generate.generate(generate.GenerateSettings(**small), [1000, 1001], tmp_path / "p", 0)
    assert "map_context" not in plain["settings"]
    assert generate.MAP_FIELD not in generate.load_shards(tmp_path / "p")

    net = dataclasses.replace(train.TrainSettings().net, map_channels=4, map_size=64)
    settings = train.TrainSettings(epochs=1, val_fraction=0.5, threads=1, net=net)
    with pytest.raises(ValueError, match="--map-context"):
        train.train(tmp_path / "p", tmp_path / "x.pt", settings, progress=False)
    out = tmp_path / "net.pt"
    meta = train.train(tmp_path / "maps", out, settings, progress=False)
    assert meta["training"]["net"]["map_channels"] == 4
    # A network without the map input trains on the same folder, ignoring the crops.
    plain_settings = train.TrainSettings(epochs=1, val_fraction=0.5, threads=1)
    train.train(tmp_path / "maps", tmp_path / "plain.pt", plain_settings, progress=False)
    assert SubgoalEstimator.load(out).map_context

    plays_an_episode(out, robots=2)
