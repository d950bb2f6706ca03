"""Holding a course: frontier lineage, near-tie decisions, commitment, limit-cycle watchdog.

The learned planners replan every step. Without the rules here a team flips between plans
whose expected costs differ by less than the estimates' noise, and every flip costs a
detour (issue 15's traces: up to 124 direction reversals in one episode). These are the
pieces, as pure functions and small state objects, that :mod:`agents.lsa_lsp` and
:mod:`agents.mrlsp` compose:

- **Lineage** (:func:`frontier_parents`). A frontier whose cells change gets a new id from
  the tracker. Its *parents* are the frontiers of the previous step that are gone now and
  lie within ``max_dist`` cells of it (least cell-to-cell distance; the reference's
  ``update_frontier_set(..., max_dist=2 m)``). A frontier with one parent continues it
  (it grew, shrank or split); one with several is a merge.
- **Near-tie decisions** (:func:`lsp_choice`, :func:`choose_root_action`). Options whose
  expected cost lies within ``tie_tolerance`` cells of the best are equivalent; among
  them the one with the least travel distance wins, then the lowest index.
- **Commitment**. Every robot remembers the frontier it was sent to. Followed through its
  lineage (:meth:`Commitments.resolve`), that frontier stays the robot's target unless
  the best new plan is cheaper than keeping it by more than
  ``commit_margin + commit_fraction * best`` cells (:func:`keep_threshold`; the
  fraction lets the margin grow with the cost, 0 by default).
- **Watchdog** (:class:`LimitCycleWatchdog`). If the team map has not changed for a
  while and a robot comes back to a cell it left, the planner is cycling between plans.
  The navigation layer cannot cycle on a fixed map and fixed targets (every move strictly
  descends one cost-to-go field), so the watchdog freezes the targets until the map
  changes, and counts each time it does. A non-zero count in an episode's
  ``planner_stats`` is a finding to look at, not a fix to rely on.

All distances and costs are in cells.
"""

from __future__ import annotations

import hashlib
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mrlsp_env.checks import check_int

__all__ = [
    "DEFAULT_COMMIT_FRACTION",
    "DEFAULT_COMMIT_MARGIN",
    "DEFAULT_TIE_TOLERANCE",
    "LINEAGE_MAX_DIST_M",
    "Commitments",
    "LimitCycleWatchdog",
    "choose_root_action",
    "frontier_parents",
    "keep_threshold",
    "lsp_choice",
]

#: Frontiers of consecutive steps closer than this are one lineage [m] (the reference's
#: ``max_dist = 2.0 / base_resolution`` cells).
LINEAGE_MAX_DIST_M = 2.0

#: Expected costs closer than this are a tie [cells].
DEFAULT_TIE_TOLERANCE = 1.0

#: MR-LSP's team leaves its committed subgoals only for a joint plan cheaper by more than
#: this plus :data:`DEFAULT_COMMIT_FRACTION` of the best plan's cost [cells]. Chosen on
#: validation maps 1500-1519 from 0 (none), 5, 15 and 40 cells
#: (``benchmarks/results/sweeps/commit_*``; LSA-LSP is best without commitment).
DEFAULT_COMMIT_MARGIN = 5.0

#: The part of the commitment margin that grows with the best plan's expected cost
#: (0.1 was worse than 0 for MR-LSP with 3 robots on validation maps 1500-1519).
DEFAULT_COMMIT_FRACTION = 0.0


def keep_threshold(best: float, commit_margin: float, commit_fraction: float) -> float:
    """Largest cost of keeping the committed plan that still keeps it [cells].

    ``best + commit_margin + commit_fraction * max(best, 0)``.
    """
    return best + commit_margin + commit_fraction * max(best, 0.0)


def _cells(frontier: Any) -> np.ndarray:
    return np.asarray(frontier.cells, dtype=np.float64).reshape(-1, 2)


