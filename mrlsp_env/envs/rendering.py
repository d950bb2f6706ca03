"""The env's ``render_mode="rgb_array"`` frame: the team's view of the world, from above.

A frame has a status line on top, the map below it on the left and, with the camera on,
each robot's panorama in a column on the right, framed in the robot's colour:

* the true map in its semantic colours (:data:`mrlsp_env.render.SEMANTIC_RGB`), dimmed
  where the team has not seen it yet (:attr:`SimState.known` is unknown);
* the frontier cells (unknown cells with a known-free 8-neighbour) in
  :data:`FRONTIER_RGB`;
* the goal as a :data:`~mrlsp_env.render.GOAL_RGB` disc, each robot as a disc of its
  colour (:data:`ROBOT_RGB`, robot 0 on top) with a tick towards its heading and its
  trail as a polyline.

The frame size depends only on the map shape, the team size and the panorama shape, so
every frame of an episode, and of every episode of one env config, has the same size
(as videos need). The map keeps the picture convention of :mod:`mrlsp_env.render`:
row 0 on top, world ``+x`` to the right and ``+y`` down; :meth:`FrameLayout.pixel`
maps a position ``(row, col)`` [cells] to its pixel.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np

from mrlsp_env.maps.world import UNKNOWN, World
from mrlsp_env.render import GOAL_RGB, SEMANTIC_RGB
from mrlsp_env.subgoals import frontier_mask

if TYPE_CHECKING:
    from mrlsp_env.envs.model import SimState

#: Width of every frame [px].
FRAME_WIDTH_PX = 960
#: Height of the status line above the map [px].
HEADER_HEIGHT_PX = 24
#: Tallest the map (and the panorama column) may be drawn [px].
BODY_MAX_HEIGHT_PX = 720
#: Width of the panorama column, when the camera is on [px].
PANORAMA_COLUMN_WIDTH_PX = 448
#: Border drawn around each panorama in its robot's colour [px].
PANORAMA_BORDER_PX = 3
#: Gap around panels [px].
PAD_PX = 6

BACKGROUND_RGB = (24, 24, 28)
HEADER_TEXT_RGB = (235, 235, 235)
FRONTIER_RGB = (255, 230, 0)
#: Fraction of the true colour that unknown cells keep.
UNKNOWN_BRIGHTNESS = 0.35
#: Colour of each robot, by index (the palette repeats after eight robots).
ROBOT_RGB: tuple[tuple[int, int, int], ...] = (
    (0, 90, 255),
    (255, 0, 200),
    (0, 200, 200),
    (255, 120, 0),
    (140, 0, 255),
    (0, 140, 60),
    (255, 80, 120),
    (0, 0, 140),
)
_OUTLINE_RGB = (0, 0, 0)
_SHIFT = 4  # OpenCV fixed-point bits: sub-pixel positions for discs and polylines
_ONE = 1 << _SHIFT

# One colour table for every (semantic class, unknown, frontier) combination, so a frame's
# map is a single table look-up of the uint8 index semantic | unknown << 4 | frontier << 5.
_UNKNOWN_BIT, _FRONTIER_BIT = 4, 5
if max(int(c) for c in SEMANTIC_RGB) >= 1 << _UNKNOWN_BIT:
    raise ImportError("the frame colour table packs semantic classes into 4 bits")
_LUT = np.zeros((256, 3), dtype=np.uint8)
for _cls, _rgb in SEMANTIC_RGB.items():
    _LUT[int(_cls)] = _rgb
    _LUT[int(_cls) | 1 << _UNKNOWN_BIT] = np.round(np.array(_rgb) * UNKNOWN_BRIGHTNESS)
_LUT[1 << _FRONTIER_BIT :] = FRONTIER_RGB


def robot_rgb(index: int) -> tuple[int, int, int]:
    """Return the drawing colour of robot ``index``."""
    return ROBOT_RGB[index % len(ROBOT_RGB)]


def dimmed_rgb(rgb: tuple[int, int, int]) -> tuple[int, int, int]:
    """Return the colour that a cell of colour ``rgb`` has while it is unknown."""
    r, g, b = np.round(np.array(rgb) * UNKNOWN_BRIGHTNESS).astype(np.uint8).tolist()
    return r, g, b


@dataclass(frozen=True)
class FrameLayout:
    """Where each part of a frame goes; a pure function of the sizes, see :func:`frame_layout`.

    Attributes:
        height: Frame height [px] (even, for video codecs).
        width: Frame width [px].
        map_origin: ``(x, y)`` pixel of the map's top-left corner.
        map_size: ``(width, height)`` of the drawn map [px].
        cell_px: ``(x, y)`` pixels per cell along the columns and the rows.
        panorama_boxes: ``(x, y, width, height)`` of each robot's panorama, inside its
            border (empty when the camera is off).
    """

    height: int
    width: int
    map_origin: tuple[int, int]
    map_size: tuple[int, int]
    cell_px: tuple[float, float]
    panorama_boxes: tuple[tuple[int, int, int, int], ...]

    def pixel(self, row: float, col: float) -> tuple[float, float]:
        """Return the ``(x, y)`` frame pixel at the map position ``(row, col)`` [cells].

        Cell ``(r, c)`` covers the pixels from ``r * cell_px`` to ``(r + 1) * cell_px``
        below and right of the map origin, so its centre is at ``(c + 0.5, r + 0.5)``
        cell sizes.
        """
        return (
            self.map_origin[0] + (col + 0.5) * self.cell_px[0],
            self.map_origin[1] + (row + 0.5) * self.cell_px[1],
        )


@functools.lru_cache(maxsize=64)
def frame_layout(
    map_shape: tuple[int, int],
    num_robots: int,
    panorama_shape: tuple[int, int] | None,
) -> FrameLayout:
    """Return the layout of a frame.

    Args:
        map_shape: ``(rows, cols)`` of the world.
        num_robots: Team size.
        panorama_shape: ``(height, width)`` of one panorama [px], or ``None`` when the
            camera is off.
    """
    rows, cols = map_shape
    side = PANORAMA_COLUMN_WIDTH_PX if panorama_shape is not None else 0
    box_w = FRAME_WIDTH_PX - side - 2 * PAD_PX
    box_h = BODY_MAX_HEIGHT_PX - 2 * PAD_PX
    scale = min(box_w / cols, box_h / rows)
    map_w = max(1, min(box_w, round(cols * scale)))
    map_h = max(1, min(box_h, round(rows * scale)))
    map_x = PAD_PX + (box_w - map_w) // 2
    map_y = HEADER_HEIGHT_PX + PAD_PX
    body_h = map_h + 2 * PAD_PX

    boxes: list[tuple[int, int, int, int]] = []
    if panorama_shape is not None:
        pano_h, pano_w = panorama_shape
        frame_b = PANORAMA_BORDER_PX
        tile_w = side - PAD_PX - 2 * frame_b
        tile_h = max(1, round(tile_w * pano_h / pano_w))
        slot = BODY_MAX_HEIGHT_PX - PAD_PX
        if num_robots * (tile_h + 2 * frame_b + PAD_PX) > slot:  # shrink to fit the column
            tile_h = max(1, slot // num_robots - 2 * frame_b - PAD_PX)
            tile_w = max(1, round(tile_h * pano_w / pano_h))
        x = FRAME_WIDTH_PX - side + frame_b
        for i in range(num_robots):
            y = HEADER_HEIGHT_PX + PAD_PX + frame_b + i * (tile_h + 2 * frame_b + PAD_PX)
            boxes.append((x, y, tile_w, tile_h))
        body_h = max(body_h, num_robots * (tile_h + 2 * frame_b + PAD_PX) + PAD_PX)
    height = HEADER_HEIGHT_PX + body_h
    height += height % 2
    return FrameLayout(
        height=height,
        width=FRAME_WIDTH_PX,
        map_origin=(map_x, map_y),
        map_size=(map_w, map_h),
        cell_px=(map_w / cols, map_h / rows),
        panorama_boxes=tuple(boxes),
    )


@functools.lru_cache(maxsize=16)
def _background(height: int, width: int) -> np.ndarray:
    frame = np.empty((height, width, 3), dtype=np.uint8)
    frame[:] = BACKGROUND_RGB
    frame.flags.writeable = False
    return frame


def _fixed(points: np.ndarray) -> np.ndarray:
    return np.round(points * _ONE).astype(np.int32)


def _status_line(world: World, state: SimState) -> str:
    res = world.resolution_m
    known = 100.0 * float(np.mean(state.known != UNKNOWN))
    text = f"{world.kind} {world.seed}  step {state.steps}  known {known:.0f}%"
    travelled = "/".join(f"{d * res:.0f}" for d in state.travelled_cells)
    text += f"  travelled {travelled} m"
    if state.reached_goal:
        text += (
            f"  robot_{state.first_arrival} reached the goal: cost {state.cost_cells * res:.1f} m"
        )
    elif state.failed:
        text += "  failed: distance limit"
    return text


def render_frame(
    world: World,
    state: SimState,
    trails: Sequence[Sequence[tuple[float, float]]],
    panoramas: np.ndarray | None,
) -> np.ndarray:
    """Draw one frame of an episode.

    Args:
        world: The true world.
        state: The team's state.
        trails: Each robot's positions so far, a list of ``(row, col)`` [cells].
        panoramas: ``uint8[n, H, W, 3]`` each robot's panorama, or ``None`` when the
            camera is off.

    Returns:
        ``uint8[height, width, 3]`` RGB; the size is :func:`frame_layout`'s for the
        world shape, the team size and the panorama shape.
    """
    n = len(state.positions)
    if len(trails) != n:
        raise ValueError(f"trails must hold one trail per robot ({n}), got {len(trails)}")
    if panoramas is not None:
        panoramas = np.asarray(panoramas)
        if panoramas.dtype != np.uint8 or panoramas.ndim != 4 or panoramas.shape[0] != n:
            raise ValueError(
                f"panoramas must be uint8[{n}, H, W, 3] or None, "
                f"got {panoramas.dtype}{list(panoramas.shape)}"
            )
    layout = frame_layout(
        world.shape, n, None if panoramas is None else (panoramas.shape[1], panoramas.shape[2])
    )
    frame = _background(layout.height, layout.width).copy()
    cv2.putText(
        frame,
        _status_line(world, state),
        (PAD_PX, HEADER_HEIGHT_PX - 7),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.45,
        HEADER_TEXT_RGB,
        1,
        cv2.LINE_AA,
    )
    _draw_map(frame, layout, world, state, trails)
    if panoramas is not None:
        _draw_panoramas(frame, layout, state, panoramas)
    return frame


def _draw_map(
    frame: np.ndarray,
    layout: FrameLayout,
    world: World,
    state: SimState,
    trails: Sequence[Sequence[tuple[float, float]]],
) -> None:
    known = state.known
    unknown = (known == UNKNOWN).view(np.uint8) << _UNKNOWN_BIT
    frontier = frontier_mask(known).view(np.uint8) << _FRONTIER_BIT
    cells = np.take(_LUT, world.semantic | unknown | frontier, axis=0)
    (x0, y0), (w, h) = layout.map_origin, layout.map_size
    shrink = w < known.shape[1] or h < known.shape[0]
    view = frame[y0 : y0 + h, x0 : x0 + w]
    cv2.resize(
        cells, (w, h), dst=view, interpolation=cv2.INTER_AREA if shrink else cv2.INTER_NEAREST
    )

    px_per_m = layout.cell_px[0] / world.resolution_m
    radius = int(np.clip(0.9 * px_per_m, 4.0, 10.0))
    line = max(1, radius // 3)
    origin = np.array(layout.map_origin, dtype=np.float64)
    cell_px = np.array(layout.cell_px, dtype=np.float64)

    def to_pixels(points_rc: np.ndarray) -> np.ndarray:
        return origin + (points_rc[:, ::-1] + 0.5) * cell_px

    for i in reversed(range(len(trails))):
        trail = np.asarray(trails[i], dtype=np.float64).reshape(-1, 2)
        if len(trail) > 1:
            pts = _fixed(to_pixels(trail)).reshape(-1, 1, 2)
            cv2.polylines(frame, [pts], False, robot_rgb(i), line, cv2.LINE_AA, _SHIFT)

    goal = _fixed(to_pixels(np.array([world.goal_cell], dtype=np.float64)))[0]
    cv2.circle(frame, tuple(goal), (radius + 2) * _ONE, (255, 255, 255), -1, cv2.LINE_AA, _SHIFT)
    cv2.circle(frame, tuple(goal), radius * _ONE, GOAL_RGB, -1, cv2.LINE_AA, _SHIFT)

    centres = to_pixels(np.asarray(state.positions, dtype=np.float64))
    for i in reversed(range(len(centres))):
        centre = _fixed(centres[i])
        cv2.circle(frame, tuple(centre), (radius + 1) * _ONE, _OUTLINE_RGB, -1, cv2.LINE_AA, _SHIFT)
        cv2.circle(frame, tuple(centre), radius * _ONE, robot_rgb(i), -1, cv2.LINE_AA, _SHIFT)
        heading = float(state.headings[i])
        direction = np.array([math.cos(heading), math.sin(heading)])
        tick = _fixed(centres[i] + np.outer([0.45 * radius, radius + 2], direction))
        cv2.line(frame, tuple(tick[0]), tuple(tick[1]), _OUTLINE_RGB, line, cv2.LINE_AA, _SHIFT)


def _draw_panoramas(
    frame: np.ndarray, layout: FrameLayout, state: SimState, panoramas: np.ndarray
) -> None:
    b = PANORAMA_BORDER_PX
    for i, (x, y, w, h) in enumerate(layout.panorama_boxes):
        rgb = robot_rgb(i)
        cv2.rectangle(frame, (x - b, y - b), (x + w + b - 1, y + h + b - 1), rgb, -1)
        pano = panoramas[i]
        shrink = w < pano.shape[1] or h < pano.shape[0]
        cv2.resize(
            pano,
            (w, h),
            dst=frame[y : y + h, x : x + w],
            interpolation=cv2.INTER_AREA if shrink else cv2.INTER_NEAREST,
        )
        # Column j looks along world bearing 2 pi (j + 0.5) / W: mark the robot's heading.
        bearing = float(state.headings[i]) % (2.0 * math.pi)
        hx = x + int(bearing / (2.0 * math.pi) * w)
        cv2.rectangle(
            frame, (max(x, hx - 3), y - b), (min(x + w, hx + 4) - 1, y - 1), _OUTLINE_RGB, -1
        )
        label = f"robot_{i}"
        (text_w, text_h), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, 0.4, 1)
        baseline = y + min(h - 3, text_h + 4)
        cv2.rectangle(
            frame, (x, baseline - text_h - 4), (x + text_w + 7, baseline + 3), _OUTLINE_RGB, -1
        )
        cv2.putText(
            frame,
            label,
            (x + 4, baseline),
            cv2.FONT_HERSHEY_SIMPLEX,
            0.4,
            rgb,
            1,
            cv2.LINE_AA,
        )
