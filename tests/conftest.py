"""Fixtures shared by several test files."""

import pytest

from mrlsp_env.maps import maze, office


@pytest.fixture(scope="module")
def small_worlds():
    """Two small offices and two small mazes (seeds 0 and 1)."""
    return [office.generate(s, office.OfficeConfig.small()) for s in (0, 1)] + [
        maze.generate(s, maze.MazeConfig.small()) for s in (0, 1)
    ]
