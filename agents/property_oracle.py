"""Learned planners fed subgoal properties from the true map: what a perfect estimator buys.

A diagnostic, like the known-map oracle, not a planner to compare against: it reads the
true map. :class:`PropertyOracleAgent` is LSA-LSP or MR-LSP with some of the network's
``P_S``, ``R_S``, ``R_E`` replaced, every step, by the training labels of the same
frontiers (:func:`agents.learning.labels.subgoal_labels`, DESIGN.md section 7): ``P_S``
becomes 1 where the goal is reachable beyond the frontier and 0 elsewhere, ``R_S`` (on
feasible frontiers) the true extra cost, ``R_E`` (on the others) the true exploration
cost, labelled from the robot nearest the frontier as in the training data. Everything
else (lineage, the ``R_E`` floor, ties, commitment, the watchdog, the search) is the
planner's own, so the gap between a planner and its oracle is the part of its cost owed
to estimation error, and the oracle's remaining cost is owed to the planner.
``oracle_weight`` below 1 mixes label and estimate (an estimator part of the way to the
truth), which shows how the cost falls as the estimates improve.

Example:
    >>> from agents import make_agent
    >>> make_agent("lsa_lsp_oracle", oracle="P_S").uses_true_world
    True
"""

from __future__ import annotations

from typing import Any

import numpy as np

from agents.frontier_agent import AssignmentProblem, FrontierAgent
from agents.learning.labels import subgoal_labels
from agents.lsa_lsp import LSALSPAgent
from agents.lsp import SubgoalProps
from agents.mrlsp import MRLSPAgent
from agents.protocol import TaskInfo
from mrlsp_env.checks import check_number
from mrlsp_env.maps.world import World

__all__ = ["ORACLE_PROPERTIES", "PropertyOracleAgent", "TrueMapProperties", "parse_oracle"]

#: The properties an oracle can take from the true map, by the name ``oracle=`` uses.
ORACLE_PROPERTIES = ("P_S", "R_S", "R_E")

_BASES = {"lsa_lsp": LSALSPAgent, "mrlsp": MRLSPAgent}


def parse_oracle(oracle: str) -> frozenset[str]:
    """``"all"`` or names of :data:`ORACLE_PROPERTIES` joined by ``+`` -> the set of them.

    Raises:
        ValueError: an empty or unknown name.
    """
    if not isinstance(oracle, str):
        raise ValueError(f"oracle must be a string such as 'P_S' or 'P_S+R_E', got {oracle!r}")
    if oracle == "all":
        return frozenset(ORACLE_PROPERTIES)
    names = oracle.split("+")
    unknown = [n for n in names if n not in ORACLE_PROPERTIES]
    if unknown or not names:
        raise ValueError(
            f"oracle {oracle!r} names {unknown}; give 'all' or names of {ORACLE_PROPERTIES} "
            "joined by '+', e.g. 'P_S+R_E'"
        )
    return frozenset(names)


class TrueMapProperties:
    """``(problem, props) -> props`` with the chosen properties taken from the true map.

    Args:
        occupancy: ``int8[rows, cols]`` true map (0 free, 1 occupied).
        replace: Which of :data:`ORACLE_PROPERTIES` to take from the labels.
        weight: Weight of the label against the estimate in each replaced value (1: the
            label alone; 0.5: their mean, an estimator halfway to the truth).
    """

    def __init__(self, occupancy: np.ndarray, replace: frozenset[str], weight: float = 1.0) -> None:
        """Keep the map and the choice."""
        self.occupancy = np.asarray(occupancy)
        self.replace = frozenset(replace)
        self.weight = float(weight)

    def _mix(self, estimate: np.ndarray, label: np.ndarray) -> np.ndarray:
        return self.weight * label + (1.0 - self.weight) * estimate

    def __call__(self, problem: AssignmentProblem, props: SubgoalProps) -> SubgoalProps:
        """The labels of ``problem.frontiers`` where chosen, ``props`` elsewhere."""
        frontiers = problem.frontiers
        prob = np.array(props.prob_feasible, dtype=np.float64)
        success = np.array(props.success_cost, dtype=np.float64)
        exploration = np.array(props.exploration_cost, dtype=np.float64)
        if not len(frontiers):
            return SubgoalProps(prob, success, exploration)
        view = problem.view
        closest = np.argmin(problem.to_frontier, axis=0)
        for robot in sorted({int(r) for r in closest}):
            labels = subgoal_labels(
                self.occupancy, view.known, frontiers, view.cells[robot], view.goal_cell,
                problem.to_goal,
            )  # fmt: skip
            mine = np.flatnonzero(closest == robot)
            feasible = labels.prob_feasible[mine] > 0.5
            yes, no = mine[feasible], mine[~feasible]
            if "P_S" in self.replace:
                prob[mine] = self._mix(prob[mine], feasible.astype(np.float64))
            if "R_S" in self.replace:
                success[yes] = self._mix(success[yes], labels.success_cost[yes])
            if "R_E" in self.replace:
                exploration[no] = self._mix(exploration[no], labels.exploration_cost[no])
        return SubgoalProps(prob, success, exploration)


class PropertyOracleAgent(FrontierAgent):
    """LSA-LSP or MR-LSP with subgoal properties from the true map (a diagnostic).

    Args:
        planner: ``"lsa_lsp"`` or ``"mrlsp"``: the planner whose estimates are replaced.
        oracle: What the true map replaces: ``"all"`` (default) or names of
            :data:`ORACLE_PROPERTIES` joined by ``+`` (``"P_S"``, ``"P_S+R_E"``).
        oracle_weight: Weight of the true-map value against the network's, in ``(0, 1]``
            (1, default: the true value alone).
        **settings: The settings of the planner (``weights``, ``samples``, ...).

    Raises:
        ValueError: an unknown planner or oracle name, or ``oracle_weight`` outside
            ``(0, 1]``.
    """

    uses_true_world = True

    def __init__(
        self,
        planner: str = "lsa_lsp",
        oracle: str = "all",
        oracle_weight: float = 1.0,
        **settings: Any,
    ) -> None:
        """Build the planner and keep which properties to replace."""
        if planner not in _BASES:
            raise ValueError(f"planner must be one of {sorted(_BASES)}, got {planner!r}")
        check_number("oracle_weight", oracle_weight, maximum=1, above=0)
        self.replace = parse_oracle(oracle)
        self.oracle = oracle
        self.oracle_weight = float(oracle_weight)
        base = _BASES[planner](**settings)
        super().__init__(
            base.rule,
            base.inflation_radius_cells,
            name=f"{planner}_oracle",
            inflated_frontiers=base.inflated_frontiers,
            frontier_grouping=base.frontier_grouping,
        )

    def reset(self, task: TaskInfo, world: World | None = None, seed: int | None = None) -> None:
        """Start an episode on ``world`` (required: the labels come from the true map)."""
        if world is None:
            raise ValueError(
                f"{type(self).__name__} needs the true world: call reset(task, world=env.world)"
            )
        super().reset(task, None, seed)
        self.rule.property_source = TrueMapProperties(
            world.occupancy, self.replace, self.oracle_weight
        )
