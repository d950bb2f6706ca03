"""LSA-LSP: learned subgoal properties, LSP costs, linear sum assignment (DESIGN.md section 6).

The learned multi-robot baseline of MR-LSP (Khanal and Stein, ICRA 2023, ref); with one
robot it is the Learning over Subgoals Planner (Stein et al., CoRL 2018).

Each step:

1. Every frontier the team has not seen before (a new cell set of the frontier tracker)
   is evaluated once by the robot closest to it: its panorama rolled to the subgoal and
   the subgoal and goal positions (:func:`agents.learning.features.subgoal_inputs`) go
   through the network, all new subgoals of the step in one batch. A frontier keeps its
   ``P_S``, ``R_S``, ``R_E`` while its cells are unchanged.
2. At most 12 subgoals are kept (:func:`agents.lsp.select_subgoals`: drop ``P_S = 0``, the
   2 with smallest ``d + d_goal`` over the team's closest robot, then by decreasing
   ``P_S``).
3. Cost matrix entry ``(i, s)`` = the LSP expected cost of the best ordering of the kept
   subgoals that begins with ``s``, from robot ``i`` (:func:`agents.lsp.lsp_costs`: one
   exact search per step for the whole team). When the kept subgoals' ``P_S`` sum to
   less than 1 they are scaled to sum to 1 for this search (the reference's
   low-probability correction; ``correct_low_prob=False`` turns it off).
4. Robots get distinct subgoals by linear sum assignment
   (:func:`agents.optimistic.assign_distinct`), and the shared navigation layer drives.

The goal, unreachable-frontier and blocking rules are those of every frontier planner
(:class:`agents.optimistic.FrontierPlanner`). If no subgoal has ``P_S > 0`` the step falls
back to the optimistic cost ``d_i(s) + d_goal(s)``.
"""

from __future__ import annotations

import abc
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.learning.features import IMAGE_SHAPE, subgoal_inputs
from agents.lsp import SubgoalProps, lsp_costs, select_subgoals
from agents.optimistic import AssignmentProblem, FrontierAgent, assign_distinct
from agents.protocol import TaskInfo
from mrlsp_env.maps.world import World

__all__ = ["LSALSPAgent", "LSPStep", "LearnedFrontierAgent", "SubgoalPropertyCache"]

_ESTIMATORS: dict[str, Any] = {}


def _estimator(source: str | os.PathLike[str]) -> Any:
    """Load (once per process) the estimator of a shipped world name or checkpoint path."""
    from agents.learning.estimator import SubgoalEstimator

    key = str(source) if str(source) in ("office", "maze") else str(Path(source).resolve())
    if key not in _ESTIMATORS:
        _ESTIMATORS[key] = SubgoalEstimator.load(source)
    return _ESTIMATORS[key]


class SubgoalPropertyCache:
    """``P_S``, ``R_S``, ``R_E`` of frontiers by id, each evaluated once, batched per step.

    Args:
        estimator: A :class:`~agents.learning.estimator.SubgoalEstimator` (or anything with
            its ``estimate(images, positions)``).
        image_shape: ``(height, width)`` of the stored-resolution images fed to it.

    Attributes:
        evaluated: Frontiers evaluated so far.
        inference_s: Seconds spent in the network (and input preparation).
        inference_steps: Steps that evaluated at least one frontier.
    """

    def __init__(self, estimator: Any, image_shape: tuple[int, int] = IMAGE_SHAPE) -> None:
        """Start empty."""
        self.estimator = estimator
        self.image_shape = image_shape
        self._props: dict[int, tuple[float, float, float]] = {}
        self.evaluated = 0
        self.inference_s = 0.0
        self.inference_steps = 0

    def props(self, problem: AssignmentProblem) -> SubgoalProps:
        """Properties of ``problem.frontiers``, evaluating the new ones now."""
        frontiers = problem.frontiers
        new = [k for k, f in enumerate(frontiers) if int(f.id) not in self._props]
        if new:
            started = time.perf_counter()
            view = problem.view
            closest = np.argmin(problem.to_frontier[:, new], axis=0)
            images, positions, order = [], [], []
            for robot in sorted({int(r) for r in closest}):
                mine = [new[j] for j in np.flatnonzero(closest == robot)]
                points = np.array([frontiers[k].point for k in mine], dtype=np.int64)
                obs = problem.observations[view.agents[robot]]
                if "panorama" not in obs:
                    raise ValueError("LSA-LSP needs the panorama: make the env with camera=True")
                img, pos = subgoal_inputs(
                    obs["panorama"], view.positions[robot], points, view.goal_cell, self.image_shape
                )
                images.append(img)
                positions.append(pos)
                order.extend(mine)
            prob, success, exploration = self.estimator.estimate(
                np.concatenate(images), np.concatenate(positions)
            )
            for j, k in enumerate(order):
                self._props[int(frontiers[k].id)] = (
                    float(prob[j]),
                    float(success[j]),
                    float(exploration[j]),
                )
            self.evaluated += len(order)
            self.inference_steps += 1
            self.inference_s += time.perf_counter() - started
        values = np.array([self._props[int(f.id)] for f in frontiers], dtype=np.float64)
        values = values.reshape(len(frontiers), 3)
        return SubgoalProps(values[:, 0], values[:, 1], values[:, 2])


