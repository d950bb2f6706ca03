"""The frontier agent: one team planner that a rule for assigning frontiers configures.

Every planner here except the known-map oracle and the RL policy is a
:class:`FrontierAgent` with its own *assignment rule* (DESIGN.md section 6): optimistic
(:mod:`agents.optimistic`), nearest frontier (:mod:`agents.nearest_frontier`) and the
learned planners LSA-LSP and MR-LSP (:mod:`agents.learned`: a rule that also holds an
estimator of subgoal properties). What they share lives here, in
:class:`FrontierPlanner`: frontiers no robot can reach, or from which the goal cannot be
reached, are dropped; once the goal is seen (known free and reachable through known free
cells) every robot drives to it; with no frontiers left every robot drives to the goal
optimistically (through unknown space).

Which frontiers: a :class:`FrontierAgent` (every registered frontier planner but
``rl_subgoal``) takes by default those of the reference planners (RAIL-group
``lsp.core.get_frontiers`` on the inflated grid; :func:`mrlsp_env.subgoals.extract_frontiers`),
not grouped: the 8-connected frontiers of the known map with obstacles grown by the navigation
layer's radius. ``frontier_grouping=True`` also groups cells within that radius, as the
reference's MR-LSP scripts set ``frontier_grouping_inflation_radius``; the network was trained
on ungrouped frontiers, and grouping merged a hallway's open end with the doors beside it on
office validation maps (``benchmarks/results/sweeps/README.md``). ``inflated_frontiers=False``
gives DESIGN.md's frontiers of the raw map, as :class:`FrontierPlanner`'s own default, the
training data (:mod:`agents.learning.generate`) and the RL subgoal env use. A wall that the laser
saw at a grazing angle has unknown gaps of one or two cells between its hits; as DESIGN.md's
frontiers those gaps are subgoals whose distance to the goal runs through the wall, and that
inherit the hopeful properties of the frontier they split from (maze validation seed 1554,
two robots: both drove along a hallway wall chasing them, 68.0 m against 37.8 m on the
known map). Once no such frontier is left to explore, the planner takes DESIGN.md's
frontiers of the raw map for the rest of the episode, so an opening narrower than the
inflation (the small worlds' two-cell gaps beside tables) is still explored.

A robot that cannot get any closer to its frontier (the navigation layer's "stay") is
next to cells of it that its scans do not reveal: unknown cells behind a wall corner,
which the 8-connected field reaches diagonally between two walls. Those cells (the
frontier's cells in the 3 x 3 cells around the robot) become *dead* for the episode, and
the robots drive to the frontier's other cells. A frontier with no live cells left, or
one the robot stalls in front of with no cell of it nearby (unreachable), is *blocked*
while its cells are unchanged, and the team is assigned again without it, so no robot
waits forever in front of it. (Blocking the whole frontier at the first stall lost the
hallway frontier of office seed 2087 to one corner cell: a 16-cell frontier with
``P_S`` 0.94, blocked at step 49, and the 3-robot team never reached the goal.)

A rule is a callable ``rule(problem: AssignmentProblem) -> int64[n]`` (the frontier column
of each robot, -1 for none). A rule with state may also have ``reset(task, seed)``
(called at the start of each episode), ``needs_camera`` and ``stats``; the agent offers
them, and the rule's other public attributes (a learned rule's ``last_props``, ...), as
its own.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Generator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.navigation import Navigator, Target, TeamView, goal_seen, team_view
from agents.protocol import TaskInfo
from mrlsp_env.maps.world import UNKNOWN, World

__all__ = ["AssignRule", "AssignmentProblem", "FrontierAgent", "FrontierPlanner"]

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
        step: The episode's step (0 first); a rule is called again in the same step
            when a frontier it chose turned out to be blocked.
    """

    view: TeamView
    observations: Mapping[str, Mapping[str, Any]]
    frontiers: Sequence[Any]
    to_frontier: np.ndarray
    to_goal: np.ndarray
    all_frontiers: Sequence[Any] = ()
    previous_frontiers: Sequence[Any] = ()
    step: int = 0


#: An assignment rule: ``problem -> int64[n]`` the frontier column of each robot
#: (-1: no frontier for that robot).
AssignRule = Callable[[AssignmentProblem], np.ndarray]


