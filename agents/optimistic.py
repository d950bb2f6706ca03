"""The optimistic planner: distinct frontiers by linear sum assignment (DESIGN.md section 6).

The non-learned LSA baseline of MR-LSP (Khanal and Stein, ICRA 2023): unknown space is
assumed free, so robot ``i`` reaching the goal through frontier ``s`` costs
``C[i, s] = d_i(s) + d_goal(s)`` (robot to frontier through known free space, frontier to
goal through unknown space, from :func:`mrlsp_env.subgoals.subgoal_distances`). Robots
get distinct frontiers by ``scipy.optimize.linear_sum_assignment`` (Hungarian); with
fewer frontiers than robots, the robots left over are assigned again among all frontiers
until every robot has one.

The rules every frontier planner here shares live in :class:`FrontierPlanner`: frontiers
no robot can reach, or from which the goal cannot be reached, are dropped; once the goal
is seen (known free and reachable through known free cells) every robot drives to it;
with no frontiers left every robot drives to the goal optimistically (through unknown
space). A frontier that a robot assigned to it cannot get any closer to (the navigation
layer's "stay": e.g. unknown cells behind a wall corner that no scan reveals and no move
reaches) is *blocked* while its cells are unchanged, and the team is assigned again
without it, so no robot waits forever in front of it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from agents.navigation import Navigator, Target, TeamView, goal_seen, team_view
from agents.protocol import TaskInfo
from mrlsp_env.maps.world import World

__all__ = ["AssignmentProblem", "FrontierPlanner", "OptimisticAgent", "assign_distinct"]

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class AssignmentProblem:
    """What an assignment rule sees in one step: the candidate frontiers and distances.

    Attributes:
        view: The team state.
        observations: The step's observations (learned planners read the panoramas).
        frontiers: The ``m`` candidate frontiers (reachable, not blocked), with stable ids.
        to_frontier: ``float64[n, m]`` robot -> frontier distances [cells].
        to_goal: ``float64[m]`` frontier -> goal distances through unknown space [cells].
        all_frontiers: Every frontier of the team map this step (candidates or not).
        previous_frontiers: Every frontier of the previous planning step (for lineage,
            :func:`agents.commitment.frontier_parents`).
    """

    view: TeamView
    observations: Mapping[str, Mapping[str, Any]]
    frontiers: Sequence[Any]
    to_frontier: np.ndarray
    to_goal: np.ndarray
    all_frontiers: Sequence[Any] = ()
    previous_frontiers: Sequence[Any] = ()


#: An assignment rule: ``problem -> int64[n]`` the frontier column of each robot
#: (-1: no frontier for that robot).
AssignRule = Callable[[AssignmentProblem], np.ndarray]


def assign_distinct(cost: np.ndarray) -> np.ndarray:
    """Assign each robot (row) a frontier (column), distinct while there are enough.

    Linear sum assignment over all frontiers; the robots left over when there are fewer
    frontiers than robots are assigned again among all frontiers, until every robot
    with a finite entry has one.

    Robots whose rows are equal (co-located robots) are interchangeable, so which of them
    gets which of their columns is settled by a fixed rule: the lower robot index gets the
    cheaper column (equal costs: the lower column index).

    Args:
        cost: ``float64[n, m]``, ``inf`` where a robot cannot use a frontier.

    Returns:
        ``int64[n]`` the column of each robot, -1 for robots with no finite entry.
    """
    cost = np.asarray(cost, dtype=np.float64)
    n, m = cost.shape
    result = np.full(n, -1, dtype=np.int64)
    finite = np.isfinite(cost)
    if m == 0 or not finite.any():
        return result
    # Any finite assignment beats one that uses an infinite entry.
    big = float(np.abs(cost[finite]).sum()) * 2.0 + 1.0
    bounded = np.where(finite, cost, big)
    remaining = np.flatnonzero(finite.any(axis=1))
    while remaining.size:
        rows, cols = linear_sum_assignment(bounded[remaining])
        good = finite[remaining[rows], cols]
        result[remaining[rows[good]]] = cols[good]
        remaining = remaining[result[remaining] < 0]
    return _order_equal_rows(cost, result)


def _order_equal_rows(cost: np.ndarray, result: np.ndarray) -> np.ndarray:
    """Among robots with equal cost rows, give the cheaper columns to the lower indices."""
    n = cost.shape[0]
    if n < 2:
        return result
    done = np.zeros(n, dtype=bool)
    for i in range(n):
        if done[i]:
            continue
        same = [j for j in range(i, n) if not done[j] and np.array_equal(cost[j], cost[i])]
        for j in same:
            done[j] = True
        if len(same) < 2:
            continue
        cols = sorted((int(result[j]) for j in same), key=lambda c: (c < 0, cost[i, c], c))
        for j, c in zip(same, cols, strict=True):
            result[j] = c
    return result


class FrontierPlanner:
    """Frontier bookkeeping and driving shared by the frontier planners (composition).

    Args:
        task: The task description.
        assign: The planner's assignment rule.
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
    """

    def __init__(self, task: TaskInfo, assign: AssignRule, inflation_radius_cells: float) -> None:
        """Start an episode's bookkeeping (a fresh frontier tracker)."""
        from mrlsp_env import subgoals

        self.task = task
        self.navigator = Navigator(task, inflation_radius_cells)
        self._assign = assign
        self._tracker = subgoals.FrontierTracker()
        self._subgoals = subgoals
        self.blocked: set[int] = set()
        self.previous_frontiers: list[Any] = []
        self.last_assignment: dict[str, int | None] = {}
        self.last_candidates: tuple[int, ...] = ()

    def act(self, observations: dict[str, dict]) -> dict[str, int]:
        """Plan targets for the team and drive every robot one step toward its own."""
        view = team_view(observations, self.task)
        if goal_seen(self.navigator, view):
            targets = [Target.goal(view.goal_cell, through_unknown=False)] * len(view.agents)
            self.last_candidates = ()
            return self._drive(view, targets)
        frontiers = list(self._tracker.update(view.known))
        previous, self.previous_frontiers = self.previous_frontiers, frontiers
        self.blocked &= {int(f.id) for f in frontiers}
        to_frontier = np.zeros((len(view.agents), len(frontiers)))
        to_goal = np.zeros(len(frontiers))
        if frontiers:
            dist = self._subgoals.subgoal_distances(
                view.known, view.cells, frontiers, view.goal_cell
            )
            to_frontier = np.asarray(dist.robot_to_frontier, dtype=np.float64)
            to_goal = np.asarray(dist.frontier_to_goal, dtype=np.float64)
        reachable = np.isfinite(to_goal) & np.isfinite(to_frontier).any(axis=0)
        while True:
            open_ids = np.array([int(f.id) not in self.blocked for f in frontiers], dtype=bool)
            keep = np.flatnonzero(reachable & open_ids)
            self.last_candidates = tuple(int(frontiers[s].id) for s in keep)
            problem = AssignmentProblem(
                view=view,
                observations=observations,
                frontiers=[frontiers[s] for s in keep],
                to_frontier=to_frontier[:, keep],
                to_goal=to_goal[keep],
                all_frontiers=frontiers,
                previous_frontiers=previous,
            )
            columns = self._assign(problem)
            targets = [
                Target.goal(view.goal_cell, through_unknown=True)
                if s < 0
                else Target(
                    np.asarray(frontiers[keep[s]].cells, dtype=np.int64),
                    False,
                    int(frontiers[keep[s]].id),
                )
                for s in columns
            ]
            actions = self._drive(view, targets)
            stuck = {
                t.frontier_id
                for t, agent in zip(targets, view.agents, strict=True)
                if t.frontier_id is not None and actions[agent] == self.task.stay_action
            }
            if not stuck:
                return actions
            _log.debug("frontiers %s cannot be approached; blocking them", sorted(stuck))
            self.blocked |= stuck

    def _drive(self, view: TeamView, targets: list[Target]) -> dict[str, int]:
        self.last_assignment = {
            agent: target.frontier_id for agent, target in zip(view.agents, targets, strict=True)
        }
        return self.navigator.drive(view, targets)