def _least_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Least Euclidean distance between two cell sets [cells]."""
    if a.size == 0 or b.size == 0:
        return float("inf")
    diff = a[:, None, :] - b[None, :, :]
    return float(np.sqrt((diff**2).sum(axis=2).min()))


def frontier_parents(
    previous: Sequence[Any], current: Sequence[Any], max_dist: float
) -> dict[int, tuple[tuple[int, float], ...]]:
    """The parents of each new frontier: gone frontiers within ``max_dist`` cells of it.

    Args:
        previous: Last step's frontiers (objects with ``id`` and ``cells``).
        current: This step's frontiers.
        max_dist: Largest least cell-to-cell distance of a parent [cells].

    Returns:
        ``{new id: ((parent id, distance), ...)}`` nearest parent first (ties: lower id),
        for every frontier of ``current`` whose id is not in ``previous``; frontiers with
        no parent map to ``()``.
    """
    now = {int(f.id) for f in current}
    before = {int(f.id) for f in previous}
    gone = [(int(f.id), _cells(f)) for f in previous if int(f.id) not in now]
    parents: dict[int, tuple[tuple[int, float], ...]] = {}
    for frontier in current:
        fid = int(frontier.id)
        if fid in before:
            continue
        cells = _cells(frontier)
        near = [(gid, _least_distance(cells, gcells)) for gid, gcells in gone]
        near = [(gid, d) for gid, d in near if d <= max_dist]
        parents[fid] = tuple(sorted(near, key=lambda p: (p[1], p[0])))
    return parents


@dataclass
class Commitments:
    """Each robot's committed frontier id, followed through frontier lineage.

    Attributes:
        targets: ``{agent: frontier id}``; a robot without a commitment is absent.
    """

    targets: dict[str, int] = field(default_factory=dict)

    def resolve(
        self,
        agents: Sequence[str],
        candidate_ids: Sequence[int],
        parents: Mapping[int, Sequence[tuple[int, float]]],
        distance: np.ndarray | None = None,
    ) -> np.ndarray:
        """Each robot's committed candidate column (-1: none), following lineage.

        A committed frontier that is still a candidate stays. One that is gone passes to
        a new candidate that names it as a parent: of those (one if it grew or shrank,
        several if it split), the one nearest to the robot, which is the part of the
        frontier it was approaching (ties: lower column; without ``distance``, the
        child nearest to the old frontier). Two robots never resolve to one column: the
        later robot loses its commitment.

        Args:
            agents: The robots, in row order.
            candidate_ids: Frontier id of each candidate column.
            parents: :func:`frontier_parents` of this step.
            distance: ``float64[n, m]`` robot-to-candidate distances [cells], optional.

        Returns:
            ``int64[n]`` candidate columns.
        """
        column_of = {int(fid): k for k, fid in enumerate(candidate_ids)}
        out = np.full(len(agents), -1, dtype=np.int64)
        taken: set[int] = set()
        for row, agent in enumerate(agents):
            fid = self.targets.get(agent)
            if fid is None:
                continue
            col = column_of.get(int(fid), -1)
            if col < 0:
                near = None if distance is None else np.asarray(distance)[row]
                col = self._successor(int(fid), candidate_ids, parents, near)
            if col >= 0 and col not in taken:
                out[row] = col
                taken.add(col)
        return out

    @staticmethod
    def _successor(
        fid: int,
        candidate_ids: Sequence[int],
        parents: Mapping[int, Sequence[tuple[int, float]]],
        distance: np.ndarray | None,
    ) -> int:
        best: tuple[float, int] | None = None  # (robot's or lineage distance, col)
        for col, cid in enumerate(candidate_ids):
            for pid, dist in parents.get(int(cid), ()):
                if pid == fid:
                    key = (dist if distance is None else float(distance[col]), col)
                    if best is None or key < best:
                        best = key
        return -1 if best is None else best[1]

    def update(self, agents: Sequence[str], frontier_ids: Sequence[int | None]) -> None:
        """Commit each robot to the frontier it was just sent to (``None``: no commitment)."""
        self.targets = {
            agent: int(fid)
            for agent, fid in zip(agents, frontier_ids, strict=True)
            if fid is not None
        }


def lsp_choice(
    cost: np.ndarray,
    distance: np.ndarray,
    committed: int,
    tie_tolerance: float | None,
    commit_margin: float | None,
    commit_fraction: float = 0.0,
) -> tuple[int, bool]:
    """One robot's subgoal column: least expected cost, near-ties and commitment settled.

    Args:
        cost: ``float64[k]`` expected cost of heading first for each column [cells].
        distance: ``float64[k]`` the robot's distance to each [cells] (the tie-break).
        committed: The committed column, or -1.
        tie_tolerance: Costs within this of the least are ties [cells]; ``None``: the
            first least cost wins (the reference rule).
        commit_margin: Keep ``committed`` unless the least cost is lower by more than this
            plus ``commit_fraction`` of the least cost [cells]; ``None``: no commitment.
        commit_fraction: The part of the margin proportional to the least cost.

    Returns:
        ``(column, kept)``: the column (-1 when no cost is finite) and whether it is the
        committed one kept by the margin.
    """
    cost = np.asarray(cost, dtype=np.float64)
    finite = np.isfinite(cost)
    if not finite.any():
        return -1, False
    least = float(cost[finite].min())
    if (
        commit_margin is not None
        and committed >= 0
        and np.isfinite(cost[committed])
        and cost[committed] <= keep_threshold(least, commit_margin, commit_fraction)
    ):
        return int(committed), True
    if tie_tolerance is None:
        return int(np.flatnonzero(cost == least)[0]), False
    ties = np.flatnonzero(finite & (cost <= least + tie_tolerance))
    order = np.lexsort((ties, np.asarray(distance, dtype=np.float64)[ties]))
    return int(ties[order[0]]), False


def choose_root_action(
    root_actions: Sequence[Sequence[int]],
    values: np.ndarray,
    visits: np.ndarray,
    distance: np.ndarray,
    committed: Sequence[int],
    tie_tolerance: float | None,
    commit_margin: float | None,
    commit_fraction: float = 0.0,
    min_visit_fraction: float = 0.1,
) -> tuple[int, bool]:
    """Index of the root action to take, from PO-UCT's per-action means and visits.

    Only actions with at least ``min_visit_fraction`` of the most visited action's visits
    count (a rarely tried action's mean is noise). ``best`` is the least mean among them.

    1. Commitment: among the counted actions that give every committed robot its
       committed subgoal, the one with the least mean is kept if it is within
       ``commit_margin + commit_fraction * best`` of ``best``.
    2. Otherwise the counted actions within ``tie_tolerance`` of ``best`` are ties; the one
       with the least total robot-to-subgoal distance wins, then the lowest index.

    Args:
        root_actions: Each root action's subgoal per robot (-1: idle).
        values: ``float64[A]`` mean expected cost of each [cells] (``inf``: untried).
        visits: ``int64[A]`` samples through each.
        distance: ``float64[n, k]`` robot-to-subgoal distances [cells].
        committed: Committed subgoal per robot (-1: none).
        tie_tolerance: Tie width [cells]; ``None``: the most visited action (the reference
            rule), least distance among equally visited.
        commit_margin: Commitment margin [cells]; ``None``: no commitment.
        commit_fraction: The part of the margin proportional to ``best``.
        min_visit_fraction: Share of the most visits an action needs to count.

    Returns:
        ``(index, kept)``: the action's index and whether commitment chose it.
    """
    values = np.asarray(values, dtype=np.float64)
    visits = np.asarray(visits, dtype=np.float64)
    distance = np.asarray(distance, dtype=np.float64)
    actions = [tuple(int(s) for s in a) for a in root_actions]

    def travel(a: tuple[int, ...]) -> float:
        return float(sum(distance[i, s] for i, s in enumerate(a) if s >= 0))

    if tie_tolerance is None and commit_margin is None:
        most = visits.max()
        ties = [k for k in range(len(actions)) if visits[k] >= most - 1]
        return min(ties, key=lambda k: (travel(actions[k]), k)), False
    counted = np.flatnonzero(np.isfinite(values) & (visits >= min_visit_fraction * visits.max()))
    if counted.size == 0:
        counted = np.array([int(np.argmax(visits))])
    best = float(values[counted].min())
    want = [(i, int(s)) for i, s in enumerate(committed) if s >= 0]
    if commit_margin is not None and want:
        keep = [k for k in counted if all(actions[k][i] == s for i, s in want)]
        if keep:
            k = min(keep, key=lambda k: (values[k], travel(actions[k]), k))
            if values[k] <= keep_threshold(best, commit_margin, commit_fraction):
                return int(k), True
    width = 0.0 if tie_tolerance is None else tie_tolerance
    ties = [int(k) for k in counted if values[k] <= best + width]
    return min(ties, key=lambda k: (travel(actions[k]), k)), False


class LimitCycleWatchdog:
    """Detects a team cycling on an unchanged map, and holds its targets until it changes.

    Args:
        window: Steps of unchanged map after which a return to a cell counts [steps].

    Attributes:
        triggers: How often it froze the targets this episode.
        frozen: ``{agent: frontier id}`` held while the map is unchanged, or ``None``.
    """

    def __init__(self, window: int = 8) -> None:
        """Start with no history."""
        check_int("window", window, 2, unit="steps")
        self.window = window
        self.triggers = 0
        self.frozen: dict[str, int] | None = None
        self._map: bytes | None = None
        self._unchanged = 0
        self._cells: dict[str, deque[tuple[int, int]]] = {}

    def observe(self, known: np.ndarray, agents: Sequence[str], cells: np.ndarray) -> bool:
        """Record one step; return whether the targets should be frozen now.

        Args:
            known: The team map.
            agents: The robots, in row order.
            cells: ``int64[n, 2]`` their cells.
        """
        digest = hashlib.blake2b(np.ascontiguousarray(known).tobytes(), digest_size=16).digest()
        if digest != self._map:
            self._map = digest
            self._unchanged = 0
            self.frozen = None
            self._cells = {}
        else:
            self._unchanged += 1
        returned = False
        for agent, cell in zip(agents, cells, strict=True):
            here = (int(cell[0]), int(cell[1]))
            history = self._cells.setdefault(agent, deque(maxlen=4 * self.window))
            if history and history[-1] != here and here in list(history)[:-1]:
                returned = True
            history.append(here)
        return self.frozen is None and returned and self._unchanged >= self.window

    def freeze(self, targets: Mapping[str, int]) -> None:
        """Hold ``targets`` until the map changes; counts one trigger."""
        self.frozen = dict(targets)
        self.triggers += 1