class FrontierPlanner:
    """Frontier bookkeeping and driving shared by the frontier planners (composition).

    Args:
        task: The task description.
        assign: The planner's assignment rule (called once or more per step: again
            without the frontiers that turned out to be blocked).
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
        inflated_frontiers: Take the frontiers from the known map inflated by
            ``inflation_radius_cells`` (the reference planners' frontiers,
            :func:`mrlsp_env.subgoals.extract_frontiers`), until none of them is left to
            explore; then, for the rest of the episode, DESIGN.md's frontiers of the raw
            map, which also cover openings narrower than the inflation. ``False``:
            DESIGN.md's from the start.
        frontier_grouping: With ``inflated_frontiers``, group frontier cells within the
            radius (the reference's MR-LSP scripts); ``False`` (default, as
            :class:`FrontierAgent`): the inflated map's 8-connected components.
    """

    def __init__(
        self,
        task: TaskInfo,
        assign: AssignRule,
        inflation_radius_cells: float,
        inflated_frontiers: bool = False,
        frontier_grouping: bool = False,
    ) -> None:
        """Start an episode's bookkeeping (a fresh frontier tracker)."""
        from mrlsp_env import subgoals

        self.task = task
        self.navigator = Navigator(task, inflation_radius_cells)
        self._assign = assign
        self._tracker = subgoals.FrontierTracker(group_radius=None if frontier_grouping else 0.0)
        #: The frontiers' inflation radius [cells]: the navigation layer's with
        #: ``inflated_frontiers`` until none of those is left to explore, then 0.
        self.frontier_radius = float(inflation_radius_cells) if inflated_frontiers else 0.0
        self._subgoals = subgoals
        #: The frontiers' distances to the goal, kept between the episode's steps.
        self._goal_field = subgoals.GoalField()
        self.blocked: set[int] = set()
        #: Unknown cells that a robot stalled next to without revealing them.
        self.dead: set[tuple[int, int]] = set()
        self.previous_frontiers: list[Any] = []
        self.last_assignment: dict[str, int | None] = {}
        self.last_candidates: tuple[int, ...] = ()
        #: Calls of :meth:`act` so far this episode (the rule sees it as
        #: :attr:`AssignmentProblem.step`).
        self.steps = 0

    def act(self, observations: dict[str, dict]) -> dict[str, int]:
        """Plan targets for the team and drive every robot one step toward its own."""
        steps = self.decide(observations)
        try:
            problem = next(steps)
            while True:
                problem = steps.send(self._assign(problem))
        except StopIteration as done:
            return done.value
        finally:
            steps.close()  # counts the step at once when the rule raised

    def decide(
        self, observations: dict[str, dict]
    ) -> Generator[AssignmentProblem, np.ndarray, dict[str, int]]:
        """One step as a generator: yields each assignment problem, takes its columns.

        :meth:`act` answers with the rule; a learner that chooses the columns itself
        (:mod:`agents.rl.subgoal`) drives it with ``send``. A step where the goal is seen
        yields nothing. The generator's return value is ``{agent: action}``.
        """
        try:
            return (yield from self._decide(observations))
        finally:
            self.steps += 1

    def _decide(
        self, observations: dict[str, dict]
    ) -> Generator[AssignmentProblem, np.ndarray, dict[str, int]]:
        view = team_view(observations, self.task)
        if goal_seen(self.navigator, view):
            targets = [Target.goal(view.goal_cell, through_unknown=False)] * len(view.agents)
            self.last_candidates = ()
            return self._drive(view, targets)
        frontiers, to_frontier, to_goal, reachable = self._frontiers(view, self.frontier_radius)
        if self.frontier_radius > 0 and not any(
            good and int(f.id) not in self.blocked
            for f, good in zip(frontiers, reachable, strict=True)
        ):
            # No inflated frontier is left to explore: the plain ones from now on, so an
            # opening narrower than the inflation (a gap beside a table) is explored too.
            self.frontier_radius = 0.0
            frontiers, to_frontier, to_goal, reachable = self._frontiers(view, 0.0)
        previous, self.previous_frontiers = self.previous_frontiers, frontiers
        self.blocked &= {int(f.id) for f in frontiers}
        self.dead = {c for c in self.dead if view.known[c] == UNKNOWN}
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
                step=self.steps,
            )
            columns = yield problem
            targets = [
                Target.goal(view.goal_cell, through_unknown=True)
                if s < 0
                else Target(self._live_cells(frontiers[keep[s]]), False, int(frontiers[keep[s]].id))
                for s in columns
            ]
            actions = self._drive(view, targets)
            stuck = [
                (t, view.cells[k])
                for k, (t, agent) in enumerate(zip(targets, view.agents, strict=True))
                if t.frontier_id is not None and actions[agent] == self.task.stay_action
            ]
            if not stuck:
                return actions
            for target, cell in stuck:
                near = np.abs(target.cells - cell[None, :]).max(axis=1) <= 1
                self.dead |= {(int(r), int(c)) for r, c in target.cells[near]}
                if not near.any() or near.all():
                    _log.debug("frontier %s cannot be approached; blocking it", target.frontier_id)
                    self.blocked.add(int(target.frontier_id))

    def _frontiers(
        self, view: TeamView, inflation_radius: float
    ) -> tuple[list[Any], np.ndarray, np.ndarray, np.ndarray]:
        """This step's frontiers of ``inflation_radius``, their distances, which ones count.

        Returns:
            The ``m`` frontiers (stable ids), ``float64[n, m]`` robot -> frontier and
            ``float64[m]`` frontier -> goal distances [cells], and ``bool[m]``: some robot
            reaches the frontier and the goal is reachable from it.
        """
        frontiers = list(self._tracker.update(view.known, inflation_radius))
        to_frontier = np.zeros((len(view.agents), len(frontiers)))
        to_goal = np.zeros(len(frontiers))
        if frontiers:
            dist = self._subgoals.subgoal_distances(
                view.known,
                view.cells,
                frontiers,
                view.goal_cell,
                robots_to_goal=False,
                frontiers_to_goal=False,
            )
            to_frontier = np.asarray(dist.robot_to_frontier, dtype=np.float64)
            to_goal = self._goal_field.frontier_to_goal(view.known, frontiers, view.goal_cell)
        reachable = np.isfinite(to_goal) & np.isfinite(to_frontier).any(axis=0)
        return frontiers, to_frontier, to_goal, reachable

    def _live_cells(self, frontier: Any) -> np.ndarray:
        """``int64[k, 2]``: the frontier's cells that are not dead (all if none are)."""
        cells = np.asarray(frontier.cells, dtype=np.int64).reshape(-1, 2)
        if not self.dead:
            return cells
        live = np.array([(int(r), int(c)) not in self.dead for r, c in cells], dtype=bool)
        return cells[live] if live.any() else cells

    def _drive(self, view: TeamView, targets: list[Target]) -> dict[str, int]:
        self.last_assignment = {
            agent: target.frontier_id for agent, target in zip(view.agents, targets, strict=True)
        }
        return self.navigator.drive(view, targets)


