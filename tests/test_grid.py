"""The Rust grid toolkit against slow references, on seeded random grids of several sizes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.ndimage
from hypothesis import given, settings
from hypothesis import strategies as st

from benchmarks.baselines import distance_field_scipy
from mrlsp_env import _core, grid
from tests import reference

SQRT2 = math.sqrt(2.0)


def random_grid(rng: np.random.Generator, rows: int, cols: int, p_free: float) -> np.ndarray:
    return rng.random((rows, cols)) < p_free


@st.composite
def grids_with_sources(draw):
    rows = draw(st.integers(1, 14))
    cols = draw(st.integers(1, 14))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    free = random_grid(rng, rows, cols, draw(st.floats(0.3, 1.0)))
    k = draw(st.integers(1, 3))
    sources = [(int(rng.integers(rows)), int(rng.integers(cols))) for _ in range(k)]
    return free, sources


def assert_same_field(actual: np.ndarray, expected: np.ndarray) -> None:
    assert actual.dtype == np.float64
    np.testing.assert_array_equal(np.isinf(actual), np.isinf(expected))
    finite = np.isfinite(expected)
    np.testing.assert_allclose(actual[finite], expected[finite], rtol=0, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(grids_with_sources())
def test_distance_field_matches_textbook_dijkstra(case):
    free, sources = case
    assert_same_field(grid.distance_field(free, sources), reference.dijkstra(free, sources))


@pytest.mark.parametrize("shape", [(1, 1), (1, 40), (33, 17), (64, 64), (150, 100), (300, 500)])
@pytest.mark.parametrize("p_free", [0.55, 0.8, 1.0])
def test_distance_field_matches_scipy_dijkstra(shape, p_free):
    rng = np.random.default_rng(hash((shape, p_free)) % 2**32)
    free = random_grid(rng, *shape, p_free)
    sources = np.stack([rng.integers(shape[0], size=3), rng.integers(shape[1], size=3)], axis=1)
    assert_same_field(grid.distance_field(free, sources), distance_field_scipy(free, sources))


def test_open_grid_is_octile_distance():
    rows, cols = np.mgrid[0:20, 0:30]
    lo, hi = np.minimum(rows, cols), np.maximum(rows, cols)
    np.testing.assert_allclose(
        grid.distance_field(np.ones((20, 30), bool), [(0, 0)]), lo * SQRT2 + (hi - lo), atol=1e-12
    )


def test_unreachable_cells_are_inf_not_a_magic_number():
    free = np.ones((5, 5), bool)
    free[:, 2] = False
    dist = grid.distance_field(free, [(0, 0)])
    assert np.isinf(dist[:, 2:]).all()
    assert np.isfinite(dist[:, :2]).all()
    assert dist[np.isfinite(dist)].max() < 10


def test_sources_need_not_be_traversable():
    free = np.array([[False, True, True]])
    np.testing.assert_array_equal(grid.distance_field(free, [(0, 0)]), [[0.0, 1.0, 2.0]])


def test_accepts_non_contiguous_input_through_the_wrapper():
    rng = np.random.default_rng(3)
    free = random_grid(rng, 40, 60, 0.8)
    view = np.asfortranarray(free)[:, ::2]
    assert_same_field(grid.distance_field(view, [(0, 0)]), reference.dijkstra(view, [(0, 0)]))


@pytest.mark.parametrize("seed", range(20))
def test_shortest_path_is_a_shortest_path(seed):
    rng = np.random.default_rng(seed)
    free = random_grid(rng, 30, 40, 0.75)
    sources = [(int(rng.integers(30)), int(rng.integers(40))) for _ in range(2)]
    dist = grid.distance_field(free, sources)
    reachable = np.argwhere(np.isfinite(dist))
    target = tuple(int(v) for v in reachable[rng.integers(len(reachable))])
    path = grid.shortest_path(dist, target)
    assert path.dtype == np.int64 and path.shape[1] == 2
    assert tuple(path[-1]) == target
    assert tuple(path[0]) in sources
    steps = np.abs(np.diff(path, axis=0))
    assert (steps.max(axis=1, initial=1) == 1).all()
    assert all(free[r, c] for r, c in path[1:])
    length = float(np.where(steps.sum(axis=1) == 2, SQRT2, 1.0).sum())
    assert length == pytest.approx(dist[target], abs=1e-9)


def test_shortest_path_of_a_source_is_that_cell():
    dist = grid.distance_field(np.ones((3, 3), bool), [(1, 1)])
    np.testing.assert_array_equal(grid.shortest_path(dist, (1, 1)), [[1, 1]])


@pytest.mark.parametrize("radius", [0.0, 1.0, 1.5, 2.0, 2.9, 4.2])
@pytest.mark.parametrize("seed", range(3))
def test_inflate_matches_brute_force_and_edt(radius, seed):
    rng = np.random.default_rng(seed)
    occupied = rng.random((25, 31)) < 0.05
    out = grid.inflate(occupied, radius)
    assert out.dtype == np.bool_
    np.testing.assert_array_equal(out, reference.inflate(occupied, radius))
    edt = scipy.ndimage.distance_transform_edt(~occupied)
    np.testing.assert_array_equal(out, edt**2 <= radius * radius + 1e-9)


def test_inflate_of_empty_and_full_grids():
    assert not grid.inflate(np.zeros((4, 4), bool), 3).any()
    assert grid.inflate(np.ones((4, 4), bool), 0).all()


@pytest.mark.parametrize("connectivity", [4, 8])
@pytest.mark.parametrize("shape", [(1, 1), (7, 9), (40, 30), (120, 200)])
def test_components_match_scipy_label(connectivity, shape):
    rng = np.random.default_rng(shape[0] * 1000 + shape[1] + connectivity)
    mask = rng.random(shape) < 0.5
    labels, count = grid.connected_components(mask, connectivity)
    structure = np.ones((3, 3)) if connectivity == 8 else None
    expected, expected_count = scipy.ndimage.label(mask, structure=structure)
    assert labels.dtype == np.int32
    assert count == expected_count
    np.testing.assert_array_equal(labels, expected)
    if shape[0] * shape[1] <= 1200:
        ref_labels, ref_count = reference.components(mask, connectivity)
        assert count == ref_count
        np.testing.assert_array_equal(labels, ref_labels)


# ---- bad input: clear exceptions that name the parameter, never a crash ----


def test_wrapper_rejects_bad_input():
    free = np.ones((4, 4), bool)
    with pytest.raises(TypeError, match="traversable"):
        grid.distance_field(free.astype(np.float32), [(0, 0)])
    with pytest.raises(ValueError, match="traversable"):
        grid.distance_field(np.ones(4, bool), [(0, 0)])
    with pytest.raises(ValueError, match="sources"):
        grid.distance_field(free, [])
    with pytest.raises(IndexError, match="sources"):
        grid.distance_field(free, [(4, 0)])
    with pytest.raises(IndexError, match="sources"):
        grid.distance_field(free, [(0, -1)])
    with pytest.raises(TypeError, match="sources"):
        grid.distance_field(free, [(0.5, 1.0)])
    with pytest.raises(ValueError, match="sources"):
        grid.distance_field(free, [(0, 1, 2)])
    dist = grid.distance_field(np.array([[True, False]]), [(0, 0)])
    with pytest.raises(ValueError, match="unreachable"):
        grid.shortest_path(dist, (0, 1))
    with pytest.raises(IndexError, match="target"):
        grid.shortest_path(dist, (3, 3))
    with pytest.raises(TypeError, match="distances"):
        grid.shortest_path(dist.astype(np.float32), (0, 0))
    with pytest.raises(ValueError, match="distances"):
        grid.shortest_path(np.array([[0.0, np.nan]]), (0, 1))
    with pytest.raises(ValueError, match="radius_cells"):
        grid.inflate(free, -1)
    with pytest.raises(ValueError, match="radius_cells"):
        grid.inflate(free, float("nan"))
    with pytest.raises(TypeError, match="occupied"):
        grid.inflate(free.astype(np.int64), 1)
    with pytest.raises(ValueError, match="connectivity"):
        grid.connected_components(free, 6)


def test_core_rejects_wrong_dtype_shape_and_layout():
    ok = np.ones((4, 6), np.uint8)
    src = np.zeros((1, 2), np.int64)
    with pytest.raises(TypeError, match="traversable.*uint8.*float64"):
        _core.distance_field(ok.astype(np.float64), src)
    with pytest.raises(TypeError, match="traversable"):
        _core.distance_field([[1, 1]], src)
    with pytest.raises(ValueError, match="traversable.*C-contiguous"):
        _core.distance_field(ok[:, ::2], src)
    with pytest.raises(ValueError, match="traversable.*C-contiguous"):
        _core.distance_field(np.asfortranarray(ok), src)
    with pytest.raises(ValueError, match="traversable must be 2-D"):
        _core.distance_field(np.ones(5, np.uint8), src)
    with pytest.raises(TypeError, match="sources.*int64"):
        _core.distance_field(ok, src.astype(np.int32))
    with pytest.raises(ValueError, match="sources"):
        _core.distance_field(ok, np.zeros((2, 3), np.int64))
    with pytest.raises(IndexError, match="sources"):
        _core.distance_field(ok, np.array([[-5, 0]], np.int64))
    with pytest.raises(TypeError, match="distances.*float64"):
        _core.shortest_path(np.zeros((2, 2), np.float32), 0, 0)
    with pytest.raises(IndexError, match="target"):
        _core.shortest_path(np.zeros((2, 2)), -1, 0)
    with pytest.raises(TypeError, match="occupied"):
        _core.inflate(ok.astype(bool), 1.0)
    with pytest.raises(ValueError, match="mask.*C-contiguous"):
        _core.connected_components(ok.T, 8)
    with pytest.raises(ValueError, match="connectivity"):
        _core.connected_components(ok, 0)


def test_empty_grids_do_not_crash():
    with pytest.raises(IndexError, match="sources"):
        grid.distance_field(np.zeros((0, 0), bool), [(0, 0)])
    labels, count = grid.connected_components(np.zeros((0, 5), bool))
    assert labels.shape == (0, 5) and count == 0
    assert grid.inflate(np.zeros((0, 3), bool), 2).shape == (0, 3)


@settings(max_examples=200, deadline=None)
@given(grids_with_sources(), st.integers(0, 2**32 - 1), st.integers(0, 8))
def test_distances_at_equal_the_whole_field_bit_for_bit(case, seed, k):
    free, sources = case
    rng = np.random.default_rng(seed)
    rows, cols = free.shape
    # Random cells: walls, sources, walled-in and repeated cells included.
    targets = [(int(rng.integers(rows)), int(rng.integers(cols))) for _ in range(k)]
    targets += sources[:1] * int(rng.integers(2))
    got = grid.distances_at(free, sources, targets)
    field = grid.distance_field(free, sources)
    assert got.dtype == np.float64 and got.shape == (len(targets),)
    expected = np.array([field[t] for t in targets], dtype=np.float64)
    np.testing.assert_array_equal(got, expected)


def test_distances_at_stop_early_and_check_their_input():
    free = np.ones((300, 300), dtype=bool)
    near = grid.distances_at(free, [(0, 0)], [(1, 1), (0, 3)])
    np.testing.assert_array_equal(near, [SQRT2, 3.0])
    assert grid.distances_at(free, [(0, 0)], []).shape == (0,)
    with pytest.raises(IndexError, match="targets"):
        grid.distances_at(free, [(0, 0)], [(300, 0)])
    with pytest.raises(TypeError, match="targets must hold integer"):
        grid.distances_at(free, [(0, 0)], [(1.5, 0.0)])
    with pytest.raises(TypeError, match="traversable must be a boolean array"):
        grid.distances_at(free.astype(np.uint8), [(0, 0)], [(1, 1)])
