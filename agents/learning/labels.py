"""Training labels of subgoal properties, computed from the true map (DESIGN.md section 7).

For a frontier ``s`` of the team's observed map, with the true map at hand (ref, after
the Learning over Subgoals Planner of Stein et al., CoRL 2018):

- ``prob_feasible`` (``P_S``) is 1 when the goal can be reached from the frontier through
  cells that are free in the true map and still unknown in the observed map, else 0. The
  path may end at any of the frontier's cells that is free in the true map: a frontier's
  point (where distances are measured) is often a wall cell behind the scanned edge;
- ``success_cost`` (``R_S``, positives only) is that distance, plus the octile distance
  along the frontier from the cell where the path enters it to its point, minus the
  optimistic frontier-to-goal distance through all unknown space (``d_goal``, what the
  planners already add), clipped at 0: the extra cost the optimistic assumption misses;
- ``exploration_cost`` (``R_E``, negatives only) is twice the spread (max - min) of the
  robot's true-map distance over the frontier's unknown region: the cells free in the true
  map and unknown in the observed map that are 8-connected to the frontier's cells. The
  robot goes in, sees the dead end, and comes back.

Loss weights balance the classes within each step: among the ``n`` frontiers of a step,
``n_pos`` positive and ``n_neg`` negative, a positive sample weighs ``n / (2 n_pos)`` and
a negative one ``n / (2 n_neg)``, so each step's positives and negatives carry equal
weight in the cross-entropy (and the negative weight also scales the ``R_E`` error, ref).

All distances are in cells (8-connected, side 1, diagonal ``sqrt(2)``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from mrlsp_env import grid
from mrlsp_env.maps.world import FREE
from mrlsp_env.subgoals import Frontier

__all__ = ["LABEL_FIELDS", "SubgoalLabels", "subgoal_labels"]

UNKNOWN = -1
SQRT2 = 2.0**0.5


@dataclass(frozen=True)
class SubgoalLabels:
    """Labels of ``m`` frontiers of one step (arrays of length ``m``, in frontier order).

    Attributes:
        prob_feasible: ``float32`` 1 where the goal is reachable beyond the frontier.
        success_cost: ``float32`` ``R_S`` [cells] (0 for negatives).
        exploration_cost: ``float32`` ``R_E`` [cells] (computed for every frontier).
        positive_weight: ``float32`` class-balancing weight of a positive sample.
        negative_weight: ``float32`` class-balancing weight of a negative sample.
    """

    prob_feasible: np.ndarray
    success_cost: np.ndarray
    exploration_cost: np.ndarray
    positive_weight: np.ndarray
    negative_weight: np.ndarray


#: The fields of :class:`SubgoalLabels`: a sample's labels and loss weights.
LABEL_FIELDS: tuple[str, ...] = tuple(SubgoalLabels.__dataclass_fields__)


def subgoal_labels(
    occupancy: np.ndarray,
    known: np.ndarray,
    frontiers: Sequence[Frontier],
    robot_cell: Sequence[int],
    goal_cell: Sequence[int],
    frontier_to_goal: np.ndarray,
) -> SubgoalLabels:
    """Label every frontier of one step from the true map.

    Args:
        occupancy: ``int8[rows, cols]`` true map, 0 free and 1 occupied.
        known: ``int8[rows, cols]`` observed map, -1 unknown, 0 free, 1 occupied.
        frontiers: The frontiers of ``known``.
        robot_cell: ``(row, col)`` of the robot whose exploration cost is labelled.
        goal_cell: ``(row, col)`` of the goal.
        frontier_to_goal: ``float64[m]`` optimistic distance from each frontier's point
            to the goal through unknown space [cells]
            (:attr:`~mrlsp_env.subgoals.SubgoalDistances.frontier_to_goal`).

    Returns:
        The labels, one entry per frontier.

    Raises:
        ValueError: the maps differ in shape, or ``frontier_to_goal`` has the wrong length.
    """
    occupancy = np.asarray(occupancy)
    known = np.asarray(known)
    if occupancy.shape != known.shape or occupancy.ndim != 2:
        raise ValueError(
            f"occupancy {occupancy.shape} and known {known.shape} must be 2-D maps of one shape"
        )
    m = len(frontiers)
    to_goal = np.asarray(frontier_to_goal, dtype=np.float64).reshape(-1)
    if to_goal.shape != (m,):
        raise ValueError(
            f"frontier_to_goal must have {m} entries (one per frontier), got {to_goal.size}"
        )
    empty = np.zeros(m, dtype=np.float32)
    if m == 0:
        return SubgoalLabels(empty, empty, empty, empty, empty)
    hidden = (occupancy == FREE) & (known == UNKNOWN)
    goal = np.array([tuple(int(v) for v in goal_cell)], dtype=np.int64)
    from_goal = grid.distance_field(hidden, goal)
    true_to_goal = np.full(m, np.inf)
    for k, frontier in enumerate(frontiers):
        cells = np.asarray(frontier.cells)
        reach = from_goal[cells[:, 0], cells[:, 1]]
        finite = np.isfinite(reach)
        if finite.any():
            # Enter the frontier at its cheapest hidden cell, then along it to its point.
            step = np.abs(cells[finite] - np.asarray(frontier.point)[None, :])
            octile = step.max(axis=1) + (SQRT2 - 1.0) * step.min(axis=1)
            true_to_goal[k] = float((reach[finite] + octile).min())
    feasible = np.isfinite(true_to_goal)
    with np.errstate(invalid="ignore"):
        extra = true_to_goal - to_goal
    success = np.where(feasible & np.isfinite(extra), np.maximum(extra, 0.0), 0.0)

    robot = np.array([tuple(int(v) for v in robot_cell)], dtype=np.int64)
    robot_field = grid.distance_field(occupancy == FREE, robot)
    labels, count = grid.connected_components(hidden, 8)
    exploration = np.zeros(m, dtype=np.float64)
    if count:
        # Spread of the robot's distance over each hidden region (reachable cells only).
        reachable = np.where(np.isfinite(robot_field), labels, 0)
        index = np.arange(1, count + 1)
        low = np.asarray(ndimage.minimum(robot_field, reachable, index), dtype=np.float64)
        high = np.asarray(ndimage.maximum(robot_field, reachable, index), dtype=np.float64)
        present = np.bincount(reachable.ravel(), minlength=count + 1)[1:] > 0
        for k, frontier in enumerate(frontiers):
            cells = np.asarray(frontier.cells)
            regions = np.unique(labels[cells[:, 0], cells[:, 1]])
            regions = regions[regions > 0] - 1
            regions = regions[present[regions]]
            if regions.size:
                exploration[k] = 2.0 * float(high[regions].max() - low[regions].min())

    n_pos = int(feasible.sum())
    n_neg = m - n_pos
    pos_w = np.full(m, m / (2.0 * n_pos) if n_pos else 0.0, dtype=np.float32)
    neg_w = np.full(m, m / (2.0 * n_neg) if n_neg else 0.0, dtype=np.float32)
    return SubgoalLabels(
        prob_feasible=feasible.astype(np.float32),
        success_cost=success.astype(np.float32),
        exploration_cost=exploration.astype(np.float32),
        positive_weight=np.where(feasible, pos_w, 0.0).astype(np.float32),
        negative_weight=np.where(feasible, 0.0, neg_w).astype(np.float32),
    )
