"""MR-LSP expected cost and PO-UCT search over joint actions (Rust core).

Khanal and Stein, "Learning Augmented, Multi-Robot Long-Horizon Navigation in Partially
Mapped Environments" (ICRA 2023, eqs. 3-5); DESIGN.md section 6, "MR-LSP" and "MR-LSP
transition, precisely". A joint action gives each robot a subgoal (distinct ones while there
are enough; a robot with progress beyond an open or goal subgoal keeps it). The first robot
to reveal whether its subgoal leads to the goal (after ``d + min(R_S + d_goal, R_E)``) ends
the step; the outcome is success with probability ``P_S``. The expected cost of a joint
action is ``Q = D' + P_S V(success) + (1 - P_S) V(failure)`` with ``V = min Q``.

:func:`plan` estimates ``Q`` of every root action by PO-UCT (cost-minimising UCB, outcomes
drawn from a seeded generator, leaf value a lower bound) and returns the most visited one;
:func:`exact_value` evaluates the recursion exactly (small instances, the test oracle). With
one robot both equal LSP's expected cost (:func:`agents.lsp.lsp_costs`, paper footnote 2).
Reassigning the chosen subgoals among the robots (linear sum assignment) is the agent's job.
All costs and distances are in cells; a robot that reaches no candidate subgoal is idle
(subgoal ``-1``).

Example:
    DESIGN.md's worked example with one robot: a1 then a2 costs 48, a2 then a1 46.5.

    >>> import numpy as np
    >>> from agents.lsp import SubgoalProps
    >>> props = SubgoalProps([0.5, 0.5], [40.0, 10.0], [6.0, 30.0])
    >>> between = np.array([[0.0, 20.0], [20.0, 0.0]])
    >>> result = exact_value([[10.0, 15.0]], [0.0, 0.0], between, props)
    >>> result.cost, result.root_actions, result.values.tolist()
    (46.5, ((0,), (1,)), [48.0, 46.5])
    >>> plan([[10.0, 15.0]], [0.0, 0.0], between, props, samples=2000).action
    (1,)
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.lsp import SubgoalProps, _core_props, _count, _float_matrix
from mrlsp_env import _core
from mrlsp_env.checks import check_number

__all__ = [
    "DEFAULT_EXPLORATION",
    "DEFAULT_SAMPLES",
    "MAX_ROBOTS",
    "MAX_SUBGOALS",
    "MRLSPDecision",
    "MRLSPExact",
    "exact_value",
    "plan",
]

#: Most subgoals one planning call takes (the paper plans over 7).
MAX_SUBGOALS = 12

#: Most robots one planning call takes.
MAX_ROBOTS = 8

#: PO-UCT samples per planning call (the paper's 15,000).
DEFAULT_SAMPLES = 15_000

#: UCB exploration constant [cells] (the authors' 500).
DEFAULT_EXPLORATION = 500.0


@dataclasses.dataclass(frozen=True, eq=False)
class MRLSPDecision:
    """One PO-UCT planning call.

    Attributes:
        action: The chosen subgoal of each robot (``-1``: idle, it reaches no subgoal); all
            ``-1`` when there is nothing to do (no subgoals).
        root_actions: Every joint action at the root, in enumeration order.
        visits: ``int64[A]`` samples through each root action.
        values: ``float64[A]`` mean expected cost of each root action [cells]; ``inf`` for
            one never tried.
        num_nodes: Decision nodes the tree grew.
        tree_bytes: Memory the tree held [bytes].
    """

    action: tuple[int, ...]
    root_actions: tuple[tuple[int, ...], ...]
    visits: np.ndarray
    values: np.ndarray
    num_nodes: int
    tree_bytes: int


@dataclasses.dataclass(frozen=True, eq=False)
class MRLSPExact:
    """The exact MR-LSP expected costs of the root actions.

    Attributes:
        cost: Optimal expected cost ``min_a Q(root, a)`` [cells]; 0 when no action exists.
        root_actions: Every joint action at the root, in enumeration order.
        values: ``float64[A]`` exact ``Q(root, a)`` of each [cells].
    """

    cost: float
    root_actions: tuple[tuple[int, ...], ...]
    values: np.ndarray


def _inputs(
    robot_to_frontier: Any, frontier_to_goal: Any, frontier_to_frontier: Any, props: SubgoalProps
) -> tuple[np.ndarray, ...]:
    arrays = _core_props(props, frontier_to_goal)
    m = props.num_subgoals
    if m > MAX_SUBGOALS:
        raise ValueError(
            f"props has {m} subgoals but MR-LSP takes at most {MAX_SUBGOALS}; select fewer first"
        )
    between = _float_matrix("frontier_to_frontier", frontier_to_frontier, (m, m))
    robots = _float_matrix("robot_to_frontier", robot_to_frontier, (None, m))
    if not 1 <= robots.shape[0] <= MAX_ROBOTS:
        raise ValueError(
            f"robot_to_frontier must have 1 to {MAX_ROBOTS} rows (robots), got {robots.shape[0]}"
        )
    return (*arrays, between, robots)


def _actions(rows: np.ndarray) -> tuple[tuple[int, ...], ...]:
    return tuple(tuple(int(s) for s in row) for row in rows)


def plan(
    robot_to_frontier: np.ndarray | Sequence[Sequence[float]],
    frontier_to_goal: np.ndarray | Sequence[float],
    frontier_to_frontier: np.ndarray | Sequence[Sequence[float]],
    props: SubgoalProps,
    samples: int = DEFAULT_SAMPLES,
    exploration: float = DEFAULT_EXPLORATION,
    seed: int = 0,
) -> MRLSPDecision:
    """Choose a joint action by PO-UCT over the MR-LSP model.

    The chosen action is the most visited root action; among those within one visit of
    it, the one with the least total robot distance to its subgoals wins. The same inputs
    and seed give the same decision.

    Args:
        robot_to_frontier: ``float64[n, m]`` robot to subgoal distances [cells], ``inf``
            where unreachable; ``1 <= n <= MAX_ROBOTS``.
        frontier_to_goal: ``float64[m]`` subgoal to goal distances [cells], finite.
        frontier_to_frontier: ``float64[m, m]`` distances between subgoals [cells], ``inf``
            where unreachable; the diagonal is not read.
        props: The ``m <= MAX_SUBGOALS`` subgoals' ``P_S``, ``R_S`` and ``R_E``.
        samples: PO-UCT rollouts, ``>= 1``.
        exploration: UCB exploration constant [cells], finite and ``>= 0``.
        seed: Seed of the outcome generator, ``0 <= seed < 2**64``.

    Returns:
        The decision and the root's per-action statistics.

    Raises:
        TypeError: If an argument has the wrong type.
        ValueError: If a shape or value is wrong, or the root has too many joint actions.
    """
    arrays = _inputs(robot_to_frontier, frontier_to_goal, frontier_to_frontier, props)
    samples = _count("samples", samples, 1)
    seed = _count("seed", seed, 0)
    if seed >= 2**64:
        raise ValueError(f"seed must be < 2**64, got {seed}")
    exploration = check_number("exploration", exploration, 0, unit="cells")
    action, actions, visits, values, nodes, tree_bytes = _core.mrlsp_plan(
        *arrays, samples, float(exploration), seed
    )
    visits.flags.writeable = False
    values.flags.writeable = False
    return MRLSPDecision(
        action=tuple(int(s) for s in action),
        root_actions=_actions(actions),
        visits=visits,
        values=values,
        num_nodes=nodes,
        tree_bytes=tree_bytes,
    )


def exact_value(
    robot_to_frontier: np.ndarray | Sequence[Sequence[float]],
    frontier_to_goal: np.ndarray | Sequence[float],
    frontier_to_frontier: np.ndarray | Sequence[Sequence[float]],
    props: SubgoalProps,
) -> MRLSPExact:
    """Exact MR-LSP expected cost of every root action (paper eq. 5), for small instances.

    Args:
        robot_to_frontier: ``float64[n, m]`` robot to subgoal distances [cells], ``inf``
            where unreachable; ``1 <= n <= MAX_ROBOTS``.
        frontier_to_goal: ``float64[m]`` subgoal to goal distances [cells], finite.
        frontier_to_frontier: ``float64[m, m]`` distances between subgoals [cells], ``inf``
            where unreachable; the diagonal is not read.
        props: The ``m <= MAX_SUBGOALS`` subgoals' ``P_S``, ``R_S`` and ``R_E``.

    Returns:
        The optimal expected cost and ``Q`` of each root action.

    Raises:
        TypeError: If an argument has the wrong type.
        ValueError: If a shape or value is wrong, or the instance is too large to evaluate.
    """
    arrays = _inputs(robot_to_frontier, frontier_to_goal, frontier_to_frontier, props)
    cost, actions, values = _core.mrlsp_exact(*arrays)
    values.flags.writeable = False
    return MRLSPExact(cost=float(cost), root_actions=_actions(actions), values=values)
