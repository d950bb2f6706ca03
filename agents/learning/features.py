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
"""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = ["IMAGE_SHAPE", "POSITION_SCALE_CELLS", "subgoal_inputs"]

#: ``(height, width)`` of the network's input image [pixels] (the camera gives 128 x 512;
#: a quarter of each side keeps CPU training within minutes).
IMAGE_SHAPE: tuple[int, int] = (32, 128)
#: Positions are fed to the network in units of this many cells.
POSITION_SCALE_CELLS = 100.0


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
