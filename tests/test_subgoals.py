"""Frontiers and subgoal distances against slow references, on hand-built, random and real maps."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.ndimage

from mrlsp_env import grid, subgoals
from mrlsp_env.maps import office
from mrlsp_env.maps.world import World
from mrlsp_env.sensing import Laser
from tests import reference

SQRT2 = math.sqrt(2.0)
INF = math.inf


def parse(text: str) -> np.ndarray:
    """``?`` unknown, ``.`` free, ``#`` occupied."""
    lines = [line.strip() for line in text.strip().splitlines()]
    table = {"?": -1, ".": 0, "#": 1}
    return np.array([[table[ch] for ch in line] for line in lines], dtype=np.int8)


# Slow references ------------------------------------------------------------------


def reference_mask(known: np.ndarray) -> np.ndarray:
    rows, cols = known.shape
    mask = np.zeros((rows, cols), dtype=bool)
    for r in range(rows):
        for c in range(cols):
            if known[r, c] != -1:
                continue
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    nr, nc = r + dr, c + dc
                    if (dr, dc) != (0, 0) and 0 <= nr < rows and 0 <= nc < cols:
                        mask[r, c] |= known[nr, nc] == 0
    return mask


def reference_frontiers(known: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, tuple]]:
    """``(cells, centroid, point)`` per frontier, in the raster order of first cells."""
    labels, count = scipy.ndimage.label(reference_mask(known), structure=np.ones((3, 3)))
    firsts = []
    for label in range(1, count + 1):
        cells = np.argwhere(labels == label)
        centroid = cells.mean(axis=0)
        point = tuple(int(v) for v in cells[np.argmin(((cells - centroid) ** 2).sum(axis=1))])
        firsts.append((tuple(cells[0]), cells, centroid, point))
    firsts.sort(key=lambda entry: entry[0])
    return [entry[1:] for entry in firsts]


def reference_distances(known, robots, frontiers, goal, field=grid.distance_field):
    """Every distance by its own field, with the traversability of its definition."""
    points = [f.point for f in frontiers]
    known_space = known == 0
    for f in frontiers:
        known_space[f.cells[:, 0], f.cells[:, 1]] = True
    unknown = known == -1
    optimistic = known != 1
    n, m = len(robots), len(points)
    rows, cols = tuple(np.array(points, dtype=np.int64).reshape(m, 2).T)
    r2f = np.array([field(known_space, [r])[rows, cols] for r in robots]).reshape(n, m)
    f2g = field(unknown, [goal])[rows, cols]
    f2f = np.array([field(known_space, [p])[rows, cols] for p in points]).reshape(m, m)
    r2g = np.array([field(optimistic, [r])[goal] for r in robots]).reshape(n)
    return r2f, f2g, f2f, r2g


def assert_close(actual: np.ndarray, expected: np.ndarray) -> None:
    assert actual.dtype == np.float64
    assert actual.shape == expected.shape
    np.testing.assert_array_equal(np.isinf(actual), np.isinf(expected))
    finite = np.isfinite(expected)
    np.testing.assert_allclose(actual[finite], expected[finite], rtol=0, atol=1e-9)


