"""Network inputs of one subgoal: the rolled panorama and robot-frame positions.

Shared by data generation and planning, so the network sees exactly what it was
trained on (DESIGN.md section 7).

The env's panorama (:class:`mrlsp_env.sensing.Camera`) spans world bearings: column ``j``
looks along ``2 pi (j + 0.5) / width``, bearing measured from ``+x`` (columns) towards
``+y`` (rows). For a subgoal at bearing ``theta`` from the robot, the panorama is rolled so
that ``theta`` is the centre column, then shrunk to ``image_shape`` by area averaging.
Positions are expressed in the frame of that rolled view: ``+x`` along ``theta``, ``+y``
90 degrees counter-clockwise in the ``(x, y) = (col, row)`` plane; the subgoal is
therefore at ``(distance, ~0)``. Positions are given in cells divided by
:data:`POSITION_SCALE_CELLS`.

:func:`map_context` is an optional further input, not in the paper (whose network sees
the image alone): the team's occupancy map around the subgoal, in the same rotated frame,
at :data:`MAP_CONTEXT_SCALES` cells per pixel, as the fraction of known-free and
known-occupied cells under each pixel (unknown: neither). A network trained with it
(``NetConfig.map_channels``) gets it from data generated with ``--map-context``.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = [
    "IMAGE_SHAPE",
    "MAP_CONTEXT_SCALES",
    "MAP_CONTEXT_SIZE",
    "POSITION_SCALE_CELLS",
    "map_context",
    "subgoal_inputs",
]

#: ``(height, width)`` of the network's input image [pixels] (the camera gives 128 x 512;
#: a quarter of each side keeps CPU training within minutes).
IMAGE_SHAPE: tuple[int, int] = (32, 128)
#: Positions are fed to the network in units of this many cells.
POSITION_SCALE_CELLS = 100.0
#: Side of the map-context crop [pixels].
MAP_CONTEXT_SIZE = 64
#: Cells per pixel of each map-context scale (64 pixels span 128 and 256 cells).
MAP_CONTEXT_SCALES: tuple[int, ...] = (2, 4)


def subgoal_inputs(
    panorama: np.ndarray,
    robot_position: np.ndarray,
    subgoal_points: np.ndarray,
    goal_cell: tuple[int, int],
    image_shape: tuple[int, int] = IMAGE_SHAPE,
) -> tuple[np.ndarray, np.ndarray]:
    """Return the network inputs of ``k`` subgoals seen from one robot.

    Args:
        panorama: ``uint8[height, width, 3]`` the robot's panorama (world bearings).
        robot_position: ``(row, col)`` of the robot [cells].
        subgoal_points: ``[k, 2]`` ``(row, col)`` of the subgoals' points [cells].
        goal_cell: ``(row, col)`` of the goal.
        image_shape: ``(height, width)`` of the returned images.

    Returns:
        ``(images uint8[k, h, w, 3], positions float32[k, 4])``: the rolled, shrunk
        panoramas and ``(subgoal_x, subgoal_y, goal_x, goal_y)`` in the rolled frame
        [:data:`POSITION_SCALE_CELLS` cells].

    Raises:
        ValueError: ``panorama`` is not ``uint8[h, w, 3]`` or ``subgoal_points`` is not
            ``[k, 2]``.
    """
    panorama = np.asarray(panorama)
    if panorama.dtype != np.uint8 or panorama.ndim != 3 or panorama.shape[2] != 3:
        raise ValueError(
            f"panorama must be uint8[height, width, 3], got {panorama.dtype}{list(panorama.shape)}"
        )
    points = np.asarray(subgoal_points, dtype=np.float64).reshape(-1, 2)
    height, width = (int(v) for v in image_shape)
    k = points.shape[0]
    images = np.zeros((k, height, width, 3), dtype=np.uint8)
    positions = np.zeros((k, 4), dtype=np.float32)
    here = np.asarray(robot_position, dtype=np.float64)
    goal = np.asarray(goal_cell, dtype=np.float64) - here
    full_width = panorama.shape[1]
    for j in range(k):
        rel = points[j] - here
        theta = math.atan2(rel[0], rel[1])
        column = theta / (2.0 * math.pi) * full_width - 0.5
        shift = full_width // 2 - int(round(column))
        rolled = np.roll(panorama, shift, axis=1)
        if rolled.shape[:2] != (height, width):
            rolled = cv2.resize(rolled, (width, height), interpolation=cv2.INTER_AREA)
        images[j] = rolled
        # The view's x axis is the bearing of the centre column after the integer roll.
        view = 2.0 * math.pi * (full_width // 2 - shift + 0.5) / full_width
        c, s = math.cos(view), math.sin(view)
        for offset, vec in ((0, rel), (2, goal)):
            dx, dy = vec[1], vec[0]
            positions[j, offset] = (c * dx + s * dy) / POSITION_SCALE_CELLS
            positions[j, offset + 1] = (-s * dx + c * dy) / POSITION_SCALE_CELLS
    return images, positions


def _block_means(plane: np.ndarray, scale: int) -> np.ndarray:
    """Mean of each ``scale x scale`` block of ``plane`` (padded with zeros to a multiple).

    Area interpolation by an integer factor is the block mean.
    """
    rows, cols = plane.shape
    pad = (-rows % scale, -cols % scale)
    if any(pad):
        plane = np.pad(plane, ((0, pad[0]), (0, pad[1])))
    if scale == 1:
        return plane
    size = (plane.shape[1] // scale, plane.shape[0] // scale)
    return cv2.resize(plane, size, interpolation=cv2.INTER_AREA)


def map_context(
    known: np.ndarray,
    robot_positions: np.ndarray,
    subgoal_points: np.ndarray,
    size: int = MAP_CONTEXT_SIZE,
    scales: tuple[int, ...] = MAP_CONTEXT_SCALES,
) -> np.ndarray:
    """Return the team map around each of ``k`` subgoals, in their views' frames.

    Pixel ``(v, u)`` of a crop (row ``v``, column ``u``) lies ``(u - c) * scale`` cells
    along the view's ``+x`` (robot towards subgoal) and ``(v - c) * scale`` along its
    ``+y`` from the subgoal point, ``c = (size - 1) / 2``, sampled bilinearly from the
    map's ``scale x scale`` block means (outside the map: unknown).

    Args:
        known: ``int8[rows, cols]`` the team map (-1 unknown, 0 free, 1 occupied).
        robot_positions: ``(row, col)`` of the robot the subgoals are seen from, or
            ``[k, 2]``, one per subgoal (several robots' subgoals in one call share the
            map's block means) [cells].
        subgoal_points: ``[k, 2]`` ``(row, col)`` of the subgoals' points [cells].
        size: Side of each crop [pixels].
        scales: Cells per pixel of each pair of channels.

    Returns:
        ``uint8[k, size, size, 2 * len(scales)]``: per scale, the free and the occupied
        fraction under each pixel, times 255.

    Raises:
        ValueError: ``known`` is not 2-D, ``subgoal_points`` not ``[k, 2]``,
            ``robot_positions`` neither ``(2,)`` nor ``[k, 2]``, or ``size`` or a scale
            below 1.
    """
    known = np.asarray(known)
    if known.ndim != 2:
        raise ValueError(f"known must be a 2-D map, got shape {known.shape}")
    points = np.asarray(subgoal_points, dtype=np.float64)
    if points.size and (points.ndim != 2 or points.shape[1] != 2):
        raise ValueError(f"subgoal_points must be [k, 2] (row, col), got shape {points.shape}")
    points = points.reshape(-1, 2)
    if int(size) < 1 or not scales or min(int(s) for s in scales) < 1:
        raise ValueError(f"size and scales must be >= 1, got size={size}, scales={scales}")
    size = int(size)
    here = np.asarray(robot_positions, dtype=np.float64)
    if here.shape == (2,):
        here = np.broadcast_to(here, points.shape)
    elif here.shape != points.shape:
        raise ValueError(
            f"robot_positions must be (row, col) or one per subgoal {points.shape}, "
            f"got shape {here.shape}"
        )
    # One-channel float warps interpolate exactly (OpenCV's multi-channel path rounds
    # the weights to fixed point), so each plane is warped on its own.
    values = [(known == value).astype(np.float32) for value in (0, 1)]
    planes = [[_block_means(v, int(scale)) for v in values] for scale in scales]
    crops = np.zeros((len(points), size, size, 2 * len(scales)), dtype=np.float32)
    centre = (size - 1) / 2.0
    for j, point in enumerate(points):
        rel = point - here[j]
        theta = math.atan2(rel[0], rel[1])
        c, s = math.cos(theta), math.sin(theta)
        for n, scale in enumerate(scales):
            # Inverse map: crop pixel (u, v) -> block-mean coordinates (col, row).
            col0 = (point[1] + 0.5) / scale - 0.5
            row0 = (point[0] + 0.5) / scale - 0.5
            matrix = np.array(
                [
                    [c, -s, col0 - centre * (c - s)],
                    [s, c, row0 - centre * (s + c)],
                ]
            )
            for m, plane in enumerate(planes[n]):
                crops[j, :, :, 2 * n + m] = cv2.warpAffine(
                    plane,
                    matrix,
                    (size, size),
                    flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                    borderMode=cv2.BORDER_CONSTANT,
                    borderValue=0.0,
                )
    return np.rint(np.clip(crops, 0.0, 1.0) * 255.0).astype(np.uint8)