class FrontierAgent:
    """A team planner that assigns robots to frontiers and drives them there.

    The assignment rule is the one thing that differs between frontier planners; the
    goal, unreachable-frontier and blocking rules are those of :class:`FrontierPlanner`.

    Attributes:
        last_assignment: ``{agent: frontier id}`` of the last :meth:`act` call; ``None``
            for a robot heading for the goal.

    Args:
        assign: ``AssignmentProblem -> int64[n]`` the frontier column of each robot
            (-1: none).
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
    """

    name = "frontier"
    uses_true_world = False

    def __init__(self, assign: AssignRule, inflation_radius_cells: float = 1.0) -> None:
        """Store the settings; :meth:`reset` prepares an episode."""
        self.assign = assign
        self.inflation_radius_cells = float(inflation_radius_cells)
        self._planner: FrontierPlanner | None = None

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
        """Assign robots to frontiers (or the goal once seen) and move each one."""
        if self._planner is None:
            raise RuntimeError("call reset(task) before act()")
        return self._planner.act(observations)


def _optimistic_assign(problem: AssignmentProblem) -> np.ndarray:
    """Distinct frontiers minimising the total ``d_i(s) + d_goal(s)``."""
    return assign_distinct(problem.to_frontier + problem.to_goal[None, :])


class OptimisticAgent(FrontierAgent):
    """Optimistic multi-robot planner (linear sum assignment of frontiers, ref).

    Args:
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
    """

    name = "optimistic"

    def __init__(self, inflation_radius_cells: float = 1.0) -> None:
        """Assign by :func:`assign_distinct` on ``d_i(s) + d_goal(s)``."""
        super().__init__(_optimistic_assign, inflation_radius_cells)
