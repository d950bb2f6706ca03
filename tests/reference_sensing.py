"""Slow, obviously-correct pure-Python references for the sensors and the motion model.

Written independently of the Rust code: a ray's cells come from enumerating every grid
line it crosses (each crossing distance computed from the line's coordinate), sorting
the crossings and walking them; the laser, the camera and the motion rule are then
plain loops over those cells. Conventions as in ``mrlsp_env.sensing``: the centre of
cell ``(r, c)`` is ``(r, c)``, a cell covers ``[r - 0.5, r + 0.5)``, a bearing ``theta``
moves ``(sin theta, cos theta)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

CORNER_EPS = 1e-9
SHADE_FAR = 0.3
SHADE_LENGTH_M = 25.0


@dataclass(frozen=True)
class Step:
    """A cell on a ray: where it is, where the ray enters it, and whether via a corner."""

    row: int
    col: int
    entry: float
    corner: bool
    sides: tuple[tuple[int, int], tuple[int, int]] | None


def cell_of(row: float, col: float) -> tuple[int, int]:
    return math.floor(row + 0.5), math.floor(col + 0.5)


def _crossings(origin: float, direction: float, max_dist: float) -> list[float]:
    """Distances along the ray at which it crosses the lines ``k + 0.5`` of one axis."""
    if direction == 0.0:
        return []
    cell = math.floor(origin + 0.5)
    out = []
    k = 0
    while True:
        line = cell + 0.5 + k if direction > 0 else cell - 0.5 - k
        t = (line - origin) / direction
        if t > max_dist:
            return out
        out.append(t)
        k += 1


def ray_cells(
    start: tuple[float, float], direction: tuple[float, float], max_dist: float
) -> list[Step]:
    """Every cell the ray from ``start`` along unit ``direction`` enters within ``max_dist``."""
    r0, c0 = start
    dr, dc = direction
    events = [(t, "row") for t in _crossings(r0, dr, max_dist)]
    events += [(t, "col") for t in _crossings(c0, dc, max_dist)]
    events.sort()
    row, col = cell_of(r0, c0)
    steps = [Step(row, col, 0.0, False, None)]
    step_r = 1 if dr > 0 else -1
    step_c = 1 if dc > 0 else -1
    i = 0
    while i < len(events):
        t, axis = events[i]
        # A row line and a column line crossed at (almost) the same point: a corner.
        if i + 1 < len(events) and events[i + 1][1] != axis and events[i + 1][0] - t <= CORNER_EPS:
            sides = ((row + step_r, col), (row, col + step_c))
            row, col = row + step_r, col + step_c
            steps.append(Step(row, col, t, True, sides))
            i += 2
            continue
        if axis == "row":
            row += step_r
        else:
            col += step_c
        steps.append(Step(row, col, t, False, None))
        i += 1
    return steps


def segment_steps(start: tuple[float, float], end: tuple[float, float]) -> list[Step]:
    """The cells of the segment from ``start`` to ``end``."""
    dr, dc = end[0] - start[0], end[1] - start[1]
    length = math.hypot(dr, dc)
    direction = (dr / length, dc / length) if length > 0 else (0.0, 0.0)
    return ray_cells(start, direction, length)


def inside(shape: tuple[int, int], row: int, col: int) -> bool:
    return 0 <= row < shape[0] and 0 <= col < shape[1]


# ---------------------------------------------------------------------------------
# Laser.


def laser_observe(
    occupancy: np.ndarray, cell: tuple[int, int], num_beams: int, range_cells: float
) -> np.ndarray:
    """What a sensor at the centre of ``cell`` observes, beam by beam."""
    seen = np.full(occupancy.shape, -1, dtype=np.int8)
    for k in range(num_beams):
        bearing = 2.0 * math.pi * k / num_beams
        start = (float(cell[0]), float(cell[1]))
        for step in ray_cells(start, (math.sin(bearing), math.cos(bearing)), range_cells):
            if not inside(occupancy.shape, step.row, step.col):
                break
            if step.corner and all(occupancy[s] == 1 for s in step.sides):
                for s in step.sides:
                    seen[s] = 1
                break
            seen[step.row, step.col] = max(seen[step.row, step.col], occupancy[step.row, step.col])
            if occupancy[step.row, step.col] == 1:
                break
    return seen


# ---------------------------------------------------------------------------------
# Camera.


def column_hit(
    semantic: np.ndarray,
    solid: set[int],
    position: tuple[float, float],
    bearing: float,
) -> tuple[float, int, int | None]:
    """``(entry distance [cells], hit class, class of the last free cell or None)``."""
    direction = (math.sin(bearing), math.cos(bearing))
    last_free = None
    limit = 2.0 * (semantic.shape[0] + semantic.shape[1]) + 4.0
    for step in ray_cells(position, direction, limit):
        if not inside(semantic.shape, step.row, step.col):
            return step.entry, 0, last_free
        if step.corner and all(int(semantic[s]) in solid for s in step.sides):
            return step.entry, int(semantic[step.sides[0]]), last_free
        cls = int(semantic[step.row, step.col])
        if cls in solid:
            return step.entry, cls, last_free
        last_free = cls
    raise AssertionError("ray never left the grid")


def shade(distance_m: float) -> float:
    return SHADE_FAR + (1.0 - SHADE_FAR) * math.exp(-distance_m / SHADE_LENGTH_M)


def shaded(rgb, factor: float) -> tuple[int, int, int]:
    return tuple(min(255, math.floor(c * factor + 0.5)) for c in rgb)


def panorama(
    semantic: np.ndarray,
    position: tuple[float, float],
    *,
    height: int,
    width: int,
    vertical_fov_deg: float,
    camera_height_m: float,
    wall_height_m: float,
    resolution_m: float,
    solid: set[int],
    facing: set[int],
    approach: dict[int, int],
    wall_rgb: dict[int, tuple[int, int, int]],
    floor_rgb: dict[int, tuple[int, int, int]],
    ceiling_rgb: tuple[int, int, int],
) -> np.ndarray:
    """The panorama, pixel by pixel, straight from the definitions."""
    image = np.zeros((height, width, 3), dtype=np.uint8)
    fov = math.radians(vertical_fov_deg)
    for j in range(width):
        bearing = 2.0 * math.pi * (j + 0.5) / width
        entry, hit, last_free = column_hit(semantic, solid, position, bearing)
        wall_class = hit
        if hit in facing and last_free is not None and last_free in approach:
            wall_class = approach[last_free]
        dist_m = entry * resolution_m
        for i in range(height):
            phi = fov / 2.0 - (i + 0.5) * fov / height
            if dist_m == 0.0 or (
                -math.atan(camera_height_m / dist_m)
                <= phi
                <= math.atan((wall_height_m - camera_height_m) / dist_m)
            ):
                image[i, j] = shaded(wall_rgb.get(wall_class, (0, 0, 0)), shade(dist_m))
            elif phi > 0:
                image[i, j] = ceiling_rgb
            else:
                floor_m = camera_height_m / math.tan(-phi)
                d = floor_m / resolution_m
                r, c = cell_of(
                    position[0] + d * math.sin(bearing), position[1] + d * math.cos(bearing)
                )
                cls = int(semantic[r, c])
                image[i, j] = shaded(floor_rgb.get(cls, (0, 0, 0)), shade(floor_m))
    return image


# ---------------------------------------------------------------------------------
# Motion.


def segment_free(grid: np.ndarray, start: tuple[float, float], end: tuple[float, float]) -> bool:
    """Motion rule: every cell inside and free, and both sides of every corner free."""

    def free(cell: tuple[int, int]) -> bool:
        return inside(grid.shape, *cell) and grid[cell] == 0

    for step in segment_steps(start, end):
        if not free((step.row, step.col)):
            return False
        if step.corner and not all(free(s) for s in step.sides):
            return False
    return True


def move(
    grid: np.ndarray,
    positions: np.ndarray,
    actions: np.ndarray,
    step_cells: float,
    num_headings: int,
) -> tuple[np.ndarray, np.ndarray]:
    new = np.array(positions, dtype=np.float64, copy=True)
    travelled = np.zeros(len(positions))
    for i, (p, a) in enumerate(zip(positions, actions, strict=True)):
        if a == num_headings:
            continue
        heading = 2.0 * math.pi * a / num_headings
        end = (p[0] + step_cells * math.sin(heading), p[1] + step_cells * math.cos(heading))
        if segment_free(grid, (float(p[0]), float(p[1])), end):
            new[i] = end
            travelled[i] = step_cells
    return new, travelled
