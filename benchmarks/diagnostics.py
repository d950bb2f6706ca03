"""Per-episode diagnostics of how a team moved: reversals, cells visited, decision churn.

:class:`EpisodeTrace` watches an episode step by step from the robots' observed poses
(and, for frontier planners, their chosen frontiers) and sums up three numbers that show
a planner that hesitates or loops, which a cost alone hides:

- ``reversals``: moves that turn back, summed over robots: the angle between a robot's
  move and its previous move (standing still skipped) exceeds :data:`REVERSAL_DEG`.
- ``cells_visited``: distinct grid cells any robot stood on (each robot's cell is the one
  holding its pose). A team that revisits the same cells covers few for its steps.
- ``churn``: the fraction of decisions in which a robot's target changed from its
  previous one, over the steps where the planner reports targets
  (``last_assignment``: frontier id, or ``None`` for the goal); ``None`` for planners
  that report none. A frontier whose cells changed gets a new id; for planners that
  report frontier lineage (``last_parents``: ``{new id: parent ids}``) a move to a
  descendant of the previous target is the same target, not a change.

Example:
    >>> trace = EpisodeTrace(resolution_m=1.0)
    >>> for x in (0.0, 1.0, 2.0, 1.0):
    ...     trace.observe({"robot_0": {"pose": (x, 0.0, 0.0)}})
    >>> trace.summary()
    {'reversals': 1, 'cells_visited': 3, 'churn': None}
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

__all__ = ["REVERSAL_DEG", "EpisodeTrace"]

REVERSAL_DEG = 135.0
"""A move that turns by more than this from the robot's previous move is a reversal."""

_COS_REVERSAL = math.cos(math.radians(REVERSAL_DEG))
_NO_TARGET = object()


class EpisodeTrace:
    """Accumulates one episode's diagnostics (module docstring).

    Args:
        resolution_m: Cell size of the world [m], to map poses to cells.
    """

    def __init__(self, resolution_m: float) -> None:
        """Start an empty trace."""
        if not resolution_m > 0:
            raise ValueError(f"resolution_m must be positive, got {resolution_m!r}")
        self.resolution_m = float(resolution_m)
        self._position: dict[str, tuple[float, float]] = {}
        self._move: dict[str, tuple[float, float]] = {}
        self._target: dict[str, Any] = {}
        self._cells: set[tuple[int, int]] = set()
        self.reversals = 0
        self.decisions = 0
        self.changes = 0

    def observe(self, observations: Mapping[str, Mapping[str, Any]]) -> None:
        """Record the robots' poses of one step (robots missing from it are left out).

        Call it with the first observations after ``reset`` and after every step.
        """
        res = self.resolution_m
        for agent, obs in observations.items():
            x, y = float(obs["pose"][0]), float(obs["pose"][1])
            self._cells.add((int(round(y / res)), int(round(x / res))))
            previous = self._position.get(agent)
            self._position[agent] = (x, y)
            if previous is None:
                continue
            move = (x - previous[0], y - previous[1])
            length = math.hypot(*move)
            if length == 0.0:
                continue
            last = self._move.get(agent)
            if last is not None:
                cos = (move[0] * last[0] + move[1] * last[1]) / (length * math.hypot(*last))
                if cos < _COS_REVERSAL:
                    self.reversals += 1
            self._move[agent] = move

    def decide(self, planner: Any) -> None:
        """Record the targets ``planner`` chose in the :meth:`act` call just made.

        Reads its ``last_assignment`` (``{agent: target}``) and, if it has them, its
        ``last_parents`` (``{frontier id: parent ids}``); planners without targets are
        skipped.
        """
        targets = getattr(planner, "last_assignment", None)
        if not targets:
            return
        parents = getattr(planner, "last_parents", None) or {}
        for agent, target in dict(targets).items():
            previous = self._target.get(agent, _NO_TARGET)
            if previous is not _NO_TARGET:
                self.decisions += 1
                self.changes += previous != target and previous not in parents.get(target, ())
            self._target[agent] = target

    def summary(self) -> dict[str, Any]:
        """``{"reversals", "cells_visited", "churn"}`` of the steps seen so far."""
        churn = self.changes / self.decisions if self.decisions else None
        return {
            "reversals": self.reversals,
            "cells_visited": len(self._cells),
            "churn": churn,
        }
