"""What the learned planners share: subgoal properties, the LSP step, holding a course.

LSA-LSP (:mod:`agents.lsa_lsp`) and MR-LSP (:mod:`agents.mrlsp`) are each a
:class:`~agents.frontier_agent.FrontierAgent` whose assignment rule is a
:class:`LearnedRule`: it holds the estimator of subgoal properties (through
:class:`~agents.property_cache.SubgoalPropertyCache`), makes the step's LSP search
(:class:`LSPStep`) and keeps the commitment, lineage and watchdog state
(:mod:`agents.commitment`). The planners differ only in the *choice* the rule is built
with: :class:`LSPChoice` (linear sum assignment on the LSP costs; LSP with one robot) or
:class:`agents.mrlsp.MRLSPChoice` (PO-UCT over joint assignments). The rules themselves
are described in :mod:`agents.lsa_lsp`.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.assignment import assign_around, assign_distinct, assignment_total
from agents.commitment import (
    DEFAULT_COMMIT_FRACTION,
    DEFAULT_TIE_TOLERANCE,
    LINEAGE_MAX_DIST_M,
    Commitments,
    LimitCycleWatchdog,
    frontier_parents,
    keep_threshold,
    lsp_choice,
)
from agents.frontier_agent import AssignmentProblem
from agents.lsp import SubgoalProps, lsp_costs, select_subgoals
from agents.property_cache import SubgoalPropertyCache
from agents.protocol import TaskInfo
from mrlsp_env.checks import check_flag, check_int, check_number

__all__ = [
    "DEFAULT_VIEW_WEIGHT",
    "LSA_LSP_COMMIT_MARGIN",
    "LSPChoice",
    "LSPStep",
    "LearnedRule",
    "SubgoalPropertyCache",
    "Weights",
]

_ESTIMATORS: dict[Any, Any] = {}

#: What the learned planners' ``weights`` may be: a shipped world name or a checkpoint
#: path, a list or tuple of those (an ensemble), or ``None`` (the task's world).
_Source = str | os.PathLike[str]
Weights = _Source | list[_Source] | tuple[_Source, ...] | None

#: LSA-LSP's (and LSP's) default commitment margin: none. On validation maps 1500-1519
#: commitment made LSA-LSP worse at every team size
#: (``benchmarks/results/sweeps/commit_margin_lsa_office``), so LSA-LSP and one-robot
#: MR-LSP follow the reference and replan freely (ties and lineage still apply).
LSA_LSP_COMMIT_MARGIN: float | None = None

#: The learned planners' default ``view_weight`` (a continuing frontier's new estimate
#: counts 0.3, the properties it continues 0.7), chosen on office validation maps
#: 1500-1539 from 1, 0.7, 0.5, 0.3: LSA-LSP 145.5 / 120.7 / 173.9 -> 97.8 / 102.5 / 111.0 m
#: (1 / 2 / 3 robots), MR-LSP within noise; ``benchmarks/results/sweeps/README.md``.
DEFAULT_VIEW_WEIGHT = 0.3


def _estimator(source: Any) -> Any:
    """Load (once per process) the estimator of a shipped world name or checkpoint path.

    A list or tuple of those loads an :class:`agents.learning.estimator.EnsembleEstimator`.
    """
    from agents.learning.estimator import EnsembleEstimator, SubgoalEstimator

    if isinstance(source, (list, tuple)):
        keys = tuple(_weights_key(s) for s in source)
        if keys not in _ESTIMATORS:
            _ESTIMATORS[keys] = EnsembleEstimator([_estimator(s) for s in source])
        return _ESTIMATORS[keys]
    key = _weights_key(source)
    if key not in _ESTIMATORS:
        _ESTIMATORS[key] = SubgoalEstimator.load(source)
    return _ESTIMATORS[key]


def _weights_key(source: str | os.PathLike[str]) -> str:
    return str(source) if str(source) in ("office", "maze") else str(Path(source).resolve())


def _check_weights(weights: Any) -> None:
    """Check ``weights`` is None, one source, or a non-empty list or tuple of sources.

    Raises:
        TypeError: a source that is not a string or path.
        ValueError: an empty list or tuple.
    """
    if weights is None:
        return
    sources = list(weights) if isinstance(weights, (list, tuple)) else [weights]
    if not sources:
        raise ValueError("weights names no network; give one or more")
    for source in sources:
        if not isinstance(source, (str, os.PathLike)):
            raise TypeError(
                "weights must be 'office'/'maze', a checkpoint path, or a list of those "
                f"(an ensemble), got {source!r}"
            )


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


class LearnedRule:
    """The learned planners' assignment rule: estimator, property cache, LSP step, commitment.

    A :class:`~agents.frontier_agent.FrontierAgent` drives with it (the goal rule and
    ``last_assignment``/``last_candidates`` are the agent's). What differs between
    LSA-LSP and MR-LSP is the ``choice``: an object with ``choose(rule, problem, step,
    committed) -> int64[n]`` (the kept-subgoal column of each robot, -1 for none) and
    ``commit_margin(rule, robots)`` (the margin a team of that size keeps its subgoals
    by); its public attributes are the rule's too (MR-LSP's ``last_decision``, ...).

    Args:
        choice: How the robots' subgoals are chosen from the LSP step
            (:class:`LSPChoice`, :class:`agents.mrlsp.MRLSPChoice`).
        label: The planner's name in error messages.
        weights: ``"office"``/``"maze"`` (shipped weights), a checkpoint path, or ``None``
            to use the shipped weights of the task's ``world_kind``; a list or tuple of
            those plans with the mean of their estimates
            (:class:`agents.learning.estimator.EnsembleEstimator`, not in the paper).
        max_subgoals: Most subgoals in the LSP search (ref 12).
        estimator: An estimator object to use instead of loading ``weights`` (tests).
        correct_low_prob: Scale the kept subgoals' ``P_S`` to sum to 1 for the ordering
            search when they sum to less (the reference's low-probability correction,
            :meth:`agents.lsp.SubgoalProps.low_probability_corrected`).
        tie_tolerance: Expected costs within this of the least are ties, settled by the
            least travel distance [cells]; ``None``: the reference rule.
        commit_margin: A robot leaves its committed subgoal only for a plan cheaper by
            more than this plus ``commit_fraction`` of that plan's cost [cells]; ``None``:
            no commitment (the reference, and the default of LSA-LSP and one-robot MR-LSP).
        commit_fraction: The part of the commitment margin proportional to the best
            plan's expected cost, ``>= 0``.
        lineage: Follow frontiers through merges and splits (commitment and property
            inheritance); ``False``: a changed frontier is a new one.
        min_exploration_cost: Floor on ``R_E`` [cells]; ``None``: two moves
            (``2 * task.step_cells``); ``0``: none (the reference).
        watchdog_window: Steps of unchanged map after which a return to a cell freezes
            the targets (:class:`~agents.commitment.LimitCycleWatchdog`); ``None``: off.
        reestimate_ratio: Evaluate an unchanged frontier again from a robot nearer than
            this fraction of the distance it was evaluated from
            (:class:`SubgoalPropertyCache`); ``None``: once (the reference).
        p_logit_bias: Added to the network's ``P_S`` logit before planning (0: none).
        view_weight: Weight of a continuing frontier's new estimate against the
            properties it continues (:class:`SubgoalPropertyCache`); ``1``: the new
            estimate alone (the reference).

    Attributes:
        last_props: ``{frontier id: (P_S, R_S, R_E)}`` of the last step's candidates.
        last_costs: The last step's LSP cost matrix ``[robots, kept subgoals]``.
        last_kept_ids: Frontier ids of its columns.
        last_kept_commitment: Whether the last step kept the committed subgoals over a
            cheaper plan.
        last_parents: ``{frontier id: parent ids}`` of the frontiers new in the last
            step (their lineage, :func:`agents.commitment.frontier_parents`).
        property_source: ``(problem, props) -> props`` applied to each step's estimates
            before the ``R_E`` floor; ``None`` (default): the estimates as they are
            (:class:`agents.property_oracle.PropertyOracleAgent` sets it, a diagnostic).
    """

    needs_camera = True

    def __init__(
        self,
        choice: Any,
        label: str = "learned planner",
        weights: Weights = None,
        max_subgoals: int = 12,
        estimator: Any = None,
        correct_low_prob: bool = True,
        tie_tolerance: float | None = DEFAULT_TIE_TOLERANCE,
        commit_margin: float | None = LSA_LSP_COMMIT_MARGIN,
        commit_fraction: float = DEFAULT_COMMIT_FRACTION,
        lineage: bool = True,
        min_exploration_cost: float | None = None,
        watchdog_window: int | None = 8,
        reestimate_ratio: float | None = None,
        p_logit_bias: float = 0.0,
        view_weight: float = 1.0,
    ) -> None:
        """Store the settings; :meth:`reset` loads the weights and starts an episode."""
        check_flag("correct_low_prob", correct_low_prob)
        check_flag("lineage", lineage)
        check_int("max_subgoals", max_subgoals, 1)
        for name, value in (
            ("tie_tolerance", tie_tolerance),
            ("commit_margin", commit_margin),
            ("commit_fraction", commit_fraction),
            ("min_exploration_cost", min_exploration_cost),
        ):
            if value is not None:
                check_number(name, value, 0, unit="cells")
        if watchdog_window is not None:
            LimitCycleWatchdog(watchdog_window)  # checks it
        if reestimate_ratio is not None:
            check_number("reestimate_ratio", reestimate_ratio, above=0, below=1)
        check_number("p_logit_bias", p_logit_bias)
        check_number("view_weight", view_weight, maximum=1, above=0)
        _check_weights(weights)
        self.choice = choice
        self.label = label
        self.weights = tuple(weights) if isinstance(weights, list) else weights
        self.max_subgoals = max_subgoals
        self.correct_low_prob = correct_low_prob
        self.tie_tolerance = None if tie_tolerance is None else float(tie_tolerance)
        self.commit_margin = None if commit_margin is None else float(commit_margin)
        self.commit_fraction = float(commit_fraction)
        self.lineage = lineage
        self.min_exploration_cost = min_exploration_cost
        self.watchdog_window = watchdog_window
        self.reestimate_ratio = None if reestimate_ratio is None else float(reestimate_ratio)
        self.p_logit_bias = float(p_logit_bias)
        self.view_weight = float(view_weight)
        self._estimator = estimator
        self.property_source: Callable[[AssignmentProblem, SubgoalProps], SubgoalProps] | None
        self.property_source = None
        self._cache: SubgoalPropertyCache | None = None
        self._commit = Commitments()
        self._watchdog: LimitCycleWatchdog | None = None
        self._floor = 0.0
        self._lineage_step = -1
        self._parents: dict[int, tuple[tuple[int, float], ...]] = {}
        self._freeze_now = False
        self._keeps = 0
        self._decisions = 0
        self.seed = 0
        self.last_props: dict[int, tuple[float, float, float]] = {}
        self.last_costs = np.zeros((0, 0))
        self.last_kept_ids: list[int] = []
        self.last_kept_commitment = False

    @classmethod
    def from_arguments(cls, choice: Any, label: str, arguments: dict[str, Any]) -> LearnedRule:
        """The rule of a planner whose ``__init__`` takes the rule's settings by name.

        Args:
            choice: The planner's choice object.
            label: The planner's name in error messages.
            arguments: The planner's arguments (its ``locals()``); the ones that are
                settings of this rule (the parameters of ``__init__`` after ``label``)
                are passed on, the others ignored.
        """
        names = list(inspect.signature(cls.__init__).parameters)[3:]
        return cls(choice, label, **{name: arguments[name] for name in names})

    def __getattr__(self, attribute: str) -> Any:
        """The choice's public attributes (MR-LSP's ``samples``, ``last_decision``, ...)."""
        choice = self.__dict__.get("choice")
        if choice is None or attribute.startswith("_"):
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {attribute!r}")
        try:
            return getattr(choice, attribute)
        except AttributeError:
            raise AttributeError(
                f"{type(self).__name__!r} object has no attribute {attribute!r}"
            ) from None

    def reset(self, task: TaskInfo, seed: int | None = None) -> None:
        """Start an episode: load the estimator (once per process) and clear the state.

        Raises:
            ValueError: no weights were named and the task's ``world_kind`` has no
                shipped weights.
        """
        estimator = self._estimator
        if estimator is None:
            source = self.weights if self.weights is not None else task.world_kind
            if source is None:
                raise ValueError(
                    f"{self.label} needs weights: pass weights='office'/'maze' or a "
                    "checkpoint path (the task does not say which world it is)"
                )
            estimator = _estimator(source)
        self._cache = SubgoalPropertyCache(
            estimator,
            reestimate_ratio=self.reestimate_ratio,
            p_logit_bias=self.p_logit_bias,
            view_weight=self.view_weight,
        )
        self._commit = Commitments()
        self._watchdog = (
            None if self.watchdog_window is None else LimitCycleWatchdog(self.watchdog_window)
        )
        self._floor = (
            2.0 * task.step_cells
            if self.min_exploration_cost is None
            else float(self.min_exploration_cost)
        )
        self._max_dist = LINEAGE_MAX_DIST_M / task.resolution_m
        self._lineage_step = -1
        self._parents = {}
        self._keeps = 0
        self._decisions = 0
        self.seed = 0 if seed is None else int(seed)

    @property
    def stats(self) -> dict[str, float]:
        """Episode statistics: network use, commitment and watchdog counts."""
        cache = self._cache
        if cache is None:
            return {}
        steps = max(cache.inference_steps, 1)
        return {
            "subgoals_evaluated": cache.evaluated,
            "subgoals_inherited": cache.inherited,
            "subgoals_reestimated": cache.reestimated,
            "inference_steps": cache.inference_steps,
            "inference_ms_per_step": 1e3 * cache.inference_s / steps,
            "decisions": self._decisions,
            "commitment_keeps": self._keeps,
            "watchdog_triggers": 0 if self._watchdog is None else self._watchdog.triggers,
        }

    @property
    def last_parents(self) -> dict[int, tuple[int, ...]]:
        """``{frontier id: parent ids}`` of the frontiers new in the last step."""
        return {fid: tuple(p for p, _ in near) for fid, near in self._parents.items()}

    def _new_step(self, problem: AssignmentProblem) -> None:
        """Once per step: lineage of the new frontiers and the watchdog's look."""
        if self._lineage_step == problem.step:
            return
        self._lineage_step = problem.step
        self._parents = (
            frontier_parents(problem.previous_frontiers, problem.all_frontiers, self._max_dist)
            if self.lineage
            else {}
        )
        view = problem.view
        self._freeze_now = self._watchdog is not None and self._watchdog.observe(
            view.known, view.agents, view.cells
        )

    def __call__(self, problem: AssignmentProblem) -> np.ndarray:
        """The kept subgoal of each robot (frontier columns of ``problem``; -1: none)."""
        n, m = problem.to_frontier.shape
        self._new_step(problem)
        agents = problem.view.agents
        if m == 0:
            return np.full(n, -1, dtype=np.int64)
        ids = [int(f.id) for f in problem.frontiers]
        watchdog = self._watchdog
        if watchdog is not None and watchdog.frozen is not None:
            held = Commitments(dict(watchdog.frozen)).resolve(
                agents, ids, self._parents, problem.to_frontier
            )
            if (held >= 0).all():
                return held
            watchdog.frozen = None  # a held target is gone or blocked: plan again
        committed = (
            self._commit.resolve(agents, ids, self._parents, problem.to_frontier)
            if self.choice.commit_margin(self, n) is not None
            else np.full(n, -1, dtype=np.int64)
        )
        self._decisions += 1
        self.last_kept_commitment = False
        step = self._lsp_step(problem, committed)
        if step is None:
            self.last_costs = np.zeros((n, 0))
            self.last_kept_ids = []
            columns = assign_distinct(problem.to_frontier + problem.to_goal[None, :])
        else:
            self.last_costs = step.cost
            self.last_kept_ids = [ids[k] for k in step.kept]
            position = {int(k): j for j, k in enumerate(step.kept)}
            kept_committed = np.array([position.get(int(c), -1) for c in committed], dtype=np.int64)
            chosen = self.choice.choose(self, problem, step, kept_committed)
            columns = np.where(chosen >= 0, step.kept[np.maximum(chosen, 0)], -1).astype(np.int64)
        if self.last_kept_commitment:
            self._keeps += 1
        targets = [ids[c] if c >= 0 else None for c in columns]
        self._commit.update(agents, targets)
        if self._freeze_now and all(t is not None for t in targets):
            assert watchdog is not None
            watchdog.freeze(dict(zip(agents, targets, strict=True)))
            self._freeze_now = False
        return columns

    def lsp_choose(
        self, step: LSPStep, committed: np.ndarray, commit_margin: float | None
    ) -> np.ndarray:
        """LSA-LSP's rule: assignment on the LSP costs, held by commitment (LSP: one robot)."""
        cost = step.cost
        n = cost.shape[0]
        if n == 1:
            column, kept = lsp_choice(
                cost[0],
                step.to_frontier[0],
                int(committed[0]),
                self.tie_tolerance,
                commit_margin,
                self.commit_fraction,
            )
            self.last_kept_commitment = kept and column != int(np.argmin(cost[0]))
            return np.array([column], dtype=np.int64)
        best = assign_distinct(cost)
        if commit_margin is None or not (committed >= 0).any():
            return best
        keep = assign_around(cost, committed)
        threshold = keep_threshold(
            assignment_total(cost, best), commit_margin, self.commit_fraction
        )
        if assignment_total(cost, keep) <= threshold:
            self.last_kept_commitment = not np.array_equal(keep, best)
            return keep
        return best

    def _lsp_step(self, problem: AssignmentProblem, committed: np.ndarray) -> LSPStep | None:
        """Properties, the 12-subgoal selection and the team's LSP costs; None if no P_S > 0."""
        from mrlsp_env import subgoals

        assert self._cache is not None
        props = self._cache.props(problem, self._parents)
        if self.property_source is not None:
            props = self.property_source(problem, props)
        props = SubgoalProps(
            props.prob_feasible,
            props.success_cost,
            np.maximum(props.exploration_cost, self._floor),
        )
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
            props.prob_feasible,
            first,
            problem.to_goal,
            max_subgoals=self.max_subgoals,
            required=committed[committed >= 0],
        )
        if kept.size == 0:
            return None
        view = problem.view
        chosen = [problem.frontiers[k] for k in kept]
        dist = subgoals.subgoal_distances(
            view.known,
            view.cells,
            chosen,
            view.goal_cell,
            between_frontiers=True,
            robots_to_goal=False,
            frontiers_to_goal=False,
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


class LSPChoice:
    """LSA-LSP's choice: linear sum assignment on the LSP costs (LSP with one robot).

    The committed subgoals are kept by :meth:`LearnedRule.lsp_choose` with the rule's
    ``commit_margin`` (by default none: :data:`LSA_LSP_COMMIT_MARGIN`).
    """

    def commit_margin(self, rule: LearnedRule, robots: int) -> float | None:
        """The rule's margin, whatever the team size."""
        return rule.commit_margin

    def choose(
        self, rule: LearnedRule, problem: AssignmentProblem, step: LSPStep, committed: np.ndarray
    ) -> np.ndarray:
        """The kept-subgoal column of each robot (-1: none)."""
        return rule.lsp_choose(step, committed, rule.commit_margin)
