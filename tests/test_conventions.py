"""One place that checks the conventions: [row, col] grids, x = col * res, y = row * res."""

from __future__ import annotations

import numpy as np
import pytest

from mrlsp_env.maps import maze
from mrlsp_env.maps.world import FREE, OCCUPIED, Pose, Semantic, World
from mrlsp_env.render import SEMANTIC_RGB, world_image


def hand_made_world() -> World:
    """A 4 x 6 hallway with one wall cell at row 1, col 3 (an asymmetric spot)."""
    semantic = np.full((4, 6), Semantic.HALLWAY, dtype=np.uint8)
    semantic[1, 3] = Semantic.HALLWAY_WALL
    occupancy = np.where(semantic == Semantic.HALLWAY_WALL, OCCUPIED, FREE)
    res = 0.5
    return World(
        kind="hand",
        seed=0,
        occupancy=occupancy,
        semantic=semantic,
        resolution_m=res,
        start=Pose(0.0, 0.0),
        goal=Pose(5 * res, 3 * res),
        generator_start=Pose(0.0, 0.0),
        params=None,
    )


def test_known_wall_agrees_in_grid_metres_and_picture():
    world = hand_made_world()
    row, col = 1, 3
    assert world.occupancy[row, col] == OCCUPIED
    x, y = world.to_metres(row, col)
    assert (x, y) == (3 * 0.5, 1 * 0.5)  # x follows the column, y the row
    assert world.cell_of(Pose(x, y)) == (row, col)
    assert world.goal_cell == (3, 5)
    scale = 4
    image = world_image(world, scale=scale, marker_radius_px=1)
    assert image.shape == (4 * scale, 6 * scale, 3)
    wall_px = image[row * scale : (row + 1) * scale, col * scale : (col + 1) * scale]
    assert (wall_px == SEMANTIC_RGB[Semantic.HALLWAY_WALL]).all()
    # The transposed spot (row 3, col 1) is hallway, so a swapped axis would show.
    assert (image[3 * scale + 1, 1 * scale + 1] == SEMANTIC_RGB[Semantic.HALLWAY]).all()


def test_known_maze_wall_in_grid_metres_and_picture():
    # Reference layout: 2 border cells, then 8 wall cells, then lattice cell (0, 0).
    world = maze.generate(1000)
    scale = 2
    image = world_image(world, scale=scale, marker_radius_px=1)
    for row, col in [(5, 17), (17, 5)]:
        assert world.semantic[row, col] == Semantic.MAZE_WALL
        x, y = world.to_metres(row, col)
        assert (x, y) == pytest.approx((col * 0.3, row * 0.3))
        assert world.cell_of(Pose(x, y)) == (row, col)
        assert (image[row * scale, col * scale] == SEMANTIC_RGB[Semantic.MAZE_WALL]).all()
    assert world.occupancy[17, 17] == FREE  # inside lattice cell (0, 0)


def test_pose_and_cell_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(100):
        row, col = (int(v) for v in rng.integers(0, 500, size=2))
        res = float(rng.choice([0.3, 0.5, 0.05]))
        assert Pose.from_cell(row, col, res).cell(res) == (row, col)


def test_world_is_frozen():
    world = hand_made_world()
    with pytest.raises(ValueError):
        world.occupancy[0, 0] = 1
    with pytest.raises(AttributeError):
        world.seed = 3  # type: ignore[misc]


def test_world_rejects_inconsistent_fields():
    good = hand_made_world()
    with pytest.raises(ValueError, match="start"):
        World(**{**good.__dict__, "start": Pose(1.5, 0.5)})  # the wall cell
    with pytest.raises(ValueError, match="resolution_m"):
        World(**{**good.__dict__, "resolution_m": float("nan")})
    with pytest.raises(ValueError, match="semantic shape"):
        World(**{**good.__dict__, "semantic": good.semantic[:2]})
