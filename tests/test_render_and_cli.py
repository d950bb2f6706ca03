"""World pictures and the ``mrlsp-worlds`` command."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from mrlsp_env import seeds as seeds_module
from mrlsp_env.maps import __main__ as cli
from mrlsp_env.maps import generate, small_config
from mrlsp_env.maps.world import Semantic
from mrlsp_env.render import GOAL_RGB, SEMANTIC_RGB, START_RGB, save_png, world_image


@pytest.mark.parametrize("kind", ["office", "maze"])
def test_picture_shows_semantics_start_and_goal(kind):
    world = generate(kind, 1000, small_config(kind))
    scale = 3
    image = world_image(world, scale=scale)
    assert image.dtype == np.uint8 and image.shape == (*np.multiply(world.shape, scale), 3)
    for cell, colour in [(world.start_cell, START_RGB), (world.goal_cell, GOAL_RGB)]:
        r, c = cell
        assert tuple(image[r * scale + 1, c * scale + 1]) == colour
    # Away from the markers every pixel shows its cell's semantic colour.
    markers = np.array([world.start_cell, world.goal_cell, world.cell_of(world.generator_start)])
    rows, cols = np.indices(world.shape)
    near = np.zeros(world.shape, bool)
    reach = max(3, int(round(2.0 / world.resolution_m))) + 1
    for r, c in markers:
        near |= np.hypot(rows - r, cols - c) <= reach
    expected = np.array([SEMANTIC_RGB[Semantic(v)] for v in range(len(Semantic))], np.uint8)
    cells = image[scale // 2 :: scale, scale // 2 :: scale]
    np.testing.assert_array_equal(cells[~near], expected[world.semantic][~near])
    if kind == "maze":
        assert (np.all(image == SEMANTIC_RGB[Semantic.MAZE_PATH], axis=2)).any()


def test_png_round_trip(tmp_path):
    image = world_image(generate("maze", 3, small_config("maze")))
    path = save_png(image, tmp_path / "sub" / "maze.png")
    back = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
    np.testing.assert_array_equal(back, image)
    assert [p.name for p in path.parent.iterdir()] == ["maze.png"]  # no temporary left


def test_bad_picture_arguments():
    world = generate("maze", 3, small_config("maze"))
    with pytest.raises(ValueError, match="scale"):
        world_image(world, scale=0)
    with pytest.raises(ValueError, match="image"):
        save_png(np.zeros((4, 4), np.uint8), "x.png")


def test_parse_seeds():
    assert seeds_module.parse_seeds("2000-2002,7") == [2000, 2001, 2002, 7]
    for bad in ["", "a", "5-3", "-1"]:
        with pytest.raises(ValueError, match="seeds"):
            seeds_module.parse_seeds(bad)


def test_cli_writes_pictures_and_index(tmp_path):
    assert cli.main(["--small", "--seeds", "1000-1001", "--out", str(tmp_path)]) == 0
    index = json.loads((tmp_path / "index.json").read_text())
    names = sorted(w["picture"] for w in index["worlds"])
    assert names == ["maze_1000.png", "maze_1001.png", "office_1000.png", "office_1001.png"]
    for entry in index["worlds"]:
        assert (tmp_path / entry["picture"]).stat().st_size > 0
        assert entry["start_to_goal_m"] > 0
