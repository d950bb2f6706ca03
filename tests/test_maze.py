"""Invariants of the guided maze generator, read back off the generated grids.

The checks recompute the maze's structure from the occupancy and semantic grids with
their own geometry, so they do not trust the generator's internals.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mrlsp_env import grid
from mrlsp_env.maps import maze
from mrlsp_env.maps.common import path_midpoint
from mrlsp_env.maps.maze import MazeConfig
from mrlsp_env.maps.world import FREE, OCCUPIED, Semantic, World, occupancy_from_semantic

SMALL_SEEDS = range(200)
FULL_SEEDS = range(1000, 1020)

Cell = tuple[int, int]
Edge = tuple[Cell, Cell]


# --- Independent geometry -------------------------------------------------------------


def _cell_rect(cfg: MazeConfig, i: int, j: int) -> tuple[slice, slice]:
    """Grid slices of lattice cell (i, j), from the layout stated in the module docs."""
    c, w, b = cfg.corridor_width_cells, cfg.wall_thickness_cells, cfg.border_cells
    row0 = b + w + i * (c + w)
    col0 = b + w + j * (c + w)
    return slice(row0, row0 + c), slice(col0, col0 + c)


def _gap_rect(cfg: MazeConfig, a: Cell, b: Cell) -> tuple[slice, slice]:
    """Grid slices of the wall block between adjacent lattice cells a (first) and b."""
    rows, cols = _cell_rect(cfg, *a)
    w = cfg.wall_thickness_cells
    if b == (a[0], a[1] + 1):
        return rows, slice(cols.stop, cols.stop + w)
    assert b == (a[0] + 1, a[1])
    return slice(rows.stop, rows.stop + w), cols


def _candidate_edges(cfg: MazeConfig) -> list[Edge]:
    rows, cols = cfg.lattice_rows, cfg.lattice_cols
    right = [((i, j), (i, j + 1)) for i in range(rows) for j in range(cols - 1)]
    down = [((i, j), (i + 1, j)) for i in range(rows - 1) for j in range(cols)]
    return right + down


def _read_open_edges(world: World, cfg: MazeConfig) -> set[Edge]:
    """Openings read off the occupancy grid; each wall block must be all free or all wall."""
    opened = set()
    for a, b in _candidate_edges(cfg):
        block = world.occupancy[_gap_rect(cfg, a, b)]
        assert block.size == cfg.corridor_width_cells * cfg.wall_thickness_cells
        if (block == FREE).all():
            opened.add((a, b))
        else:
            assert (block == OCCUPIED).all(), f"wall block {a}-{b} is partly open"
    return opened


def _bfs_route(edges: set[Edge], start: Cell, goal: Cell) -> list[Cell]:
    neighbours: dict[Cell, list[Cell]] = {}
    for a, b in edges:
        neighbours.setdefault(a, []).append(b)
        neighbours.setdefault(b, []).append(a)
    previous: dict[Cell, Cell | None] = {start: None}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        for nxt in neighbours.get(cell, []):
            if nxt not in previous:
                previous[nxt] = cell
                queue.append(nxt)
    assert goal in previous, "goal's lattice cell is unreachable in the maze graph"
    route = [goal]
    while (parent := previous[route[-1]]) is not None:
        route.append(parent)
    return route[::-1]


def _reachable(edges: set[Edge], start: Cell) -> set[Cell]:
    neighbours: dict[Cell, list[Cell]] = {}
    for a, b in edges:
        neighbours.setdefault(a, []).append(b)
        neighbours.setdefault(b, []).append(a)
    seen = {start}
    stack = [start]
    while stack:
        for nxt in neighbours.get(stack.pop(), []):
            if nxt not in seen:
                seen.add(nxt)
                stack.append(nxt)
    return seen


def _containing_cell(cfg: MazeConfig, row: int, col: int) -> Cell:
    for i in range(cfg.lattice_rows):
        for j in range(cfg.lattice_cols):
            rows, cols = _cell_rect(cfg, i, j)
            if rows.start <= row < rows.stop and cols.start <= col < cols.stop:
                return i, j
    raise AssertionError(f"cell ({row}, {col}) lies in no lattice cell")


def _centre(cfg: MazeConfig, i: int, j: int) -> Cell:
    rows, cols = _cell_rect(cfg, i, j)
    half = cfg.corridor_width_cells // 2
    return rows.start + half, cols.start + half


# --- The invariant battery ------------------------------------------------------------


def check_maze_world(world: World, cfg: MazeConfig) -> None:
    """Assert every structural invariant of a guided maze world."""
    c, w, b = cfg.corridor_width_cells, cfg.wall_thickness_cells, cfg.border_cells
    n_rows, n_cols = cfg.lattice_rows, cfg.lattice_cols
    assert world.kind == "maze"
    assert world.params == cfg
    assert world.resolution_m == cfg.resolution_m
    assert world.shape == (
        2 * b + n_rows * c + (n_rows + 1) * w,
        2 * b + n_cols * c + (n_cols + 1) * w,
    )
    assert world.occupancy.dtype == np.int8
    assert world.semantic.dtype == np.uint8
    np.testing.assert_array_equal(world.occupancy, occupancy_from_semantic(world.semantic))
    assert set(np.unique(world.semantic)) <= {
        Semantic.MAZE_FLOOR,
        Semantic.MAZE_PATH,
        Semantic.MAZE_WALL,
    }

    # Every lattice cell is a fully free square of corridor width.
    for i in range(n_rows):
        for j in range(n_cols):
            assert (world.occupancy[_cell_rect(cfg, i, j)] == FREE).all()

    # The lattice graph read off the grid is a spanning tree.
    edges = _read_open_edges(world, cfg)
    n_cells = n_rows * n_cols
    assert len(edges) == n_cells - 1
    assert len(_reachable(edges, (0, 0))) == n_cells

    # Generator start and goal: centres of two distinct lattice cells.
    start_cell = world.cell_of(world.generator_start)
    goal_cell = world.goal_cell
    start_lattice = _containing_cell(cfg, *start_cell)
    goal_lattice = _containing_cell(cfg, *goal_cell)
    assert start_lattice != goal_lattice
    assert start_cell == _centre(cfg, *start_lattice)
    assert goal_cell == _centre(cfg, *goal_lattice)
    assert (world.generator_start.x, world.generator_start.y) == world.to_metres(*start_cell)
    assert (world.goal.x, world.goal.y) == world.to_metres(*goal_cell)

    # Semantic grid: walls everywhere but the cells and openings; the route and the
    # openings between its consecutive cells are MAZE_PATH, and nothing else is.
    route = _bfs_route(edges, start_lattice, goal_lattice)
    expected = np.full(world.shape, Semantic.MAZE_WALL, dtype=np.uint8)
    for i in range(n_rows):
        for j in range(n_cols):
            expected[_cell_rect(cfg, i, j)] = Semantic.MAZE_FLOOR
    for a, b_ in edges:
        expected[_gap_rect(cfg, a, b_)] = Semantic.MAZE_FLOOR
    for i, j in route:
        expected[_cell_rect(cfg, i, j)] = Semantic.MAZE_PATH
    for a, b_ in zip(route[:-1], route[1:], strict=True):
        expected[_gap_rect(cfg, *sorted((a, b_)))] = Semantic.MAZE_PATH
    np.testing.assert_array_equal(world.semantic, expected)

    # The free space is one 8-connected region (no leaks, nothing sealed off).
    _, count = grid.connected_components(world.occupancy == FREE, connectivity=8)
    assert count == 1

    # guide_path: the centre line from generator start to goal, on MAZE_PATH cells.
    path = world.guide_path
    assert path.dtype == np.int64
    assert path.ndim == 2 and path.shape[1] == 2
    assert tuple(path[0]) == start_cell
    assert tuple(path[-1]) == goal_cell
    steps = np.abs(np.diff(path, axis=0))
    assert (steps.max(axis=1) == 1).all(), "guide_path must be 8-connected without repeats"
    assert len({tuple(p) for p in path.tolist()}) == len(path)
    assert (world.semantic[path[:, 0], path[:, 1]] == Semantic.MAZE_PATH).all()
    path_cells = {tuple(p) for p in path.tolist()}
    assert all(_centre(cfg, i, j) in path_cells for i, j in route)

    # Start rule.
    free = world.occupancy == FREE
    from_start = grid.distance_field(free, [start_cell])
    total = from_start[goal_cell]
    assert np.isfinite(total)
    if cfg.start_mode == "generator":
        assert world.start == world.generator_start
    else:
        mid = world.start_cell
        from_goal = grid.distance_field(free, [goal_cell])
        # On a shortest start-goal path, about half way along it.
        assert math.isclose(from_start[mid] + from_goal[mid], total, rel_tol=1e-9)
        assert abs(from_start[mid] - total / 2) <= math.sqrt(2) + 1e-9
        assert world.semantic[mid] == Semantic.MAZE_PATH
        expected_cell, expected_yaw = path_midpoint(world.occupancy, start_cell, goal_cell)
        assert mid == expected_cell
        assert world.start.yaw == expected_yaw
        assert (world.start.x, world.start.y) == world.to_metres(*mid)


# --- Tests ----------------------------------------------------------------------------


def test_default_config_matches_reference() -> None:
    cfg = MazeConfig()
    assert (cfg.lattice_rows, cfg.lattice_cols) == (6, 8)
    assert (cfg.corridor_width_cells, cfg.wall_thickness_cells) == (14, 8)
    assert cfg.resolution_m == 0.3
    assert cfg.start_mode == "midpoint"
    assert maze.grid_shape(cfg) == (144, 188)
    world = maze.generate(1000)
    assert world.shape == (144, 188)
    assert world.resolution_m == 0.3
    assert world.params == cfg


@pytest.mark.parametrize("seed", SMALL_SEEDS)
def test_small_maze_invariants(seed: int) -> None:
    cfg = MazeConfig.small()
    check_maze_world(maze.generate(seed, cfg), cfg)


@pytest.mark.parametrize("seed", FULL_SEEDS)
def test_full_maze_invariants(seed: int) -> None:
    check_maze_world(maze.generate(seed), MazeConfig())


@pytest.mark.parametrize("seed", range(0, 100, 10))
@pytest.mark.parametrize("small", [True, False])
def test_generator_start_mode(seed: int, small: bool) -> None:
    cfg = dataclasses.replace(MazeConfig.small() if small else MazeConfig(), start_mode="generator")
    world = maze.generate(seed, cfg)
    check_maze_world(world, cfg)
    # The start mode changes only the start.
    other = maze.generate(seed, dataclasses.replace(cfg, start_mode="midpoint"))
    np.testing.assert_array_equal(world.semantic, other.semantic)
    assert world.generator_start == other.generator_start
    assert world.goal == other.goal


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    lattice_rows=st.integers(1, 5),
    lattice_cols=st.integers(1, 5),
    corridor=st.integers(1, 6),
    wall=st.integers(1, 4),
    border=st.integers(0, 3),
    start_mode=st.sampled_from(["midpoint", "generator"]),
    seed=st.integers(0, 199),
)
def test_invariants_over_configs(
    lattice_rows: int,
    lattice_cols: int,
    corridor: int,
    wall: int,
    border: int,
    start_mode: str,
    seed: int,
) -> None:
    assume(lattice_rows * lattice_cols >= 2)
    cfg = MazeConfig(
        lattice_rows=lattice_rows,
        lattice_cols=lattice_cols,
        corridor_width_cells=corridor,
        wall_thickness_cells=wall,
        border_cells=border,
        resolution_m=0.25,
        start_mode=start_mode,  # type: ignore[arg-type]
    )
    check_maze_world(maze.generate(seed, cfg), cfg)


@pytest.mark.parametrize("cfg", [MazeConfig.small(), MazeConfig()], ids=["small", "full"])
def test_same_seed_same_world(cfg: MazeConfig) -> None:
    for seed in (0, 7, 1234):
        first, second = maze.generate(seed, cfg), maze.generate(seed, cfg)
        assert first == second
        assert first.fingerprint() == second.fingerprint()


def test_generation_does_not_touch_global_rng() -> None:
    # The legacy global state is exactly what must stay untouched, hence the legacy API.
    np.random.seed(0)  # noqa: NPY002
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    maze.generate(3)
    np.testing.assert_array_equal(np.random.get_state()[1], before)  # noqa: NPY002


def test_different_seeds_different_mazes() -> None:
    full = {maze.generate(seed).occupancy.tobytes() for seed in FULL_SEEDS}
    assert len(full) == len(FULL_SEEDS)
    # A 3 x 4 lattice has only a few thousand spanning trees, so allow rare repeats
    # of the walls; start and goal make whole worlds differ almost always.
    small = [maze.generate(seed, MazeConfig.small()) for seed in SMALL_SEEDS]
    assert len({w.occupancy.tobytes() for w in small}) >= 0.9 * len(small)
    assert len({w.semantic.tobytes() for w in small}) >= 0.95 * len(small)


@pytest.mark.parametrize("seed", [0, 5, 1000])
def test_helpers_agree_with_grid(seed: int) -> None:
    cfg = MazeConfig.small()
    world = maze.generate(seed, cfg)
    edges = _read_open_edges(world, cfg)
    assert set(maze.maze_edges(seed, cfg)) == edges
    assert list(maze.maze_edges(seed, cfg)) == sorted(edges)
    start = _containing_cell(cfg, *world.cell_of(world.generator_start))
    goal = _containing_cell(cfg, *world.goal_cell)
    assert list(maze.guide_route(seed, cfg)) == _bfs_route(edges, start, goal)
    assert set(maze.lattice_edges(cfg)) == set(_candidate_edges(cfg))
    for a, b in _candidate_edges(cfg):
        assert maze.opening_bounds(cfg, a, b) == _gap_rect(cfg, a, b)
        assert maze.opening_bounds(cfg, b, a) == _gap_rect(cfg, a, b)
    for i in range(cfg.lattice_rows):
        for j in range(cfg.lattice_cols):
            assert maze.lattice_cell_bounds(cfg, i, j) == _cell_rect(cfg, i, j)
            assert maze.lattice_cell_centre(cfg, i, j) == _centre(cfg, i, j)
    rows, cols = world.shape
    for row in range(rows):
        for col in range(cols):
            owner = maze.lattice_cell_of(cfg, row, col)
            if owner is None:
                assert all(
                    not (r.start <= row < r.stop and c.start <= col < c.stop)
                    for r, c in (
                        _cell_rect(cfg, i, j)
                        for i in range(cfg.lattice_rows)
                        for j in range(cfg.lattice_cols)
                    )
                )
            else:
                assert owner == _containing_cell(cfg, row, col)


def test_default_geometry_by_hand() -> None:
    cfg = MazeConfig()
    # Border 2 + outer wall 8 = 10 cells before the first corridor; pitch 14 + 8 = 22.
    assert maze.lattice_cell_bounds(cfg, 0, 0) == (slice(10, 24), slice(10, 24))
    assert maze.lattice_cell_bounds(cfg, 5, 7) == (slice(120, 134), slice(164, 178))
    assert maze.opening_bounds(cfg, (0, 0), (0, 1)) == (slice(10, 24), slice(24, 32))
    assert maze.opening_bounds(cfg, (0, 0), (1, 0)) == (slice(24, 32), slice(10, 24))
    assert maze.lattice_cell_centre(cfg, 0, 0) == (17, 17)
    assert len(maze.lattice_edges(cfg)) == 6 * 7 + 5 * 8


def test_helpers_reject_bad_cells() -> None:
    cfg = MazeConfig.small()
    with pytest.raises(IndexError, match="lattice"):
        maze.lattice_cell_bounds(cfg, 3, 0)
    with pytest.raises(IndexError, match="lattice"):
        maze.lattice_cell_centre(cfg, 0, -1)
    with pytest.raises(ValueError, match="adjacent"):
        maze.opening_bounds(cfg, (0, 0), (1, 1))
    with pytest.raises(ValueError, match="adjacent"):
        maze.opening_bounds(cfg, (0, 0), (0, 0))


@pytest.mark.parametrize(
    ("field", "value", "error"),
    [
        ("lattice_rows", 0, ValueError),
        ("lattice_rows", 2.0, TypeError),
        ("lattice_rows", True, TypeError),
        ("lattice_cols", -1, ValueError),
        ("lattice_cols", "8", TypeError),
        ("corridor_width_cells", 0, ValueError),
        ("corridor_width_cells", 1.5, TypeError),
        ("wall_thickness_cells", 0, ValueError),
        ("wall_thickness_cells", None, TypeError),
        ("border_cells", -1, ValueError),
        ("border_cells", 0.5, TypeError),
        ("resolution_m", float("nan"), ValueError),
        ("resolution_m", float("inf"), ValueError),
        ("resolution_m", 0.0, ValueError),
        ("resolution_m", -0.3, ValueError),
        ("resolution_m", "0.3", TypeError),
        ("start_mode", "random", ValueError),
    ],
)
def test_bad_config_raises(field: str, value: object, error: type[Exception]) -> None:
    with pytest.raises(error, match=field):
        MazeConfig(**{field: value})  # type: ignore[arg-type]


def test_single_cell_lattice_rejected() -> None:
    with pytest.raises(ValueError, match="lattice_rows"):
        MazeConfig(lattice_rows=1, lattice_cols=1)


def test_zero_border_and_integer_resolution_accepted() -> None:
    cfg = MazeConfig(border_cells=0, resolution_m=1)
    check_maze_world(maze.generate(0, cfg), cfg)


def test_config_is_frozen() -> None:
    cfg = MazeConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.lattice_rows = 3  # type: ignore[misc]


@pytest.mark.parametrize(
    ("seed", "error"),
    [(-1, ValueError), (1.5, TypeError), ("3", TypeError), (True, TypeError), (None, TypeError)],
)
def test_bad_seed_raises(seed: object, error: type[Exception]) -> None:
    with pytest.raises(error, match="seed"):
        maze.generate(seed)  # type: ignore[arg-type]
    with pytest.raises(error, match="seed"):
        maze.maze_edges(seed)  # type: ignore[arg-type]


def test_bad_cfg_type_raises() -> None:
    with pytest.raises(TypeError, match="cfg"):
        maze.generate(0, {"lattice_rows": 3})  # type: ignore[arg-type]


def test_numpy_integer_seed_accepted() -> None:
    assert maze.generate(np.int64(4), MazeConfig.small()) == maze.generate(4, MazeConfig.small())
