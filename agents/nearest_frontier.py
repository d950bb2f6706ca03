"""Nearest-frontier exploration for a team, toward a goal (Yamauchi, CIRA 1997).

After B. Yamauchi, "A frontier-based approach for autonomous exploration", CIRA 1997,
extended to a team and to goal-directed navigation. Each robot, in index order, takes
the nearest frontier (robot-to-frontier distance through known free space) that no
lower-index robot has claimed; when every frontier is claimed (fewer frontiers than
robots) it takes the nearest one anyway. The goal, unreachable-frontier and blocking
rules are those of :class:`~agents.frontier_agent.FrontierPlanner`.
"""

from __future__ import annotations

import numpy as np

from agents.frontier_agent import AssignmentProblem, FrontierAgent

__all__ = ["NearestFrontierAgent", "claim_nearest", "nearest_rule"]


def claim_nearest(distances: np.ndarray) -> np.ndarray:
    """Each robot (row, in order) claims its nearest frontier (column) not yet claimed.

    Args:
        distances: ``float64[n, m]`` robot-to-frontier distances, ``inf`` when
            unreachable.

    Returns:
        ``int64[n]`` the column of each robot (ties: the lowest column); frontiers are
        shared only once all are claimed; -1 for a robot that reaches none.
    """
    distances = np.asarray(distances, dtype=np.float64)
    n, m = distances.shape
    result = np.full(n, -1, dtype=np.int64)
    claimed = np.zeros(m, dtype=bool)
    for i in range(n):
        row = distances[i]
        unclaimed = np.where(claimed, np.inf, row)
        choice = unclaimed if np.isfinite(unclaimed).any() else row
        if np.isfinite(choice).any():
            result[i] = int(np.argmin(choice))
            claimed[result[i]] = True
    return result


def nearest_rule(problem: AssignmentProblem) -> np.ndarray:
    """Nearest unclaimed frontier per robot, in index order (``to_goal`` unused)."""
    return claim_nearest(problem.to_frontier)


class NearestFrontierAgent(FrontierAgent):
    """Greedy nearest-frontier team planner: a :class:`FrontierAgent` with :func:`nearest_rule`.

    Args:
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
        inflated_frontiers: The reference planners' frontiers (default; ``False``: DESIGN.md's).
        frontier_grouping: Group them (default: not; see
            :class:`agents.frontier_agent.FrontierPlanner`).
    """

    name = "nearest_frontier"

    def __init__(
        self,
        inflation_radius_cells: float = 1.0,
        inflated_frontiers: bool = True,
        frontier_grouping: bool = False,
    ) -> None:
        """Assign by :func:`nearest_rule`."""
        super().__init__(
            nearest_rule,
            inflation_radius_cells,
            inflated_frontiers=inflated_frontiers,
            frontier_grouping=frontier_grouping,
        )
