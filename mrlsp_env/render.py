"""Top-down pictures of worlds.

The picture is the grid itself, scaled: image row ``r`` shows grid row ``r`` (row 0 on
top) and image column ``c`` grid column ``c``, so world ``+x`` points right and ``+y``
points down the image. With ``scale`` pixels per cell, cell ``(row, col)`` covers
pixels ``[row * scale:(row + 1) * scale, col * scale:(col + 1) * scale]``.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from mrlsp_env.checks import check_int
from mrlsp_env.io import atomic_write_bytes
from mrlsp_env.maps.world import Semantic, World

#: RGB colour of each semantic class. Hallways are grey and rooms tan (as the paper's
#: renders), tables brown, the maze's guide path green.
SEMANTIC_RGB: dict[Semantic, tuple[int, int, int]] = {
    Semantic.OUTSIDE: (40, 40, 46),
    Semantic.HALLWAY: (205, 205, 205),
    Semantic.ROOM: (238, 222, 190),
    Semantic.DOOR: (150, 110, 200),
    Semantic.CLUTTER: (120, 72, 35),
    Semantic.HALLWAY_WALL: (105, 105, 110),
    Semantic.ROOM_WALL: (176, 138, 88),
    Semantic.MAZE_FLOOR: (225, 225, 225),
    Semantic.MAZE_PATH: (60, 180, 75),
    Semantic.MAZE_WALL: (70, 70, 90),
}

START_RGB = (30, 90, 230)
GENERATOR_START_RGB = (120, 170, 255)
GOAL_RGB = (220, 30, 30)

_LUT = np.zeros((256, 3), dtype=np.uint8)
for _cls, _rgb in SEMANTIC_RGB.items():
    _LUT[int(_cls)] = _rgb


def world_image(world: World, scale: int = 2, marker_radius_px: int | None = None) -> np.ndarray:
    """Return a top-down RGB picture of ``world``.

    Args:
        world: The world to draw.
        scale: Pixels per cell (a positive integer).
        marker_radius_px: Radius of the start and goal discs; by default about two
            metres, and at least three pixels.

    Returns:
        ``uint8[rows * scale, cols * scale, 3]`` RGB: semantic colours, the generator's
        start (light blue ring), the start (blue disc) and the goal (red disc).
    """
    check_int("scale", scale, 1, unit="pixels per cell")
    image = _LUT[world.semantic]
    image = np.ascontiguousarray(np.repeat(np.repeat(image, scale, axis=0), scale, axis=1))
    if marker_radius_px is None:
        marker_radius_px = max(3, int(round(2.0 / world.resolution_m * scale)))

    def centre(cell: tuple[int, int]) -> tuple[int, int]:
        row, col = cell
        return col * scale + scale // 2, row * scale + scale // 2  # OpenCV wants (x, y)

    if world.generator_start != world.start:
        cv2.circle(
            image,
            centre(world.cell_of(world.generator_start)),
            marker_radius_px,
            GENERATOR_START_RGB,
            thickness=max(1, marker_radius_px // 3),
        )
    cv2.circle(image, centre(world.start_cell), marker_radius_px, START_RGB, thickness=-1)
    cv2.circle(image, centre(world.goal_cell), marker_radius_px, GOAL_RGB, thickness=-1)
    return image


def save_png(image: np.ndarray, path: str | os.PathLike[str]) -> Path:
    """Write an RGB ``uint8[h, w, 3]`` image to ``path`` as PNG, atomically."""
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"image must be uint8[h, w, 3] RGB, got {image.dtype}{list(image.shape)}")
    ok, encoded = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    if not ok:
        raise RuntimeError(f"OpenCV could not encode a PNG for {path}")
    return atomic_write_bytes(path, encoded.tobytes())
