"""The laser, the camera and the motion model against slow references and hand-made cases."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from mrlsp_env import _core, sensing
from mrlsp_env.maps.world import Semantic
from tests import reference_sensing as ref

S = Semantic


def random_occupancy(seed: int, shape: tuple[int, int], p_occupied: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return (rng.random(shape) < p_occupied).astype(np.int8)


def free_cells(occupancy: np.ndarray, count: int, seed: int) -> list[tuple[int, int]]:
    cells = np.argwhere(occupancy == 0)
    rng = np.random.default_rng(seed)
    picks = rng.choice(len(cells), size=min(count, len(cells)), replace=False)
    return [tuple(int(v) for v in cells[k]) for k in picks]


# ---------------------------------------------------------------------------------
# Cell traversal.


def test_segment_cells_match_grid_line_enumeration():
    rng = np.random.default_rng(7)
    for _ in range(400):
        start = tuple(rng.uniform(-3, 12, size=2))
        end = tuple(rng.uniform(-3, 12, size=2))
        cells, entry, corner = _core.segment_cells(*start, *end)
        expected = ref.segment_steps(start, end)
        assert cells.tolist() == [[s.row, s.col] for s in expected]
        assert corner.tolist() == [s.corner for s in expected]
        np.testing.assert_allclose(entry, [s.entry for s in expected], atol=1e-9)
        np.testing.assert_array_equal(sensing.segment_cells(start, end), cells)


@pytest.mark.parametrize("k", range(8))
def test_rays_through_corners_step_diagonally(k):
    # Diagonals from a cell centre, and slope 1/3 (through the corner (0.5, 1.5)).
    heading = 2 * math.pi * k / 8
    end = (5 + 3 * math.sin(heading), 5 + 3 * math.cos(heading))
    cells, _, corner = _core.segment_cells(5.0, 5.0, *end)
    if k % 2:
        sr, sc = np.sign(math.sin(heading)), np.sign(math.cos(heading))
        assert cells.tolist() == [[5 + i * sr, 5 + i * sc] for i in range(3)]
        assert corner.tolist() == [False, True, True]
    else:
        assert not corner.any() and len(cells) == 4
    assert sensing.segment_cells((0, 0), (1, 3)).tolist() == [[0, 0], [0, 1], [1, 2], [1, 3]]


def test_cells_are_half_open():
    assert sensing.segment_cells((0.5, -0.5), (0.5, -0.5)).tolist() == [[1, 0]]
    assert sensing.segment_cells((0.49, 0.0), (0.49, 0.0)).tolist() == [[0, 0]]


# ---------------------------------------------------------------------------------
# Laser.


@pytest.mark.parametrize(
    ("num_beams", "range_cells"), [(1, 6.0), (7, 3.3), (64, 10.0), (360, 0.0), (1024, 24.0)]
)
def test_laser_matches_reference_on_random_grids(num_beams, range_cells):
    laser = sensing.Laser(num_beams, range_cells)
    for seed in range(3):
        occupancy = random_occupancy(seed, (23 + seed, 31), 0.18)
        for cell in free_cells(occupancy, 2, seed) + [(0, 0)]:
            expected = ref.laser_observe(occupancy, cell, num_beams, range_cells)
            np.testing.assert_array_equal(laser.observe(occupancy, cell), expected)


@pytest.mark.parametrize(("num_beams", "range_cells"), [(256, 12.0), (1024, 40.0)])
def test_laser_matches_reference_on_small_worlds(small_worlds, num_beams, range_cells):
    laser = sensing.Laser(num_beams, range_cells)
    for k, world in enumerate(small_worlds):
        for cell in free_cells(world.occupancy, 2, k):
            expected = ref.laser_observe(world.occupancy, cell, num_beams, range_cells)
            np.testing.assert_array_equal(laser.observe(world.occupancy, cell), expected)


def test_laser_sees_only_true_cells_within_range():
    laser = sensing.Laser(512, 9.5)
    for seed in range(5):
        occupancy = random_occupancy(seed, (30, 30), 0.2)
        cell = free_cells(occupancy, 1, seed)[0]
        seen = laser.observe(occupancy, cell)
        observed = seen >= 0
        np.testing.assert_array_equal(seen[observed], occupancy[observed])
        rows, cols = np.nonzero(observed)
        # A cell is entered within range, so its nearest point is: centre within r + 1/sqrt(2).
        assert (np.hypot(rows - cell[0], cols - cell[1]) <= 9.5 + math.sqrt(0.5)).all()
        assert seen[cell] == 0


def test_each_beam_is_free_cells_then_at_most_one_hit():
    laser = sensing.Laser(128, 15.0)
    occupancy = random_occupancy(3, (40, 40), 0.1)
    cell = (20, 20)
    occupancy[cell] = 0
    seen = laser.observe(occupancy, cell)
    for k in range(laser.num_beams):
        values = []
        for dr, dc in laser.beam_offsets(k):
            r, c = cell[0] + dr, cell[1] + dc
            values.append(occupancy[r, c])
            if occupancy[r, c]:
                break
        # The cells up to the first occupied one are all observed.
        offsets = laser.beam_offsets(k)[: len(values)]
        assert (seen[cell[0] + offsets[:, 0], cell[1] + offsets[:, 1]] >= 0).all()
        assert sum(values) <= 1


def test_open_grid_reveals_a_disc():
    laser = sensing.Laser(1024, 20.0)
    seen = laser.observe(np.zeros((61, 61), np.int8), (30, 30))
    rows, cols = np.mgrid[0:61, 0:61]
    d = np.hypot(rows - 30, cols - 30)
    assert (seen[d <= 19.0] == 0).all()
    assert (seen[d > 20.0 + math.sqrt(0.5)] == -1).all()


def test_scan_merges_robots_by_max(small_worlds):
    laser = sensing.Laser(1024, 15.0)
    for k, world in enumerate(small_worlds):
        cells = free_cells(world.occupancy, 3, 10 + k)
        known = np.full(world.shape, -1, np.int8)
        known[0, :] = 0  # stale knowledge is kept unless observed otherwise
        before = known.copy()
        merged = laser.scan(world.occupancy, known, np.array(cells))
        expected = np.maximum.reduce([known] + [laser.observe(world.occupancy, c) for c in cells])
        np.testing.assert_array_equal(merged, expected)
        np.testing.assert_array_equal(known, before)  # a fresh map, input untouched
        assert merged is not known


def test_occupied_wins_over_free_wins_over_unknown():
    occupancy = np.zeros((3, 5), np.int8)
    occupancy[1, 4] = 1
    known = np.array([[1, 1, -1, -1, 0], [0, -1, -1, -1, 0], [-1, -1, -1, -1, -1]], np.int8)
    merged = sensing.Laser(64, 10.0).scan(occupancy, known, [(1, 1)])
    assert merged[0, 0] == 1  # occupied stays even though seen free (never happens in truth)
    assert merged[1, 4] == 1  # free was overwritten by the true occupied cell
    assert (merged[occupancy == 0] >= 0).all()


def test_light_passes_a_corner_unless_both_sides_are_occupied():
    occupancy = np.zeros((5, 5), np.int8)
    occupancy[1, 2] = 1
    laser = sensing.Laser(8, 4.0)  # beam 1 is the diagonal (1, 1) -> (2, 2) -> (3, 3)
    assert laser.observe(occupancy, (1, 1))[3, 3] == 0
    occupancy[2, 1] = 1
    seen = laser.observe(occupancy, (1, 1))
    assert seen[2, 2] == -1 and seen[3, 3] == -1
    assert seen[1, 2] == 1 and seen[2, 1] == 1


def test_laser_pickles_and_compares():
    laser = sensing.Laser(90, 7.5)
    again = pickle.loads(pickle.dumps(laser))
    assert again == laser and hash(again) == hash(laser)
    assert (again.num_beams, again.range_cells) == (90, 7.5)
    occupancy = random_occupancy(1, (20, 20), 0.2)
    np.testing.assert_array_equal(
        again.observe(occupancy, (5, 5)), laser.observe(occupancy, (5, 5))
    )
    raw = pickle.loads(pickle.dumps(_core.Laser(90, 7.5)))
    assert raw.num_nodes == laser._core.num_nodes
    assert repr(laser) == "Laser(num_beams=90, range_cells=7.5)"


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"num_beams": 0}, ValueError, "num_beams"),
        ({"num_beams": -3}, ValueError, "num_beams"),
        ({"num_beams": 2.5}, TypeError, "num_beams"),
        ({"num_beams": True}, TypeError, "num_beams"),
        ({"range_cells": -1.0}, ValueError, "range_cells"),
        ({"range_cells": float("nan")}, ValueError, "range_cells"),
        ({"range_cells": float("inf")}, ValueError, "range_cells"),
        ({"range_cells": "far"}, TypeError, "range_cells"),
        ({"num_beams": 65536, "range_cells": 4000.0}, ValueError, "range_cells"),
    ],
)
def test_laser_rejects_bad_construction(kwargs, error, match):
    with pytest.raises(error, match=match):
        sensing.Laser(**kwargs)


def test_laser_rejects_bad_scans():
    laser = sensing.Laser(16, 3.0)
    occ = np.zeros((4, 5), np.int8)
    known = np.full((4, 5), -1, np.int8)
    with pytest.raises(TypeError, match="occupancy"):
        laser.scan(occ.astype(np.float64), known, [(1, 1)])
    with pytest.raises(ValueError, match="occupancy"):
        laser.scan(occ[None], known, [(1, 1)])
    with pytest.raises(ValueError, match="known"):
        laser.scan(occ, known[:3], [(1, 1)])
    with pytest.raises(ValueError, match="occupancy"):
        laser.scan(occ - 1, known, [(1, 1)])
    with pytest.raises(ValueError, match="known"):
        laser.scan(occ, known + 3, [(1, 1)])
    with pytest.raises(IndexError, match="cells"):
        laser.scan(occ, known, [(4, 0)])
    with pytest.raises(IndexError, match="cells"):
        laser.scan(occ, known, [(-1, 0)])
    with pytest.raises(TypeError, match="cells"):
        laser.scan(occ, known, [(1.5, 0.0)])
    with pytest.raises(ValueError, match="cells"):
        laser.scan(occ, known, [(1, 1, 1)])
    # Non-contiguous views are fine through the wrapper, refused by the raw binding.
    wide = np.zeros((4, 10), np.int8)
    view = wide[:, ::2]
    np.testing.assert_array_equal(
        laser.scan(view, known, [(1, 1)]), laser.scan(occ, known, [(1, 1)])
    )
    with pytest.raises(ValueError, match="C-contiguous"):
        laser._core.scan(view, known, np.array([[1, 1]]))
    with pytest.raises(TypeError, match="int8"):
        laser._core.scan(occ.astype(np.int16), known, np.array([[1, 1]]))
    assert laser.scan(occ, known, np.zeros((0, 2), np.int64)).tolist() == known.tolist()


# ---------------------------------------------------------------------------------
# Motion.


def test_free_moves_go_exactly_step_cells():
    grid = np.zeros((12, 12), np.int8)
    start = np.array([[6.0, 6.0]] * 16)
    new, travelled = sensing.move(grid, start, np.arange(16), step_cells=1.8, num_headings=16)
    headings = 2 * math.pi * np.arange(16) / 16
    np.testing.assert_allclose(new[:, 0], 6 + 1.8 * np.sin(headings), atol=1e-12)
    np.testing.assert_allclose(new[:, 1], 6 + 1.8 * np.cos(headings), atol=1e-12)
    np.testing.assert_array_equal(travelled, 1.8)
    # Action 0 moves along +col, action 4 (of 16) along +row.
    assert new[0].tolist() == [6.0, 7.8] and new[4, 0] == pytest.approx(7.8)


def test_stay_and_blocked_moves_do_not_move():
    grid = np.zeros((6, 6), np.int8)
    grid[2, 4] = 1
    positions = np.array([[2.0, 2.0], [2.0, 2.0], [0.5, 2.0]])
    new, travelled = sensing.move(grid, positions, [16, 0, 12])
    np.testing.assert_array_equal(new, positions)  # stay; blocked by (2, 4); off the grid
    np.testing.assert_array_equal(travelled, 0.0)
    grid[2, 4] = -1  # unknown blocks too (masks use the known map)
    assert sensing.move(grid, positions[1:2], [0])[1].tolist() == [0.0]


def test_motion_corner_rule():
    grid = np.zeros((5, 5), np.int8)
    grid[1, 2] = 1
    step = math.sqrt(2)
    # Heading pi/4 from (1, 1) crosses the corner between (1, 2) and (2, 1).
    assert sensing.move(grid, [(1.0, 1.0)], [1], step, 8)[1].tolist() == [0.0]
    assert not sensing.segment_clear(grid, (1.0, 1.0), (2.0, 2.0))
    assert sensing.action_masks(grid, [(1.0, 1.0)], step, 8)[0, 1] == 0
    grid[1, 2] = 0
    assert sensing.move(grid, [(1.0, 1.0)], [1], step, 8)[1].tolist() == [step]
    assert sensing.segment_clear(grid, (1.0, 1.0), (2.0, 2.0))


def test_motion_matches_reference_on_random_grids():
    rng = np.random.default_rng(5)
    for seed in range(20):
        grid = random_occupancy(seed, (15, 17), 0.25)
        grid[rng.random(grid.shape) < 0.1] = -1
        cells = np.argwhere(grid == 0)
        picks = cells[rng.choice(len(cells), size=6)]
        positions = picks + rng.uniform(-0.49, 0.49, size=picks.shape)
        num_headings = int(rng.choice([4, 8, 16, 7]))
        step = float(rng.uniform(0.3, 3.0))
        actions = rng.integers(0, num_headings + 1, size=len(positions))
        new, travelled = sensing.move(grid, positions, actions, step, num_headings)
        exp_new, exp_travelled = ref.move(grid, positions, actions, step, num_headings)
        np.testing.assert_allclose(new, exp_new, atol=1e-12)
        np.testing.assert_array_equal(travelled, exp_travelled)
        masks = sensing.action_masks(grid, positions, step, num_headings)
        assert masks.dtype == np.int8 and masks.shape == (6, num_headings + 1)
        assert (masks[:, -1] == 1).all()
        for i, p in enumerate(positions):
            for a in range(num_headings):
                heading = 2 * math.pi * a / num_headings
                end = (p[0] + step * math.sin(heading), p[1] + step * math.cos(heading))
                clear = sensing.segment_clear(grid, p, end)
                assert masks[i, a] == clear == ref.segment_free(grid, tuple(p), end)
            moved = sensing.move(
                grid,
                np.repeat(p[None], num_headings + 1, 0),
                np.arange(num_headings + 1),
                step,
                num_headings,
            )[1]
            np.testing.assert_array_equal(moved[:-1] > 0, masks[i, :-1] == 1)


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda g: sensing.move(g, [(2.0, 2.0)], [17]), ValueError, r"actions.*\[0, 16\]"),
        (lambda g: sensing.move(g, [(2.0, 2.0)], [-1]), ValueError, r"actions.*\[0, 16\]"),
        (lambda g: sensing.move(g, [(2.0, 2.0)], [5], 1.0, 4), ValueError, r"actions.*\[0, 4\]"),
        (lambda g: sensing.move(g, [(2.0, 2.0)], [0.5]), TypeError, "actions"),
        (lambda g: sensing.move(g, [(2.0, 2.0)], [0, 1]), ValueError, "actions"),
        (lambda g: sensing.move(g, [(math.nan, 2.0)], [0]), ValueError, "positions"),
        (lambda g: sensing.move(g, [(2.0, 9.0)], [0]), IndexError, "positions"),
        (lambda g: sensing.move(g, [(2.0, 2.0)], [0], step_cells=0.0), ValueError, "step_cells"),
        (
            lambda g: sensing.move(g, [(2.0, 2.0)], [0], step_cells=math.nan),
            ValueError,
            "step_cells",
        ),
        (lambda g: sensing.move(g, [(2.0, 2.0)], [0], num_headings=0), ValueError, "num_headings"),
        (lambda g: sensing.move(g.astype(float), [(2.0, 2.0)], [0]), TypeError, "occupancy"),
        (lambda g: sensing.action_masks(g[0], [(2.0, 2.0)]), ValueError, "known"),
        (lambda g: sensing.action_masks(g, [(2.0, -3.0)]), IndexError, "positions"),
        (lambda g: sensing.segment_clear(g, (0.0, 0.0), (math.inf, 0.0)), ValueError, "end"),
        (lambda g: sensing.segment_clear(g, (0.0,), (1.0, 0.0)), ValueError, "start"),
    ],
)
def test_motion_rejects_bad_input(call, error, match):
    with pytest.raises(error, match=match):
        call(np.zeros((5, 5), np.int8))


def test_raw_binding_errors_are_specific():
    grid = np.zeros((5, 5), np.int8)
    with pytest.raises(ValueError, match="C-contiguous"):
        _core.move_robots(
            np.zeros((5, 10), np.int8)[:, ::2], np.zeros((1, 2)), np.zeros(1, np.int64), 1.0, 4
        )
    with pytest.raises(TypeError, match="float64"):
        _core.move_robots(grid, np.zeros((1, 2), np.float32), np.zeros(1, np.int64), 1.0, 4)
    with pytest.raises(ValueError, match="num_headings"):
        _core.action_masks(grid, np.zeros((1, 2)), 1.0, -2)
    with pytest.raises(ValueError, match="num_beams"):
        _core.Laser(-1, 3.0)


@pytest.mark.parametrize(("step_cells", "num_headings"), [(1.8, 16), (1.5, 8), (2.5, 12)])
def test_move_offsets_are_what_a_free_move_does(step_cells, num_headings):
    offsets = sensing.move_offsets(step_cells, num_headings)
    assert offsets.shape == (num_headings, 2)
    free = np.zeros((41, 41), np.int8)
    start = np.full((num_headings, 2), 20.0)
    moved, travelled = sensing.move(
        free, start, np.arange(num_headings), step_cells=step_cells, num_headings=num_headings
    )
    np.testing.assert_allclose(moved - start, offsets, atol=1e-12)
    np.testing.assert_allclose(travelled, step_cells)
    # By hand: heading 0 is +col (x), a quarter turn is +row (y).
    np.testing.assert_allclose(offsets[0], [0.0, step_cells], atol=1e-12)
    if num_headings % 4 == 0:
        np.testing.assert_allclose(offsets[num_headings // 4], [step_cells, 0.0], atol=1e-12)
