"""Learning over Subgoals Planner (LSP): expected cost of subgoal orderings (DESIGN.md section 6).

After Stein, Bradley and Roy, "Learning over Subgoals for Efficient Navigation of
Structured, Unknown Environments" (CoRL 2018, eq. 2). Each subgoal (frontier) ``s`` has
``P_S`` (``prob_feasible``: going through ``s`` reaches the goal), ``R_S`` (``success_cost``)
and ``R_E`` (``exploration_cost``), plus its distance to the goal ``d_goal``
(``frontier_to_goal``); the effective exploration cost is ``R_E' = min(R_S + d_goal, R_E)``.
Visiting subgoals in order ``s1, s2, ...`` from ``d(s1)`` away costs::

    C = d(s1) + T(s1) + (1 - P1) [d(s1, s2) + T(s2)] + (1 - P1)(1 - P2) [d(s2, s3) + T(s3)] + ...
    T(s) = P_S (R_S + d_goal) + (1 - P_S) R_E'

Term ``j`` is weighted by the probability that every earlier subgoal failed; once that is
below ``prob_cutoff`` the rest counts 0, and nothing is added after the last subgoal. All
costs and distances are in cells.

Which orderings the search considers: every term is non-negative, so an ordering allowed to
stop at will would always stop after one subgoal. An ordering therefore goes on while it
can: distinct subgoals, finite distances between consecutive ones, ending only when every
subgoal is visited, the remaining probability is below ``prob_cutoff``, or no unvisited
subgoal is reachable from the last one. With finite distances these are the permutations
of all subgoals, as in the paper.

:func:`lsp_costs` runs one exact search (dynamic programming over subsets in the Rust core,
``O(2^m m^2)``; at most :data:`MAX_SUBGOALS` subgoals) and returns, for every robot ``i``
and first subgoal ``s``, the least expected cost of an ordering that begins with ``s``:
``d_i(s) + W(s)``. LSP heads for the robot's cheapest column; LSA-LSP assigns the matrix.

Example:
    DESIGN.md's worked example: visiting a1 then a2 costs 48, a2 then a1 costs 46.5.

    >>> import numpy as np
    >>> props = SubgoalProps(
    ...     prob_feasible=[0.5, 0.5], success_cost=[40.0, 10.0], exploration_cost=[6.0, 30.0]
    ... )
    >>> between = np.array([[0.0, 20.0], [20.0, 0.0]])
    >>> ordering_cost([0, 1], 10.0, props, [0.0, 0.0], between)
    48.0
    >>> result = lsp_costs([[10.0, 15.0]], [0.0, 0.0], between, props)
    >>> result.cost.tolist(), result.orderings
    ([[48.0, 46.5]], ((1, 0),))
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from mrlsp_env import _core
from mrlsp_env.checks import check_int

__all__ = [
    "DEFAULT_PROB_CUTOFF",
    "MAX_SUBGOALS",
    "LSPResult",
    "SubgoalProps",
    "lsp_costs",
    "ordering_cost",
    "select_subgoals",
]

#: Most subgoals one search takes (its tables hold ``2^m * m`` entries).
MAX_SUBGOALS = 16

#: Remaining probability below which an ordering's further terms count 0.
DEFAULT_PROB_CUTOFF = 1e-12


def _float_vector(name: str, values: Any) -> np.ndarray:
    """``values`` as a read-only C-contiguous ``float64[m]`` copy, or raise naming it."""
    array = np.asarray(values)
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold real numbers, got dtype {array.dtype}")
    if array.ndim != 1:
        raise ValueError(f"{name} must be 1-D with one entry per subgoal, got shape {array.shape}")
    array = np.array(array, dtype=np.float64, order="C")
    array.flags.writeable = False
    return array


def _float_matrix(name: str, values: Any, shape: tuple[int | None, int]) -> np.ndarray:
    """``values`` as a C-contiguous ``float64`` matrix of ``shape`` (None: any rows)."""
    array = np.asarray(values)
    if array.dtype.kind not in "iuf":
        raise TypeError(f"{name} must hold real numbers, got dtype {array.dtype}")
    rows, cols = shape
    if array.ndim != 2 or array.shape[1] != cols or rows not in (None, array.shape[0]):
        want = f"({'n' if rows is None else rows}, {cols})"
        raise ValueError(
            f"{name} must have shape {want}, one column per subgoal, got {array.shape}"
        )
    return np.ascontiguousarray(array, dtype=np.float64)


def _count(name: str, value: Any, minimum: int) -> int:
    return check_int(name, value, minimum)


@dataclasses.dataclass(frozen=True, eq=False)
class SubgoalProps:
    """Properties of ``m`` subgoals, one entry each (read-only ``float64[m]`` arrays).

    Compares by identity (it holds arrays).

    Attributes:
        prob_feasible: ``P_S``, the probability that going through the subgoal reaches the
            goal, in ``[0, 1]``.
        success_cost: ``R_S``, expected cost beyond the subgoal on success [cells], finite
            and ``>= 0``.
        exploration_cost: ``R_E``, expected cost of exploring beyond the subgoal and coming
            back on failure [cells], finite and ``>= 0``.

    Raises:
        TypeError: If an array does not hold real numbers.
        ValueError: If an array is not 1-D, the lengths differ, or a value is out of range.
    """

    prob_feasible: np.ndarray
    success_cost: np.ndarray
    exploration_cost: np.ndarray

    def __post_init__(self) -> None:
        """Convert the arrays and check them."""
        for field in dataclasses.fields(self):
            value = _float_vector(field.name, getattr(self, field.name))
            object.__setattr__(self, field.name, value)
        m = self.prob_feasible.shape[0]
        for name in ("success_cost", "exploration_cost"):
            values = getattr(self, name)
            if values.shape[0] != m:
                raise ValueError(
                    f"{name} has {values.shape[0]} entries but prob_feasible has {m}; "
                    "give one per subgoal"
                )
            if not (np.isfinite(values).all() and (values >= 0).all()):
                raise ValueError(f"{name} must be finite and >= 0 [cells], got {values}")
        if not ((self.prob_feasible >= 0) & (self.prob_feasible <= 1)).all():
            raise ValueError(f"prob_feasible must be in [0, 1], got {self.prob_feasible}")

    @property
    def num_subgoals(self) -> int:
        """Number of subgoals ``m``."""
        return int(self.prob_feasible.shape[0])

    def low_probability_corrected(self) -> SubgoalProps:
        """These properties with ``P_S`` scaled to sum to 1 when they sum to less.

        The reference LSP's ``do_correct_low_prob`` (RAIL-group-software,
        ``lsp.core.get_best_expected_cost_and_frontier_list``): when the subgoals' ``P_S``
        sum to less than 1, the expected cost of an ordering is dominated by touring every
        subgoal and failing, and small changes of the estimates flip the choice. Scaling
        them to sum to 1 for the ordering search keeps the choice about where the goal
        most likely is. Returns ``self`` when the sum is at least 1 or is 0.
        """
        total = float(self.prob_feasible.sum())
        if total >= 1.0 or total <= 0.0:
            return self
        return SubgoalProps(
            np.minimum(self.prob_feasible / total, 1.0), self.success_cost, self.exploration_cost
        )

    def subset(self, indices: Sequence[int] | np.ndarray) -> SubgoalProps:
        """The properties of the subgoals ``indices``, in that order (e.g. a selection)."""
        index = np.asarray(indices, dtype=np.int64)
        return SubgoalProps(
            self.prob_feasible[index], self.success_cost[index], self.exploration_cost[index]
        )


@dataclasses.dataclass(frozen=True, eq=False)
class LSPResult:
    """One LSP search for a team of ``n`` robots over ``m`` subgoals.

    Attributes:
        cost: ``float64[n, m]``, robot ``i``'s least expected cost of an ordering that begins
            with subgoal ``s`` [cells]: ``robot_to_frontier[i, s] + tail[s]``; ``inf`` where
            the robot cannot reach ``s``.
        tail: ``float64[m]``, ``W(s)``: the same without the first leg [cells], always finite.
        orderings: Each robot's best ordering, the one through its cheapest first subgoal
            (ties go to the lowest index); ``()`` for a robot that reaches no subgoal.
    """

    cost: np.ndarray
    tail: np.ndarray
    orderings: tuple[tuple[int, ...], ...]


def _core_props(props: SubgoalProps, frontier_to_goal: Any) -> tuple[np.ndarray, ...]:
    if not isinstance(props, SubgoalProps):
        raise TypeError(f"props must be a SubgoalProps, got {type(props).__name__}")
    goal = _float_vector("frontier_to_goal", frontier_to_goal)
    if goal.shape[0] != props.num_subgoals:
        raise ValueError(
            f"frontier_to_goal has {goal.shape[0]} entries but props has "
            f"{props.num_subgoals} subgoals; give one per subgoal"
        )
    return props.prob_feasible, props.success_cost, props.exploration_cost, goal


def ordering_cost(
    order: Sequence[int] | np.ndarray,
    first_distance: float,
    props: SubgoalProps,
    frontier_to_goal: Sequence[float] | np.ndarray,
    frontier_to_frontier: np.ndarray,
    prob_cutoff: float = DEFAULT_PROB_CUTOFF,
) -> float:
    """LSP expected cost [cells] of visiting the subgoals ``order`` in turn.

    ``order`` may be any sequence of distinct subgoals (a prefix, or one that goes on past
    the cutoff, whose further subgoals count 0).

    Args:
        order: Distinct subgoal indices, in visiting order; empty costs 0.
        first_distance: Distance from the robot to ``order[0]`` [cells], ``inf`` if unreachable.
        props: The ``m`` subgoals' properties (``m <= MAX_SUBGOALS``).
        frontier_to_goal: ``float64[m]`` frontier to goal distances [cells], finite.
        frontier_to_frontier: ``float64[m, m]`` distances between subgoals [cells], ``inf``
            where unreachable; ``[a, b]`` is from ``a`` to ``b``; the diagonal is not read.
        prob_cutoff: Remaining probability below which further terms count 0, in ``[0, 1]``.

    Returns:
        The expected cost; ``inf`` if a step taken before the cutoff is unreachable.

    Raises:
        TypeError: If an argument has the wrong type.
        ValueError: If a shape or value is wrong, or a subgoal repeats.
        IndexError: If ``order`` names a subgoal outside ``[0, m)``.
    """
    arrays = _core_props(props, frontier_to_goal)
    m = props.num_subgoals
    between = _float_matrix("frontier_to_frontier", frontier_to_frontier, (m, m))
    index = np.asarray(order)
    if index.size == 0:
        index = np.zeros(0, dtype=np.int64)
    if index.dtype.kind not in "iu" or index.ndim != 1:
        raise TypeError(f"order must be a sequence of subgoal indices, got {order!r}")
    index = np.ascontiguousarray(index, dtype=np.int64)
    return _core.lsp_ordering_cost(
        index, float(first_distance), *arrays, between, float(prob_cutoff)
    )


def lsp_costs(
    robot_to_frontier: np.ndarray,
    frontier_to_goal: Sequence[float] | np.ndarray,
    frontier_to_frontier: np.ndarray,
    props: SubgoalProps,
    prob_cutoff: float = DEFAULT_PROB_CUTOFF,
) -> LSPResult:
    """One exact LSP search for the whole team: cost of every (robot, first subgoal) pair.

    Args:
        robot_to_frontier: ``float64[n, m]`` robot to frontier distances [cells], ``inf``
            where unreachable (one robot: ``d[None, :]``).
        frontier_to_goal: ``float64[m]`` frontier to goal distances [cells], finite.
        frontier_to_frontier: ``float64[m, m]`` distances between subgoals [cells], ``inf``
            where unreachable; ``[a, b]`` is from ``a`` to ``b``; the diagonal is not read.
        props: The ``m`` subgoals' properties (``m <= MAX_SUBGOALS``).
        prob_cutoff: Remaining probability below which further terms count 0, in ``[0, 1]``.

    Returns:
        The cost matrix, the tails and each robot's best ordering.

    Raises:
        TypeError: If an argument has the wrong type.
        ValueError: If a shape or value is wrong, or ``m > MAX_SUBGOALS``.
    """
    arrays = _core_props(props, frontier_to_goal)
    m = props.num_subgoals
    between = _float_matrix("frontier_to_frontier", frontier_to_frontier, (m, m))
    robots = _float_matrix("robot_to_frontier", robot_to_frontier, (None, m))
    cost, tail, padded = _core.lsp_costs(*arrays, between, robots, float(prob_cutoff))
    orderings = tuple(tuple(int(s) for s in row if s >= 0) for row in padded)
    cost.flags.writeable = False
    tail.flags.writeable = False
    return LSPResult(cost=cost, tail=tail, orderings=orderings)


def select_subgoals(
    prob_feasible: Sequence[float] | np.ndarray,
    first_distance: Sequence[float] | np.ndarray,
    frontier_to_goal: Sequence[float] | np.ndarray,
    max_subgoals: int = 12,
    num_cheapest: int = 2,
    required: Sequence[int] | np.ndarray = (),
) -> np.ndarray:
    """The subgoals LSP searches over (DESIGN.md section 6; the authors' rule).

    Subgoals with ``P_S <= 0`` are dropped; of the rest, the ``required`` ones (the robots'
    committed subgoals) are kept first, then the ``num_cheapest`` with the smallest
    ``first_distance + frontier_to_goal``, then the others by decreasing ``P_S`` until there
    are ``max_subgoals``. Ties go to the lower index. Unreachable subgoals (``inf``) count
    as the most expensive.

    Args:
        prob_feasible: ``float64[m]`` ``P_S`` of each subgoal, in ``[0, 1]``.
        first_distance: ``float64[m]`` distance from the robot to each subgoal [cells].
        frontier_to_goal: ``float64[m]`` distance from each subgoal to the goal [cells].
        max_subgoals: Most subgoals kept, ``>= 1``.
        num_cheapest: Subgoals kept for being cheap, ``0 <= num_cheapest <= max_subgoals``.
        required: Indices kept before the others (if ``P_S > 0``; at most
            ``max_subgoals`` of them count).

    Returns:
        ``int64[k]`` the kept subgoals' indices in increasing order, ``k <= max_subgoals``.

    Raises:
        TypeError: If an argument has the wrong type.
        ValueError: If a shape or value is wrong.
    """
    prob = _float_vector("prob_feasible", prob_feasible)
    first = _float_vector("first_distance", first_distance)
    goal = _float_vector("frontier_to_goal", frontier_to_goal)
    max_subgoals = _count("max_subgoals", max_subgoals, 1)
    num_cheapest = _count("num_cheapest", num_cheapest, 0)
    if num_cheapest > max_subgoals:
        raise ValueError(
            f"num_cheapest ({num_cheapest}) must not exceed max_subgoals ({max_subgoals})"
        )
    m = prob.shape[0]
    for name, values in (("first_distance", first), ("frontier_to_goal", goal)):
        if values.shape[0] != m:
            raise ValueError(
                f"{name} has {values.shape[0]} entries but prob_feasible has {m}; "
                "give one per subgoal"
            )
        if np.isnan(values).any() or (values < 0).any():
            raise ValueError(f"{name} must be >= 0 [cells] (inf: unreachable), got {values}")
    if np.isnan(prob).any() or (prob < 0).any() or (prob > 1).any():
        raise ValueError(f"prob_feasible must be in [0, 1], got {prob}")
    must = np.asarray(required, dtype=np.int64).reshape(-1)
    if ((must < 0) | (must >= m)).any():
        raise ValueError(f"required must hold subgoal indices in [0, {m}), got {must}")
    candidates = np.flatnonzero(prob > 0)
    must = np.array(
        [k for k in dict.fromkeys(must.tolist()) if prob[k] > 0][:max_subgoals], dtype=np.int64
    )
    # Stable sorts over increasing indices break ties by index.
    others = np.setdiff1d(candidates, must)
    by_cost = others[np.argsort((first + goal)[others], kind="stable")]
    cheapest = by_cost[: max(0, min(num_cheapest, max_subgoals - must.size))]
    rest = np.setdiff1d(others, cheapest)
    by_prob = rest[np.argsort(-prob[rest], kind="stable")]
    chosen = np.concatenate([must, cheapest, by_prob[: max_subgoals - must.size - cheapest.size]])
    return np.sort(chosen).astype(np.int64)
