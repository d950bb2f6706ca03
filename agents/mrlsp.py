"""MR-LSP: the multi-robot Learning over Subgoals Planner (Khanal and Stein, ICRA 2023).

DESIGN.md section 6. Each step, on top of the learned planners' shared work
(:class:`agents.learned.LearnedRule`: properties of new subgoals from the closest robot's
panorama, the 12-subgoal selection and every robot's LSP costs), :class:`MRLSPChoice`
chooses the subgoals:

1. At most 7 subgoals (ref): each robot's LSP top 7 (by the cost of the best ordering
   that begins with the subgoal), interleaved by rank (robot 0's best, robot 1's best,
   ..., robot 0's second, ...), skipping repeats.
   The robots' committed subgoals (followed through frontier lineage) come first.
2. PO-UCT over the MR-LSP model (:func:`agents.mrlsp_search.plan`, Rust core): 15,000
   samples, exploration constant 500 cells, seeded per step from the episode seed. The
   planned subgoals' ``P_S`` get the low-probability correction (scaled to sum to 1
   when they sum to less).
3. The joint action, from the root's per-action means
   (:func:`agents.commitment.choose_root_action`): the committed subgoals are kept if
   the best action that keeps them is within ``commit_margin`` cells plus
   ``commit_fraction`` of the best mean of it;
   otherwise the actions within ``tie_tolerance`` of the best mean are ties, settled by
   the least total distance. (``tie_tolerance=None, commit_margin=None``: the most
   visited action, as the reference.)
4. A newly chosen plan's subgoals are re-assigned to the robots by linear sum assignment
   on ``d_i(s) + d_goal(s)`` (ref); a kept plan keeps its robots. Robots the search left
   idle get the optimistic choice.

With one robot MR-LSP is LSP (ref): the robot's subgoal comes from the exact LSP costs
of the kept subgoals, by the same rule and default commitment as LSA-LSP's
(:meth:`agents.learned.LearnedRule.lsp_choose`,
:data:`agents.learned.LSA_LSP_COMMIT_MARGIN`), so both make the same decisions;
``commit_margin`` and ``commit_fraction`` are for the joint decisions of 2 or more robots.

The goal rule ("drive to the goal once it is seen") and blocking come from
:class:`agents.frontier_agent.FrontierPlanner`. The 100,000-sample variant (the paper's
remedy for its 3-robot office run) is the registry entry ``mrlsp_100k``:
``MRLSPAgent(samples=100_000)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.assignment import assign_distinct, bounded_assignment
from agents.commitment import (
    DEFAULT_COMMIT_FRACTION,
    DEFAULT_COMMIT_MARGIN,
    DEFAULT_TIE_TOLERANCE,
    choose_root_action,
)
from agents.frontier_agent import AssignmentProblem, FrontierAgent
from agents.learned import (
    DEFAULT_VIEW_WEIGHT,
    LSA_LSP_COMMIT_MARGIN,
    LearnedRule,
    LSPStep,
    Weights,
)
from agents.mrlsp_search import DEFAULT_EXPLORATION, DEFAULT_SAMPLES, plan
from mrlsp_env.checks import check_int

__all__ = ["MRLSPAgent", "MRLSPChoice", "interleave_top"]


def interleave_top(cost: np.ndarray, limit: int) -> np.ndarray:
    """Each robot's subgoals by increasing cost, interleaved by rank, repeats skipped.

    Args:
        cost: ``float64[n, k]`` robot-by-subgoal costs (``inf``: unusable).
        limit: Most subgoals returned.

    Returns:
        ``int64[<= limit]`` subgoal columns in the interleaved order (finite costs only).
    """
    cost = np.asarray(cost, dtype=np.float64)
    n, k = cost.shape
    order = np.argsort(cost, axis=1, kind="stable")
    chosen: list[int] = []
    for rank in range(k):
        for i in range(n):
            s = int(order[i, rank])
            if np.isfinite(cost[i, s]) and s not in chosen:
                chosen.append(s)
                if len(chosen) == limit:
                    return np.array(chosen, dtype=np.int64)
    return np.array(chosen, dtype=np.int64)


class MRLSPChoice:
    """MR-LSP's choice of subgoals: PO-UCT over joint assignments (LSP with one robot).

    Args:
        samples: PO-UCT samples per step.
        exploration: UCB exploration constant [cells].
        max_planning_subgoals: Subgoals the search plans over.

    Attributes:
        last_decision: The last :class:`~agents.mrlsp_search.MRLSPDecision` (``None``
            before the first search).
        last_step: The last step's :class:`~agents.learned.LSPStep`.
        last_picked: Its columns the search planned over (the interleaved top 7).
    """

    def __init__(
        self,
        samples: int = DEFAULT_SAMPLES,
        exploration: float = DEFAULT_EXPLORATION,
        max_planning_subgoals: int = 7,
    ) -> None:
        """Check and store the settings."""
        check_int("samples", samples, 1)
        check_int("max_planning_subgoals", max_planning_subgoals, 1)
        self.samples = samples
        self.exploration = float(exploration)
        self.max_planning_subgoals = max_planning_subgoals
        self.last_decision: Any = None
        self.last_step: LSPStep | None = None
        self.last_picked = np.zeros(0, dtype=np.int64)

    def commit_margin(self, rule: LearnedRule, robots: int) -> float | None:
        """MR-LSP's margin for joint decisions; one robot keeps LSA-LSP's (none)."""
        return LSA_LSP_COMMIT_MARGIN if robots == 1 else rule.commit_margin

    def choose(
        self, rule: LearnedRule, problem: AssignmentProblem, step: LSPStep, committed: np.ndarray
    ) -> np.ndarray:
        """The kept-subgoal column of each robot (-1: none)."""
        n = step.cost.shape[0]
        if n == 1:
            # One robot: MR-LSP is LSP (ref): LSA-LSP's rule and default commitment on
            # the exact LSP costs; MR-LSP's own margin is for its joint decisions.
            self.last_step, self.last_picked = step, np.zeros(0, dtype=np.int64)
            return rule.lsp_choose(step, committed, self.commit_margin(rule, 1))
        first = [int(c) for c in dict.fromkeys(committed.tolist()) if c >= 0]
        ranked = interleave_top(step.cost, step.cost.shape[1])
        picked = np.array(
            (first + [int(c) for c in ranked if int(c) not in first])[: self.max_planning_subgoals],
            dtype=np.int64,
        )
        self.last_step, self.last_picked = step, picked
        if picked.size == 0:
            return assign_distinct(step.to_frontier + step.to_goal[None, :])
        props = step.props.subset(picked)
        if rule.correct_low_prob:
            props = props.low_probability_corrected()
        seed = (rule.seed * 1_000_003 + problem.step) % (2**63)
        distance = step.to_frontier[:, picked]
        decision = plan(
            distance,
            step.to_goal[picked],
            step.between[np.ix_(picked, picked)],
            props,
            samples=self.samples,
            exploration=self.exploration,
            seed=seed,
        )
        self.last_decision = decision
        if not decision.root_actions:
            return assign_distinct(step.to_frontier + step.to_goal[None, :])
        position = {int(c): j for j, c in enumerate(picked)}
        index, kept = choose_root_action(
            decision.root_actions,
            decision.values,
            decision.visits,
            distance,
            [position.get(int(c), -1) for c in committed],
            rule.tie_tolerance,
            rule.commit_margin,
            rule.commit_fraction,
        )
        action = decision.root_actions[index]
        if kept:
            columns = np.array([int(picked[a]) if a >= 0 else -1 for a in action], dtype=np.int64)
            same = all(
                int(c) < 0 or int(c) == int(k) for c, k in zip(committed, columns, strict=True)
            )
            best = int(np.argmin(np.where(np.isfinite(decision.values), decision.values, np.inf)))
            rule.last_kept_commitment = same and index != best
            if (columns >= 0).all():
                return columns
        targets = [int(picked[a]) for a in action if a >= 0]
        if not targets:
            return assign_distinct(step.to_frontier + step.to_goal[None, :])
        # Re-assign the chosen subgoals (with repeats) by d_i(s) + d_goal(s).
        optimistic = step.to_frontier + step.to_goal[None, :]
        columns = np.full(n, -1, dtype=np.int64)
        cost = optimistic[:, targets]
        rows, cols, finite = bounded_assignment(cost)
        for r, c, good in zip(rows, cols, finite, strict=True):
            if good:
                columns[r] = targets[c]
        idle = columns < 0
        if idle.any():
            fallback = assign_distinct(optimistic)
            columns[idle] = fallback[idle]
        return columns


class MRLSPAgent(FrontierAgent):
    """Multi-robot LSP by PO-UCT over joint subgoal assignments.

    A :class:`~agents.frontier_agent.FrontierAgent` whose rule is a
    :class:`~agents.learned.LearnedRule` with the :class:`MRLSPChoice`; the rule's and
    the choice's settings and attributes (``last_decision``, ``stats``, ...) are the
    agent's.

    Args:
        weights: ``"office"``/``"maze"``, a checkpoint path, or ``None`` (the task's world);
            a list of those: the mean of their estimates (an ensemble, as LSA-LSP's).
        samples: PO-UCT samples per step (the paper's 15,000).
        exploration: UCB exploration constant [cells] (ref 500).
        max_planning_subgoals: Subgoals the search plans over (ref 7).
        max_subgoals: Subgoals of the LSP step that ranks them (ref 12).
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
        inflated_frontiers: The reference planners' frontiers (default; ``False``: DESIGN.md's).
        frontier_grouping: Group them (default: not; see
            :class:`agents.frontier_agent.FrontierPlanner`).
        estimator: An estimator object instead of loading ``weights`` (tests).
        correct_low_prob: The low-probability correction, for the LSP step and for the
            planned subgoals (their ``P_S`` scaled to sum to 1 when they sum to less).
        tie_tolerance: Tie width of the decision rule [cells] (``None``: most visited).
        commit_margin: Commitment margin [cells] (``None``: no commitment).
        commit_fraction: The part of the margin proportional to the best mean.
        lineage: Follow frontiers through merges and splits.
        min_exploration_cost: Floor on ``R_E`` [cells] (``None``: two moves).
        watchdog_window: Limit-cycle watchdog window [steps] (``None``: off).
        reestimate_ratio: Re-evaluate a frontier from a nearer view (``None``: never).
        p_logit_bias: Added to the network's ``P_S`` logit (0: none).
        view_weight: Weight of a continuing frontier's new estimate (1: the new one alone;
            default :data:`~agents.learned.DEFAULT_VIEW_WEIGHT`).
    """

    name = "mrlsp"

    def __init__(
        self,
        weights: Weights = None,
        samples: int = DEFAULT_SAMPLES,
        exploration: float = DEFAULT_EXPLORATION,
        max_planning_subgoals: int = 7,
        max_subgoals: int = 12,
        inflation_radius_cells: float = 1.0,
        inflated_frontiers: bool = True,
        frontier_grouping: bool = False,
        estimator: Any = None,
        correct_low_prob: bool = True,
        tie_tolerance: float | None = DEFAULT_TIE_TOLERANCE,
        commit_margin: float | None = DEFAULT_COMMIT_MARGIN,
        commit_fraction: float = DEFAULT_COMMIT_FRACTION,
        lineage: bool = True,
        min_exploration_cost: float | None = None,
        watchdog_window: int | None = 8,
        reestimate_ratio: float | None = None,
        p_logit_bias: float = 0.0,
        view_weight: float = DEFAULT_VIEW_WEIGHT,
    ) -> None:
        """Build the learned rule with MR-LSP's choice."""
        choice = MRLSPChoice(samples, exploration, max_planning_subgoals)
        rule = LearnedRule.from_arguments(choice, type(self).__name__, locals())
        super().__init__(
            rule,
            inflation_radius_cells,
            inflated_frontiers=inflated_frontiers,
            frontier_grouping=frontier_grouping,
        )
