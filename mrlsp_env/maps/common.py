"""Pieces shared by the world generators: config checks (mrlsp_env.checks), the start rule."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np

from mrlsp_env import grid
from mrlsp_env.checks import check_int, check_number
from mrlsp_env.checks import check_seed as check_seed  # re-exported for the generators
from mrlsp_env.maps.world import FREE, Pose

StartMode = Literal["midpoint", "generator"]
START_MODES: tuple[str, ...] = ("midpoint", "generator")


def check_positive_int(name: str, value: object, minimum: int = 1) -> None:
    """Raise a clear error unless ``value`` is an integer ``>= minimum`` (:func:`check_int`)."""
    check_int(name, value, minimum)


def check_positive_float(name: str, value: object) -> None:
    """Raise a clear error unless ``value`` is a positive finite number."""
    check_number(name, value, above=0)


def check_start_mode(mode: object) -> None:
    """Raise ``ValueError`` unless ``mode`` is one of :data:`START_MODES`."""
    if mode not in START_MODES:
        raise ValueError(f"start_mode must be one of {START_MODES}, got {mode!r}")


def path_midpoint(
    occupancy: np.ndarray, start: tuple[int, int], goal: tuple[int, int]
) -> tuple[tuple[int, int], float]:
    """Return the midpoint (by length) of the known-map shortest path, and its heading.

    This is the reference start rule: every planner starts all robots at the midpoint
    of the shortest start-to-goal path on the true map.

    Args:
        occupancy: ``int8[rows, cols]`` true map.
        start: ``(row, col)`` of the generator's start.
        goal: ``(row, col)`` of the goal.

    Returns:
        ``((row, col), yaw)``: the midpoint cell and the heading [rad] along the path
        towards the goal there.

    Raises:
        ValueError: the goal cannot be reached from the start.
    """
    dist = grid.distance_field(occupancy == FREE, [start])
    if not np.isfinite(dist[goal]):
        raise ValueError(f"goal {goal} is unreachable from start {start}")
    path = grid.shortest_path(dist, goal)
    along = dist[path[:, 0], path[:, 1]]
    index = int(np.searchsorted(along, along[-1] / 2.0))
    index = min(index, len(path) - 1)
    row, col = (int(v) for v in path[index])
    ahead = path[min(index + 1, len(path) - 1)]
    behind = path[max(index - 1, 0)]
    d_row, d_col = float(ahead[0] - behind[0]), float(ahead[1] - behind[1])
    yaw = math.atan2(d_row, d_col) if (d_row or d_col) else 0.0
    return (row, col), yaw


def place_start_and_goal(
    occupancy: np.ndarray,
    start_cell: tuple[int, int],
    start_yaw: float,
    goal_cell: tuple[int, int],
    resolution_m: float,
    start_mode: StartMode,
) -> tuple[Pose, Pose, Pose]:
    """Apply the start rule to a generator's start and goal.

    Returns:
        ``(start, goal, generator_start)`` poses: with ``"midpoint"`` the start is the
        midpoint of the known-map shortest path (:func:`path_midpoint`), with
        ``"generator"`` it is the generator's start.
    """
    generator_start = Pose.from_cell(*start_cell, resolution_m, yaw=start_yaw)
    goal = Pose.from_cell(*goal_cell, resolution_m)
    if start_mode == "midpoint":
        (row, col), yaw = path_midpoint(occupancy, start_cell, goal_cell)
        return Pose.from_cell(row, col, resolution_m, yaw=yaw), goal, generator_start
    return generator_start, goal, generator_start