def check_map(known, robots, goal, field=grid.distance_field) -> list[subgoals.Frontier]:
    """Frontiers and all distances of ``known`` against the references."""
    np.testing.assert_array_equal(subgoals.frontier_mask(known), reference_mask(known))
    frontiers = subgoals.extract_frontiers(known)
    expected = reference_frontiers(known)
    assert len(frontiers) == len(expected)
    for k, (f, (cells, centroid, point)) in enumerate(zip(frontiers, expected, strict=True)):
        assert f.id == k
        assert f.cells.dtype == np.int64
        np.testing.assert_array_equal(f.cells, cells)
        assert f.centroid == pytest.approx(tuple(centroid), abs=1e-12)
        assert f.point == point
    d = subgoals.subgoal_distances(known, robots, frontiers, goal, between_frontiers=True)
    r2f, f2g, f2f, r2g = reference_distances(known, robots, frontiers, goal, field)
    assert_close(d.robot_to_frontier, r2f)
    assert_close(d.frontier_to_goal, f2g)
    assert_close(d.frontier_to_frontier, f2f)
    assert_close(d.robot_to_goal, r2g)
    np.testing.assert_array_equal(d.frontier_to_frontier, d.frontier_to_frontier.T)
    assert (np.diag(d.frontier_to_frontier) == 0).all()
    plain = subgoals.subgoal_distances(known, robots, frontiers, goal)
    assert plain.frontier_to_frontier is None
    np.testing.assert_array_equal(plain.robot_to_frontier, d.robot_to_frontier)
    np.testing.assert_array_equal(plain.frontier_to_goal, d.frontier_to_goal)
    np.testing.assert_array_equal(plain.robot_to_goal, d.robot_to_goal)
    # As the planners call it: no robot-to-goal search, every other distance the same.
    bare = subgoals.subgoal_distances(
        known, robots, frontiers, goal, between_frontiers=True, robots_to_goal=False
    )
    assert bare.robot_to_goal is None
    np.testing.assert_array_equal(bare.robot_to_frontier, d.robot_to_frontier)
    np.testing.assert_array_equal(bare.frontier_to_goal, d.frontier_to_goal)
    np.testing.assert_array_equal(bare.frontier_to_frontier, d.frontier_to_frontier)
    # As the learned planners call it for their kept subgoals: no goal search either.
    between = subgoals.subgoal_distances(
        known,
        robots,
        frontiers,
        goal,
        between_frontiers=True,
        robots_to_goal=False,
        frontiers_to_goal=False,
    )
    assert between.frontier_to_goal is None and between.robot_to_goal is None
    np.testing.assert_array_equal(between.robot_to_frontier, d.robot_to_frontier)
    np.testing.assert_array_equal(between.frontier_to_frontier, d.frontier_to_frontier)
    return frontiers


# Hand-built maps with known answers -------------------------------------------------


def test_corridor_with_a_frontier_at_each_end():
    known = parse(
        """
        #########
        ?.......?
        #########
        """
    )
    frontiers = check_map(known, [(1, 2)], (1, 5))
    assert [f.point for f in frontiers] == [(1, 0), (1, 8)]
    assert [f.centroid for f in frontiers] == [(1.0, 0.0), (1.0, 8.0)]
    d = subgoals.subgoal_distances(known, [(1, 2)], frontiers, (1, 5), between_frontiers=True)
    np.testing.assert_array_equal(d.robot_to_frontier, [[2.0, 6.0]])
    np.testing.assert_array_equal(d.frontier_to_frontier, [[0.0, 8.0], [8.0, 0.0]])
    np.testing.assert_array_equal(d.robot_to_goal, [3.0])
    # The goal is known free and walled in: known free space is blocked for this distance.
    np.testing.assert_array_equal(d.frontier_to_goal, [INF, INF])


def test_frontier_behind_a_wall_is_unreachable():
    known = parse(
        """
        .....#..?
        .....#..?
        .....#..?
        """
    )
    frontiers = check_map(known, [(1, 1)], (1, 7))
    assert len(frontiers) == 1 and frontiers[0].point == (1, 8)
    d = subgoals.subgoal_distances(known, [(1, 1), (0, 6)], frontiers, (1, 7))
    np.testing.assert_allclose(d.robot_to_frontier, [[INF], [1.0 + SQRT2]], atol=1e-12)
    np.testing.assert_array_equal(d.robot_to_goal, [INF, SQRT2])
    np.testing.assert_array_equal(d.frontier_to_goal, [1.0])


def test_goal_in_unknown_space_behind_a_wall():
    known = parse(
        """
        ???????
        ???????
        ???????
        ###?###
        .......
        .......
        """
    )
    frontiers = check_map(known, [(5, 3)], (0, 3))
    assert [f.point for f in frontiers] == [(3, 3)]
    d = subgoals.subgoal_distances(known, [(5, 3), (4, 0)], frontiers, (0, 3))
    np.testing.assert_array_equal(d.frontier_to_goal, [3.0])
    np.testing.assert_allclose(d.robot_to_frontier, [[2.0], [2.0 + SQRT2]], atol=1e-12)
    np.testing.assert_allclose(d.robot_to_goal, [5.0, 5.0 + SQRT2], atol=1e-12)


def test_frontier_point_is_the_cell_nearest_the_centroid_first_in_raster_order():
    # An L of three frontier cells: the centroid (1/3, 1/3) is nearest (0, 0).
    known = parse(
        """
        ??#
        ?.#
        ###
        """
    )
    (frontier,) = check_map(known, [(1, 1)], (1, 1))
    np.testing.assert_array_equal(frontier.cells, [[0, 0], [0, 1], [1, 0]])
    assert frontier.centroid == pytest.approx((1 / 3, 1 / 3))
    assert frontier.point == (0, 0)
    # Two cells tie for nearest the centroid (0, 0.5): the first in raster order wins.
    (pair,) = subgoals.extract_frontiers(parse("??\n.#"))
    assert pair.point == (0, 0)