class FrontierAgent:
    """A team planner that assigns robots to frontiers by ``rule`` and drives them there.

    Attributes:
        name: The registry name (``"frontier"`` unless given).
        rule: The assignment rule.
        last_assignment: ``{agent: frontier id}`` of the last :meth:`act` call; ``None``
            for a robot heading for the goal.

    Args:
        rule: ``AssignmentProblem -> int64[n]`` the frontier column of each robot
            (-1: none); see the module docstring for what else a rule may offer.
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
        name: Registry name of the planner.
        inflated_frontiers: The reference planners' frontiers (default;
            :class:`FrontierPlanner`); ``False``: DESIGN.md's.
        frontier_grouping: Group them (default: not; :class:`FrontierPlanner`).
    """

    name = "frontier"
    uses_true_world = False

    def __init__(
        self,
        rule: AssignRule,
        inflation_radius_cells: float = 1.0,
        name: str | None = None,
        inflated_frontiers: bool = True,
        frontier_grouping: bool = False,
    ) -> None:
        """Store the settings; :meth:`reset` prepares an episode."""
        for label, value in (
            ("inflated_frontiers", inflated_frontiers),
            ("frontier_grouping", frontier_grouping),
        ):
            if not isinstance(value, bool):
                raise TypeError(f"{label} must be True or False, got {value!r}")
        self.rule = rule
        self.inflation_radius_cells = float(inflation_radius_cells)
        self.inflated_frontiers = inflated_frontiers
        self.frontier_grouping = frontier_grouping
        if name is not None:
            self.name = name
        self._planner: FrontierPlanner | None = None

    def __getattr__(self, attribute: str) -> Any:
        """The rule's public attributes (``last_props``, ``samples``, ...) as the agent's."""
        rule = self.__dict__.get("rule")
        if rule is None or attribute.startswith("_"):
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {attribute!r}")
        try:
            return getattr(rule, attribute)
        except AttributeError:
            raise AttributeError(
                f"{type(self).__name__!r} object has no attribute {attribute!r}"
            ) from None

    @property
    def needs_camera(self) -> bool:
        """Whether the rule reads panoramas (the runner then turns the camera on)."""
        return bool(getattr(self.rule, "needs_camera", False))

    @property
    def stats(self) -> dict[str, float]:
        """The rule's episode statistics (empty for a rule without any)."""
        return dict(getattr(self.rule, "stats", None) or {})

    def reset(self, task: TaskInfo, world: World | None = None, seed: int | None = None) -> None:
        """Start an episode (``world`` must be None: the planner sees only observations)."""
        if world is not None:
            raise ValueError(f"{type(self).__name__} sees only observations; pass world=None")
        reset = getattr(self.rule, "reset", None)
        if reset is not None:
            reset(task, seed)
        self._planner = FrontierPlanner(
            task,
            self.rule,
            self.inflation_radius_cells,
            self.inflated_frontiers,
            self.frontier_grouping,
        )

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
