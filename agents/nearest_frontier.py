"""Nearest-frontier exploration for a team, toward a goal (Yamauchi, CIRA 1997).

After B. Yamauchi, "A frontier-based approach for autonomous exploration", CIRA 1997,
extended to a team and to goal-directed navigation. Each robot, in index order, takes
the nearest frontier (robot-to-frontier distance through known free space) that no
lower-index robot has claimed; when every frontier is claimed (fewer frontiers than
robots) it takes the nearest one anyway. The goal, unreachable-frontier and blocking
rules are those of :class:`~agents.optimistic.FrontierPlanner`.
"""

from __future__ import annotations

import numpy as np

from agents.optimistic import FrontierPlanner
from agents.protocol import TaskInfo
from mrlsp_env.maps.world import World

__all__ = ["NearestFrontierAgent", "claim_nearest"]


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


class NearestFrontierAgent:
    """Greedy nearest-frontier team planner.

    Args:
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
    """

    name = "nearest_frontier"
    uses_true_world = False

    def __init__(self, inflation_radius_cells: float = 1.0) -> None:
        """Store the settings; :meth:`reset` prepares an episode."""
        self.inflation_radius_cells = float(inflation_radius_cells)
        self._planner: FrontierPlanner | None = None

    @staticmethod
    def assign(to_frontier: np.ndarray, to_goal: np.ndarray) -> np.ndarray:
        """Nearest unclaimed frontier per robot, in index order (``to_goal`` unused)."""
        return claim_nearest(to_frontier)

    def reset(self, task: TaskInfo, world: World | None = None, seed: int | None = None) -> None:
        """Start an episode (the planner is deterministic; ``world`` must be None)."""
        if world is not None:
            raise ValueError(f"{type(self).__name__} sees only observations; pass world=None")
        self._planner = FrontierPlanner(task, self.assign, self.inflation_radius_cells)

    @property
    def last_assignment(self) -> dict[str, int | None]:
        """``{agent: frontier id}`` chosen by the last :meth:`act` (``None``: the goal)."""
        return {} if self._planner is None else dict(self._planner.last_assignment)

    @property
    def last_candidates(self) -> tuple[int, ...]:
        """Ids of the frontiers the last :meth:`act` assigned among (empty: goal seen)."""
        return () if self._planner is None else self._planner.last_candidates

    def act(self, observations: dict[str, dict]) -> dict[str, int]:
        """Send each robot to its nearest unclaimed frontier, or to the goal once seen."""
        if self._planner is None:
            raise RuntimeError("call reset(task) before act()")
        return self._planner.act(observations)