def test_robots_on_unknown_or_occupied_cells_leave_their_cell():
    known = parse(
        """
        ?????
        ?#...
        ?....
        """
    )
    check_map(known, [(1, 1), (0, 4), (2, 0)], (2, 4))
    check_map(known, [(1, 1), (0, 0)], (1, 1))  # the goal on an occupied cell
    check_map(known, [(2, 4)], (2, 4))  # robot on the goal


def test_maps_without_frontiers():
    known = np.zeros((4, 5), dtype=np.int8)
    assert subgoals.extract_frontiers(known) == []
    assert not subgoals.frontier_mask(known).any()
    d = subgoals.subgoal_distances(known, [(0, 0)], [], (3, 4), between_frontiers=True)
    assert d.robot_to_frontier.shape == (1, 0)
    assert d.frontier_to_goal.shape == (0,)
    assert d.frontier_to_frontier.shape == (0, 0)
    np.testing.assert_allclose(d.robot_to_goal, [3 * SQRT2 + 1])
    none = subgoals.subgoal_distances(known, [], [], (3, 4))
    assert none.robot_to_frontier.shape == (0, 0) and none.robot_to_goal.shape == (0,)
    assert subgoals.extract_frontiers(np.full((3, 3), -1, dtype=np.int8)) == []
    assert subgoals.extract_frontiers(np.zeros((0, 0), dtype=np.int8)) == []


# Seeded random maps -----------------------------------------------------------------


def random_known(rng: np.random.Generator, rows: int, cols: int, block: int) -> np.ndarray:
    """Random cells, in square blocks of ``block`` cells so that frontiers are long."""
    coarse = rng.choice(
        np.array([-1, 0, 1], dtype=np.int8),
        p=[0.4, 0.45, 0.15],
        size=(-(-rows // block), -(-cols // block)),
    )
    known = np.kron(coarse, np.ones((block, block), dtype=np.int8))[:rows, :cols]
    noise = rng.random((rows, cols)) < 0.05
    known[noise] = rng.choice(np.array([-1, 0, 1], dtype=np.int8), size=int(noise.sum()))
    return np.ascontiguousarray(known)


def random_cells(rng: np.random.Generator, shape, k: int) -> list[tuple[int, int]]:
    return [(int(rng.integers(shape[0])), int(rng.integers(shape[1]))) for _ in range(k)]


@pytest.mark.parametrize("seed", range(40))
def test_small_random_maps_against_textbook_dijkstra(seed):
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(1, 12)), int(rng.integers(1, 12)))
    known = random_known(rng, *shape, block=int(rng.integers(1, 3)))
    robots, goal = random_cells(rng, shape, 3), random_cells(rng, shape, 1)[0]
    check_map(known, robots, goal, reference.dijkstra)


@pytest.mark.parametrize("shape", [(1, 30), (25, 17), (64, 48), (130, 150)])
@pytest.mark.parametrize("block", [1, 4])
def test_random_maps_of_several_sizes(shape, block):
    rng = np.random.default_rng(shape[0] * 1000 + shape[1] * 10 + block)
    known = random_known(rng, *shape, block)
    check_map(known, random_cells(rng, shape, 3), random_cells(rng, shape, 1)[0])


def test_non_contiguous_maps_are_accepted():
    known = random_known(np.random.default_rng(5), 40, 60, 3)
    view = known[::2, ::3]
    assert not view.flags.c_contiguous
    check_map(view, [(0, 0)], (19, 19))


# Partially revealed real worlds ----------------------------------------------------


def revealed_office(seed: int, extra_scans: int = 0) -> tuple[World, np.ndarray]:
    world = office.generate(seed, office.OfficeConfig.small())
    laser = Laser(num_beams=256, range_cells=10.0)
    known = laser.observe(world.occupancy, world.start_cell)
    rng = np.random.default_rng(seed)
    for _ in range(extra_scans):
        free = np.argwhere(known == 0)
        known = laser.scan(world.occupancy, known, [tuple(free[rng.integers(len(free))])])
    return world, known


