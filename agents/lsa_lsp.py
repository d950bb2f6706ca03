"""LSA-LSP: learned subgoal properties, LSP costs, linear sum assignment (DESIGN.md section 6).

The learned multi-robot baseline of MR-LSP (Khanal and Stein, ICRA 2023, ref); with one
robot it is the Learning over Subgoals Planner (Stein et al., CoRL 2018).

Each step:

1. Every frontier the team has not seen before (a new cell set of the frontier tracker)
   is evaluated once by the robot closest to it: its panorama rolled to the subgoal and
   the subgoal and goal positions (:func:`agents.learning.features.subgoal_inputs`) go
   through the network, all new subgoals of the step in one batch. A frontier keeps its
   ``P_S``, ``R_S``, ``R_E`` while its cells are unchanged. A new frontier that merges
   several frontiers of the previous step (its lineage parents,
   :func:`agents.commitment.frontier_parents`) leads to the goal if any of them did, so
   it takes the properties of the parent with the highest ``P_S`` when that exceeds the
   network's estimate (the reference copies the nearest parent's properties only until
   the network has run; this rule keeps what the parents knew). ``R_E`` is at least
   ``min_exploration_cost`` (default two moves: one past the frontier and one back).
   A frontier with exactly one lineage parent continues it: its properties are
   ``view_weight`` (default :data:`~agents.learned.DEFAULT_VIEW_WEIGHT`, 0.3) of the new
   estimate plus the rest of the parent's, so one bad view cannot undo what the earlier
   views of that subgoal said (the reference takes the new estimate alone).
2. At most 12 subgoals are kept (:func:`agents.lsp.select_subgoals`: drop ``P_S = 0``,
   the robots' committed subgoals, the 2 with smallest ``d + d_goal`` over the team's
   closest robot, then by decreasing ``P_S``).
3. Cost matrix entry ``(i, s)`` = the LSP expected cost of the best ordering of the kept
   subgoals that begins with ``s``, from robot ``i`` (:func:`agents.lsp.lsp_costs`: one
   exact search per step for the whole team). When the kept subgoals' ``P_S`` sum to
   less than 1 they are scaled to sum to 1 for this search (the reference's
   low-probability correction; ``correct_low_prob=False`` turns it off).
4. Robots get distinct subgoals by linear sum assignment
   (:func:`agents.assignment.assign_distinct`). With ``commit_margin`` set (by default
   it is not: :data:`LSA_LSP_COMMIT_MARGIN`), each robot is committed to the frontier it
   was last sent to, followed through lineage (:class:`agents.commitment.Commitments`),
   and the team keeps those subgoals unless the best assignment is cheaper in total by
   more than ``commit_margin`` cells plus ``commit_fraction`` of its cost. One robot
   (LSP): costs within ``tie_tolerance`` of the least are ties, settled by the least
   distance (:func:`agents.commitment.lsp_choice`).
5. A limit-cycle watchdog (:class:`agents.commitment.LimitCycleWatchdog`) holds the
   targets while the team map is unchanged and a robot returns to a cell it left; the
   episode's ``planner_stats`` count how often (``watchdog_triggers``).

``tie_tolerance=None, lineage=False, min_exploration_cost=0, watchdog_window=None,
view_weight=1`` (and no ``commit_margin``) is the reference planner. The goal,
unreachable-frontier and blocking rules are those of every frontier planner
(:class:`agents.frontier_agent.FrontierPlanner`); the shared navigation layer drives. If
no subgoal has ``P_S > 0`` the step falls back to the optimistic cost
``d_i(s) + d_goal(s)``.

Structure: :class:`LSALSPAgent` is a :class:`~agents.frontier_agent.FrontierAgent` whose
assignment rule is an :class:`agents.learned.LearnedRule` with the
:class:`~agents.learned.LSPChoice`; MR-LSP differs only in that choice.
"""

from __future__ import annotations

from typing import Any

from agents.commitment import DEFAULT_COMMIT_FRACTION, DEFAULT_TIE_TOLERANCE
from agents.frontier_agent import FrontierAgent
from agents.learned import (
    DEFAULT_VIEW_WEIGHT,
    LSA_LSP_COMMIT_MARGIN,
    LearnedRule,
    LSPChoice,
    Weights,
)

__all__ = ["LSA_LSP_COMMIT_MARGIN", "LSALSPAgent"]


class LSALSPAgent(FrontierAgent):
    """Learned LSA baseline (LSP costs + linear sum assignment); LSP with one robot.

    See the module docstring. Its rule's settings and attributes (``last_props``,
    ``last_costs``, ``stats``, ...) are the agent's.

    Args:
        weights: ``"office"``/``"maze"`` (shipped weights), a checkpoint path, or ``None``
            to use the shipped weights of the task's ``world_kind``; a list of those: the
            mean of their estimates (:class:`agents.learning.estimator.EnsembleEstimator`).
        max_subgoals: Most subgoals in the LSP search (ref 12).
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
        inflated_frontiers: The reference planners' frontiers (default; ``False``: DESIGN.md's).
        frontier_grouping: Group them (default: not; see
            :class:`agents.frontier_agent.FrontierPlanner`).
        estimator: An estimator object to use instead of loading ``weights`` (tests).
        **settings: The other settings of :class:`~agents.learned.LearnedRule`
            (``correct_low_prob``, ``tie_tolerance``, ``commit_margin``,
            ``commit_fraction``, ``lineage``, ``min_exploration_cost``,
            ``watchdog_window``, ``reestimate_ratio``, ``p_logit_bias``, ``view_weight``).
    """

    name = "lsa_lsp"

    def __init__(
        self,
        weights: Weights = None,
        max_subgoals: int = 12,
        inflation_radius_cells: float = 1.0,
        inflated_frontiers: bool = True,
        frontier_grouping: bool = False,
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
        view_weight: float = DEFAULT_VIEW_WEIGHT,
    ) -> None:
        """Build the learned rule with LSA-LSP's choice."""
        rule = LearnedRule.from_arguments(LSPChoice(), type(self).__name__, locals())
        super().__init__(
            rule,
            inflation_radius_cells,
            inflated_frontiers=inflated_frontiers,
            frontier_grouping=frontier_grouping,
        )