@dataclass(frozen=True)
class LSPStep:
    """One step's LSP search over the kept subgoals (shared by LSA-LSP and MR-LSP).

    Attributes:
        kept: ``int64[k]`` indices of the kept subgoals in the problem's frontier list.
        props: Properties of the kept subgoals.
        to_frontier: ``float64[n, k]`` robot -> kept subgoal distances [cells].
        to_goal: ``float64[k]`` kept subgoal -> goal distances [cells].
        between: ``float64[k, k]`` distances between kept subgoals [cells].
        cost: ``float64[n, k]`` LSP expected cost of the best ordering from robot ``i``
            that begins with kept subgoal ``s``.
    """

    kept: np.ndarray
    props: SubgoalProps
    to_frontier: np.ndarray
    to_goal: np.ndarray
    between: np.ndarray
    cost: np.ndarray


class LearnedFrontierAgent(FrontierAgent, abc.ABC):
    """What the learned planners share: weights, property cache, LSP step.

    Driving, the goal rule and ``last_assignment``/``last_candidates`` come from
    :class:`~agents.optimistic.FrontierAgent`, whose assignment rule is :meth:`_assign`.
    Subclasses set ``name`` and implement ``_choose(problem, step) -> int64[n]`` (the
    kept-subgoal column of each robot, -1 for none).

    Args:
        weights: ``"office"``/``"maze"`` (shipped weights), a checkpoint path, or ``None``
            to use the shipped weights of the task's ``world_kind``.
        max_subgoals: Most subgoals in the LSP search (ref 12).
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
        estimator: An estimator object to use instead of loading ``weights`` (tests).
        correct_low_prob: Scale the kept subgoals' ``P_S`` to sum to 1 for the ordering
            search when they sum to less (the reference's low-probability correction,
            :meth:`agents.lsp.SubgoalProps.low_probability_corrected`).

    Attributes:
        last_props: ``{frontier id: (P_S, R_S, R_E)}`` of the last step's candidates.
        last_costs: The last step's LSP cost matrix ``[robots, kept subgoals]``.
        last_kept_ids: Frontier ids of its columns.
    """

    name = "learned"
    uses_true_world = False
    needs_camera = True

    def __init__(
        self,
        weights: str | os.PathLike[str] | None = None,
        max_subgoals: int = 12,
        inflation_radius_cells: float = 1.0,
        estimator: Any = None,
        correct_low_prob: bool = True,
    ) -> None:
        """Store the settings; :meth:`reset` loads the weights and starts an episode."""
        if not isinstance(correct_low_prob, bool):
            raise TypeError(f"correct_low_prob must be True or False, got {correct_low_prob!r}")
        if isinstance(max_subgoals, bool) or not isinstance(max_subgoals, int) or max_subgoals < 1:
            raise ValueError(f"max_subgoals must be a positive integer, got {max_subgoals!r}")
        super().__init__(self._assign, inflation_radius_cells)
        self.weights = weights
        self.max_subgoals = max_subgoals
        self.correct_low_prob = correct_low_prob
        self._estimator = estimator
        self._cache: SubgoalPropertyCache | None = None
        self._seed = 0
        self._steps = 0
        self.last_props: dict[int, tuple[float, float, float]] = {}
        self.last_costs = np.zeros((0, 0))
        self.last_kept_ids: list[int] = []

    def reset(self, task: TaskInfo, world: World | None = None, seed: int | None = None) -> None:
        """Start an episode (``world`` must be None: the planner sees only observations).

        Raises:
            ValueError: ``world`` was given, or no weights were named and the task's
                ``world_kind`` has no shipped weights.
        """
        if world is not None:
            raise ValueError(f"{type(self).__name__} sees only observations; pass world=None")
        estimator = self._estimator
        if estimator is None:
            source = self.weights if self.weights is not None else task.world_kind
            if source is None:
                raise ValueError(
                    f"{type(self).__name__} needs weights: pass weights='office'/'maze' or a "
                    "checkpoint path (the task does not say which world it is)"
                )
            estimator = _estimator(source)
        super().reset(task, None, seed)
        self._cache = SubgoalPropertyCache(estimator)
        self._seed = 0 if seed is None else int(seed)
        self._steps = 0

    @property
    def stats(self) -> dict[str, float]:
        """Episode statistics: frontiers evaluated and network time per evaluating step."""
        cache = self._cache
        if cache is None:
            return {}
        steps = max(cache.inference_steps, 1)
        return {
            "subgoals_evaluated": cache.evaluated,
            "inference_steps": cache.inference_steps,
            "inference_ms_per_step": 1e3 * cache.inference_s / steps,
        }

    def act(self, observations: dict[str, dict]) -> dict[str, int]:
        """Assign robots to subgoals (or drive to the goal once seen) and move them."""
        actions = super().act(observations)
        self._steps += 1
        return actions

    def _assign(self, problem: AssignmentProblem) -> np.ndarray:
        n, m = problem.to_frontier.shape
        if m == 0:
            return np.full(n, -1, dtype=np.int64)
        step = self._lsp_step(problem)
        if step is None:
            self.last_costs = np.zeros((n, 0))
            self.last_kept_ids = []
            return assign_distinct(problem.to_frontier + problem.to_goal[None, :])
        self.last_costs = step.cost
        self.last_kept_ids = [int(problem.frontiers[k].id) for k in step.kept]
        columns = self._choose(problem, step)
        return np.where(columns >= 0, step.kept[np.maximum(columns, 0)], -1).astype(np.int64)

    @abc.abstractmethod
    def _choose(self, problem: AssignmentProblem, step: LSPStep) -> np.ndarray:
        """The kept-subgoal column of each robot (-1: none)."""

    def _lsp_step(self, problem: AssignmentProblem) -> LSPStep | None:
        """Properties, the 12-subgoal selection and the team's LSP costs; None if no P_S > 0."""
        from mrlsp_env import subgoals

        assert self._cache is not None
        props = self._cache.props(problem)
        self.last_props = {
            int(f.id): (
                float(props.prob_feasible[k]),
                float(props.success_cost[k]),
                float(props.exploration_cost[k]),
            )
            for k, f in enumerate(problem.frontiers)
        }
        first = problem.to_frontier.min(axis=0)
        kept = select_subgoals(
            props.prob_feasible, first, problem.to_goal, max_subgoals=self.max_subgoals
        )
        if kept.size == 0:
            return None
        view = problem.view
        chosen = [problem.frontiers[k] for k in kept]
        dist = subgoals.subgoal_distances(
            view.known, view.cells, chosen, view.goal_cell, between_frontiers=True
        )
        to_frontier = np.asarray(dist.robot_to_frontier, dtype=np.float64)
        between = np.asarray(dist.frontier_to_frontier, dtype=np.float64)
        kept_props = props.subset(kept)
        to_goal = problem.to_goal[kept]
        search_props = (
            kept_props.low_probability_corrected() if self.correct_low_prob else kept_props
        )
        result = lsp_costs(to_frontier, to_goal, between, search_props)
        return LSPStep(kept, kept_props, to_frontier, to_goal, between, result.cost)


class LSALSPAgent(LearnedFrontierAgent):
    """Learned LSA baseline (LSP costs + linear sum assignment); LSP with one robot.

    See the module docstring; the arguments are those of :class:`LearnedFrontierAgent`.
    """

    name = "lsa_lsp"

    def _choose(self, problem: AssignmentProblem, step: LSPStep) -> np.ndarray:
        return assign_distinct(step.cost)