@pytest.mark.parametrize("seed", [1000, 1001, 1002, 1003])
@pytest.mark.parametrize("extra_scans", [0, 3])
def test_partially_revealed_offices(seed, extra_scans):
    world, known = revealed_office(seed, extra_scans)
    free = np.argwhere(known == 0)
    rng = np.random.default_rng(seed)
    robots = [world.start_cell] + [tuple(free[rng.integers(len(free))]) for _ in range(2)]
    frontiers = check_map(known, robots, world.goal_cell)
    assert frontiers, "a partly revealed office has frontiers"
    d = subgoals.subgoal_distances(known, robots, frontiers, world.goal_cell)
    # The robots stand in one observed region, so some frontier is reachable.
    assert np.isfinite(d.robot_to_frontier).any(axis=1).all()
    assert np.isfinite(d.robot_to_goal).all()


# Stable identity --------------------------------------------------------------------


def test_tracker_keeps_ids_of_unchanged_frontiers():
    known = parse(
        """
        ?????????
        #.......#
        ?????????
        """
    )
    tracker = subgoals.FrontierTracker()
    assert [f.id for f in tracker.update(known)] == [0, 1]
    assert [f.id for f in tracker.update(known)] == [0, 1]
    assert tracker.next_id == 2
    known[0, 8] = 0  # changes the top frontier only
    assert [f.id for f in tracker.update(known)] == [2, 1]
    known[2, 0] = 1  # changes the bottom one
    assert [f.id for f in tracker.update(known)] == [2, 3]


def test_tracker_compares_with_the_previous_update_only():
    a = parse("???\n...\n###")
    b = np.zeros_like(a)
    tracker = subgoals.FrontierTracker()
    assert [f.id for f in tracker.update(a)] == [0]
    assert tracker.update(b) == []
    assert [f.id for f in tracker.update(a)] == [1]


def test_tracker_on_an_office_exploration_is_consistent_and_deterministic():
    world, known = revealed_office(1004)
    laser = Laser(num_beams=256, range_cells=10.0)
    rng = np.random.default_rng(0)
    maps = [known]
    for _ in range(6):
        free = np.argwhere(maps[-1] == 0)
        cell = tuple(free[rng.integers(len(free))])
        maps.append(laser.scan(world.occupancy, maps[-1], [cell]))
    maps.append(maps[-1].copy())  # an unchanged map keeps every id
    runs = []
    for _ in range(2):
        tracker = subgoals.FrontierTracker()
        previous: dict[bytes, int] = {}
        ids_per_step = []
        for known in maps:
            next_id = tracker.next_id
            frontiers = tracker.update(known)
            plain = subgoals.extract_frontiers(known)
            assert [f.point for f in frontiers] == [f.point for f in plain]
            new_ids = []
            for f in frontiers:
                key = f.cells.tobytes()
                if key in previous:
                    assert f.id == previous[key]
                else:
                    new_ids.append(f.id)
            assert new_ids == list(range(next_id, next_id + len(new_ids)))
            previous = {f.cells.tobytes(): f.id for f in frontiers}
            ids_per_step.append([f.id for f in frontiers])
        assert ids_per_step[-1] == ids_per_step[-2]
        runs.append(ids_per_step)
    assert runs[0] == runs[1]
    assert any(len(set(a) & set(b)) for a, b in zip(runs[0], runs[0][1:], strict=False))


def test_frontiers_are_frozen_and_read_only():
    (frontier,) = subgoals.extract_frontiers(parse("???\n...\n###"))
    with pytest.raises(AttributeError):
        frontier.id = 3  # type: ignore[misc]
    with pytest.raises(ValueError):
        frontier.cells[0, 0] = 5


# Bad input --------------------------------------------------------------------------


