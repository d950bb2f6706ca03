"""The known-map oracle: every robot follows the shortest path on the true map.

Its cost is the lower bound of DESIGN.md section 6 ("Known-map: shortest path on the true
map; same cost for any team size"): each robot descends the cost-to-go field from the
goal on the true map, through the shared :class:`~agents.navigation.Navigator`, so every
robot travels the same path and the first arrival's cost does not depend on the team size.

Slack against the 8-connected grid shortest path ``d`` (start cell to goal cell on the
true map, :func:`mrlsp_env.grid.distance_field`): the oracle stops once it is within
``goal_radius_cells`` of the goal (5.4 cells by default), and its 1.8-cell moves along 16
headings may cut corners that the 8-connected path must turn (an 8-connected path is at
most ``1 / cos(22.5 deg) = 1.082`` times an any-angle one) or, on the one-cell
inflation, run slightly longer. Measured on the full-size training worlds 1000-1005,
``cost + d_rest`` (``d_rest``: grid distance from the arrival cell to the goal) was
within -4.4 % and +0.9 % of ``d`` (within -3.4 and +0.7 cells). The documented bound,
checked by ``tests/test_agents.py``, is
``COST_SLACK_LOW * d - goal_radius_cells - COST_SLACK_CELLS <= cost <=
COST_SLACK_HIGH * d + COST_SLACK_CELLS``.
"""

from __future__ import annotations

import numpy as np

from agents.navigation import Navigator, Target, team_view
from agents.protocol import TaskInfo
from mrlsp_env.maps.world import World

__all__ = ["COST_SLACK_CELLS", "COST_SLACK_HIGH", "COST_SLACK_LOW", "KnownMapAgent"]

#: Lower multiplicative slack of the oracle's cost against the grid shortest path.
COST_SLACK_LOW = 0.92
#: Upper multiplicative slack of the oracle's cost against the grid shortest path.
COST_SLACK_HIGH = 1.03
#: Additive slack [cells] of the oracle's cost against the grid shortest path.
COST_SLACK_CELLS = 2.0


class KnownMapAgent:
    """Oracle planner: shortest paths on the true map (needs the true world).

    Args:
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
    """

    name = "known_map"
    uses_true_world = True
    needs_camera = False

    def __init__(self, inflation_radius_cells: float = 1.0) -> None:
        """Store the settings; :meth:`reset` prepares an episode."""
        self.inflation_radius_cells = float(inflation_radius_cells)
        self._task: TaskInfo | None = None
        self._navigator: Navigator | None = None
        self._world_map: np.ndarray | None = None

    @property
    def stats(self) -> dict[str, float]:
        """No episode statistics."""
        return {}

    def reset(self, task: TaskInfo, world: World | None = None, seed: int | None = None) -> None:
        """Start an episode on ``world`` (required: this planner sees the true map)."""
        if world is None:
            raise ValueError(
                "KnownMapAgent needs the true world: call reset(task, world=env.world)"
            )
        self._task = task
        self._navigator = Navigator(task, self.inflation_radius_cells)
        self._world_map = world.occupancy

    def act(self, observations: dict[str, dict]) -> dict[str, int]:
        """Move every robot down the true map's cost-to-go field from the goal."""
        if self._task is None or self._navigator is None or self._world_map is None:
            raise RuntimeError("call reset(task, world) before act()")
        view = team_view(observations, self._task)
        target = Target.goal(view.goal_cell, through_unknown=False)
        return self._navigator.drive(view, [target] * len(view.agents), self._world_map)
