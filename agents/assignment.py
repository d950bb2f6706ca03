"""Assigning robots to frontiers: one linear-sum-assignment helper and what builds on it.

Every planner that gives robots distinct subgoals uses these (DESIGN.md section 6):
:func:`bounded_assignment` is the one call of ``scipy.optimize.linear_sum_assignment``
(infinite entries, which scipy refuses, become a finite cost larger than any finite
assignment); :func:`assign_distinct` assigns every robot, repeating frontiers only when
there are fewer than robots; :func:`assign_around` keeps committed robots' columns and
assigns the rest; :func:`assignment_total` scores an assignment.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["assign_around", "assign_distinct", "assignment_total", "bounded_assignment"]


def bounded_assignment(
    cost: np.ndarray, big: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Linear sum assignment of ``cost``, with ``inf`` entries replaced by ``big``.

    Args:
        cost: ``float64[n, m]``, ``inf`` where a robot cannot use a column.
        big: The stand-in of an infinite entry; ``None``: twice the sum of the finite
            entries' magnitudes plus 1 (1 if there are none), so any assignment with fewer
            infinite entries costs less.

    Returns:
        ``(rows, cols, finite)``: scipy's assignment and whether each pair's entry is
        finite (the pairs to use).
    """
    cost = np.asarray(cost, dtype=np.float64)
    finite = np.isfinite(cost)
    if big is None:
        big = float(np.abs(cost[finite]).sum()) * 2.0 + 1.0 if finite.any() else 1.0
    rows, cols = linear_sum_assignment(np.where(finite, cost, big))
    return rows, cols, finite[rows, cols]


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
    # One stand-in for every round, from the whole matrix.
    big = float(np.abs(cost[finite]).sum()) * 2.0 + 1.0
    remaining = np.flatnonzero(finite.any(axis=1))
    while remaining.size:
        rows, cols, good = bounded_assignment(cost[remaining], big)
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


def assignment_total(cost: np.ndarray, columns: np.ndarray) -> float:
    """Total cost of an assignment; ``inf`` if a robot with a finite option has none."""
    total = 0.0
    for i, c in enumerate(columns):
        if c >= 0:
            total += float(cost[i, c])
        elif np.isfinite(cost[i]).any():
            return float("inf")
    return total


def assign_around(cost: np.ndarray, committed: np.ndarray) -> np.ndarray:
    """Committed robots keep their columns; the others are assigned among the rest.

    Args:
        cost: ``float64[n, m]`` robot-by-column costs.
        committed: ``int64[n]`` each robot's committed column (-1: none); a committed
            column with an infinite cost is dropped.
    """
    cost = np.asarray(cost, dtype=np.float64)
    out = np.where(
        (committed >= 0) & np.isfinite(cost[np.arange(len(committed)), np.maximum(committed, 0)]),
        committed,
        -1,
    )
    free_rows = np.flatnonzero(out < 0)
    if free_rows.size == 0:
        return out.astype(np.int64)
    taken = set(int(c) for c in out if c >= 0)
    rest = np.array([c for c in range(cost.shape[1]) if c not in taken], dtype=np.int64)
    if rest.size >= free_rows.size:
        sub = assign_distinct(cost[np.ix_(free_rows, rest)])
        out[free_rows] = np.where(sub >= 0, rest[np.maximum(sub, 0)], -1)
    else:
        sub = assign_distinct(cost[free_rows])
        out[free_rows] = sub
    return out.astype(np.int64)