def test_bad_input_gives_clear_errors():
    known = parse("???\n...\n###")
    frontiers = subgoals.extract_frontiers(known)
    with pytest.raises(TypeError, match="known must be an int8"):
        subgoals.extract_frontiers(known.astype(np.float64))
    with pytest.raises(ValueError, match="known must be 2-D"):
        subgoals.frontier_mask(known[None])
    bad = known.copy()
    bad[1, 2] = 3
    with pytest.raises(ValueError, match=r"known: cell \(1, 2\) holds 3"):
        subgoals.extract_frontiers(bad)
    with pytest.raises(ValueError, match="known: cell"):
        subgoals.subgoal_distances(bad, [(0, 0)], [], (0, 0))
    with pytest.raises(TypeError, match="known must be an int8"):
        subgoals.FrontierTracker().update(known.tolist())
    with pytest.raises(IndexError, match="robot_cells"):
        subgoals.subgoal_distances(known, [(3, 0)], frontiers, (0, 0))
    with pytest.raises(IndexError, match="robot_cells"):
        subgoals.subgoal_distances(known, [(-1, 0)], frontiers, (0, 0))
    with pytest.raises(TypeError, match="robot_cells must hold integer"):
        subgoals.subgoal_distances(known, [(0.5, 0)], frontiers, (0, 0))
    with pytest.raises(ValueError, match="robot_cells must be a list"):
        subgoals.subgoal_distances(known, [(0, 0, 0)], frontiers, (0, 0))
    with pytest.raises(IndexError, match="goal_cell"):
        subgoals.subgoal_distances(known, [(0, 0)], frontiers, (0, 3))
    with pytest.raises(IndexError, match="goal_cell"):
        subgoals.subgoal_distances(known, [(0, 0)], frontiers, (-2, 0))
    with pytest.raises(ValueError, match="goal_cell must be one"):
        subgoals.subgoal_distances(known, [(0, 0)], frontiers, (0, 0, 1))
    with pytest.raises(TypeError, match="goal_cell must hold integers"):
        subgoals.subgoal_distances(known, [(0, 0)], frontiers, (0.0, 1))
    with pytest.raises(TypeError, match=r"frontiers\[0\] must be a Frontier"):
        subgoals.subgoal_distances(known, [(0, 0)], [(0, 0)], (0, 0))
    big = subgoals.extract_frontiers(np.pad(known, ((0, 5), (0, 5)), constant_values=-1))
    with pytest.raises(IndexError, match="frontier"):
        subgoals.subgoal_distances(known, [(0, 0)], big, (0, 0))


# The reference planners' frontiers: from the inflated map, grouped --------------------


def reference_inflated_frontiers(known: np.ndarray, radius: float):
    """``extract_frontiers(known, radius)`` by its definition, cell by cell.

    Every cell within ``radius`` (Euclidean, between centres) of a known obstacle becomes
    one; the frontier cells of that map are grouped by the 8-connected components of the
    cells within ``radius`` of a frontier cell.
    """
    rows, cols = known.shape
    obstacles = np.argwhere(known == 1)
    inflated = known.copy()
    for r in range(rows):
        for c in range(cols):
            if len(obstacles) and (((obstacles - (r, c)) ** 2).sum(axis=1) <= radius**2).any():
                inflated[r, c] = 1
    mask = reference_mask(inflated)
    cells = np.argwhere(mask)
    near = np.zeros_like(mask)
    for r in range(rows):
        for c in range(cols):
            near[r, c] = len(cells) > 0 and (((cells - (r, c)) ** 2).sum(axis=1) <= radius**2).any()
    labels, _ = scipy.ndimage.label(near, structure=np.ones((3, 3)))
    groups: dict[int, list] = {}
    for cell in cells:  # raster order
        groups.setdefault(int(labels[tuple(cell)]), []).append(cell)
    out = []
    for members in groups.values():  # dicts keep the order of first cells
        members = np.array(members)
        centroid = members.mean(axis=0)
        point = tuple(int(v) for v in members[np.argmin(((members - centroid) ** 2).sum(axis=1))])
        out.append((members, centroid, point))
    return out


def check_inflated(known: np.ndarray, radius: float) -> list[subgoals.Frontier]:
    frontiers = subgoals.extract_frontiers(known, radius)
    expected = reference_inflated_frontiers(known, radius)
    assert len(frontiers) == len(expected)
    for k, (f, (cells, centroid, point)) in enumerate(zip(frontiers, expected, strict=True)):
        assert f.id == k
        assert f.cells.dtype == np.int64 and not f.cells.flags.writeable
        np.testing.assert_array_equal(f.cells, cells)
        assert f.centroid == pytest.approx(tuple(centroid), abs=1e-12)
        assert f.point == point
    return frontiers


