"""The optimistic planner: distinct frontiers by linear sum assignment (DESIGN.md section 6).

The non-learned LSA baseline of MR-LSP (Khanal and Stein, ICRA 2023): unknown space is
assumed free, so robot ``i`` reaching the goal through frontier ``s`` costs
``C[i, s] = d_i(s) + d_goal(s)`` (robot to frontier through known free space, frontier to
goal through unknown space, from :func:`mrlsp_env.subgoals.subgoal_distances`). Robots
get distinct frontiers by ``scipy.optimize.linear_sum_assignment`` (Hungarian,
:func:`agents.assignment.assign_distinct`); with fewer frontiers than robots, the robots
left over are assigned again among all frontiers until every robot has one.

The goal, unreachable-frontier and blocking rules are those of every frontier planner
(:class:`agents.frontier_agent.FrontierPlanner`).
"""

from __future__ import annotations

import numpy as np

from agents.assignment import assign_distinct
from agents.frontier_agent import AssignmentProblem, FrontierAgent

__all__ = ["OptimisticAgent", "optimistic_rule"]


def optimistic_rule(problem: AssignmentProblem) -> np.ndarray:
    """Distinct frontiers minimising the total ``d_i(s) + d_goal(s)``."""
    return assign_distinct(problem.to_frontier + problem.to_goal[None, :])


class OptimisticAgent(FrontierAgent):
    """Optimistic multi-robot planner: a :class:`FrontierAgent` with :func:`optimistic_rule`.

    Args:
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
        inflated_frontiers: The reference planners' frontiers (default; ``False``: DESIGN.md's).
        frontier_grouping: Group them (default: not; see
            :class:`agents.frontier_agent.FrontierPlanner`).
    """

    name = "optimistic"

    def __init__(
        self,
        inflation_radius_cells: float = 1.0,
        inflated_frontiers: bool = True,
        frontier_grouping: bool = False,
    ) -> None:
        """Assign by :func:`optimistic_rule`."""
        super().__init__(
            optimistic_rule,
            inflation_radius_cells,
            inflated_frontiers=inflated_frontiers,
            frontier_grouping=frontier_grouping,
        )