def test_inflated_frontiers_close_the_laser_gaps_in_a_wall():
    # A corridor whose bottom wall the laser saw with gaps of 1, 2 and 3 cells (as at a
    # grazing angle), open to the right.
    known = parse(
        """
        ##################??
        #.................??
        #.................??
        #.................??
        #.................??
        ###?###??###???###??
        """
    )
    plain = subgoals.extract_frontiers(known)
    assert [len(f.cells) for f in plain] == [6, 1, 2, 3]
    frontiers = check_inflated(known, 1.0)
    # The 1- and 2-cell gaps are gone; the 3-cell gap keeps its middle cell (as in the
    # reference: the free cell above it is more than one cell from the wall); the open
    # end loses its cells in the walls' rows.
    assert [f.cells.tolist() for f in frontiers] == [[[r, 18] for r in range(1, 5)], [[5, 13]]]


def test_inflated_frontiers_group_fragments_a_cell_apart():
    # An opening seen past one known free cell: two frontiers, one with grouping.
    known = parse(
        """
        ????.????
        .........
        """
    )
    plain = subgoals.extract_frontiers(known)
    assert [len(f.cells) for f in plain] == [4, 4]
    frontiers = check_inflated(known, 1.0)
    assert [len(f.cells) for f in frontiers] == [8]
    assert frontiers[0].point == (0, 3)  # nearest the centroid (0, 4), first in raster order


@pytest.mark.parametrize("radius", [0.5, 1.0, 1.5, 2.0])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_inflated_frontiers_on_random_maps_against_the_slow_reference(seed, radius):
    rng = np.random.default_rng(seed)
    known = rng.choice(np.array([-1, 0, 1], dtype=np.int8), size=(17, 23), p=[0.4, 0.45, 0.15])
    check_inflated(known, radius)


@pytest.mark.parametrize("seed", [1000, 1001])
def test_inflated_frontiers_of_partially_revealed_offices(seed):
    _, known = revealed_office(seed, extra_scans=3)
    frontiers = check_inflated(known, 1.0)
    plain = subgoals.extract_frontiers(known)
    assert 0 < len(frontiers) <= len(plain)
    # Every inflated frontier cell is a frontier cell of the plain map.
    mask = subgoals.frontier_mask(known)
    assert all(mask[tuple(c)] for f in frontiers for c in f.cells)


def test_radius_zero_is_the_plain_frontiers_and_the_tracker_uses_its_radius():
    _, known = revealed_office(1002, extra_scans=2)
    plain = subgoals.extract_frontiers(known)
    zero = subgoals.extract_frontiers(known, 0.0)
    assert [f.cells.tolist() for f in zero] == [f.cells.tolist() for f in plain]
    tracker = subgoals.FrontierTracker(1.0)
    tracked = tracker.update(known)
    expected = subgoals.extract_frontiers(known, 1.0)
    assert [f.cells.tolist() for f in tracked] == [f.cells.tolist() for f in expected]
    assert [f.id for f in tracker.update(known)] == [f.id for f in tracked]


@pytest.mark.parametrize("radius", [-1.0, math.inf, math.nan, "1", True, None])
def test_bad_inflation_radius_is_refused(radius):
    known = parse("?..\n...")
    error = ValueError if isinstance(radius, float) else TypeError
    with pytest.raises(error, match="inflation_radius"):
        subgoals.extract_frontiers(known, radius)
    with pytest.raises(error, match="inflation_radius"):
        subgoals.FrontierTracker(radius)


def test_group_radius_zero_is_the_plain_frontiers_of_the_inflated_map():
    _, known = revealed_office(1001, extra_scans=3)
    inflated = known.copy()
    inflated[grid.inflate(known == 1, 1.0)] = 1
    expected = subgoals.extract_frontiers(inflated)
    got = subgoals.extract_frontiers(known, 1.0, group_radius=0.0)
    assert [f.cells.tolist() for f in got] == [f.cells.tolist() for f in expected]
    assert [f.point for f in got] == [f.point for f in expected]
    # Grouping only ever joins them.
    grouped = subgoals.extract_frontiers(known, 1.0)
    assert len(grouped) <= len(got)
    assert sorted(map(tuple, np.concatenate([f.cells for f in grouped]))) == sorted(
        map(tuple, np.concatenate([f.cells for f in got]))
    )
    tracker = subgoals.FrontierTracker(1.0, group_radius=0.0)
    assert [f.cells.tolist() for f in tracker.update(known)] == [f.cells.tolist() for f in got]
    with pytest.raises(ValueError, match="group_radius"):
        subgoals.extract_frontiers(known, 1.0, group_radius=-1.0)
