"""The navigation layer every planner shares: drive each robot to its chosen target.

A planner decides *where* each robot should go (a frontier's cells, or the goal); this
layer decides *how*, one motion primitive at a time (DESIGN.md section 6, "Navigation
toward a subgoal"):

1. Build the cost-to-go field to the target cells (:func:`mrlsp_env.grid.distance_field`
   from the targets, 8-connected, in cells) on the *inflated* observed map: known
   occupied cells grown by :data:`INFLATION_RADIUS_CELLS`; unknown cells are blocked
   except the targets themselves (so every other frontier is blocked too). With
   ``through_unknown=True`` unknown cells are traversable (the optimistic assumption).
2. Score every move the observation's ``action_mask`` allows by the cost-to-go at its
   end point, read off the field with sub-cell precision: the least
   ``field[q] + |end - q|`` over the 3 x 3 cells ``q`` around the end point's cell.
3. Take the move with the least score if it is strictly below the score of the robot's
   own position; ties go to the lowest action index.

Fallbacks, in order: if the robot sits inside the inflation (its own score is ``inf``)
or no allowed move reduces the inflated cost-to-go, use the un-inflated field; if no
move reduces that either, the robot stays. Every move therefore strictly descends one
fixed field while the map is unchanged, so a robot cannot cycle on an unchanged map;
staying happens only next to a target (the next scan reveals the frontier or the
goal is reached) or when the target is unreachable.

Fields are cached per map: robots that share a target in one step share one field, and
the oracle's field on the static true map is computed once per episode.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from agents.protocol import TaskInfo
from mrlsp_env import grid, sensing
from mrlsp_env.maps.world import FREE, OCCUPIED

__all__ = [
    "INFLATION_RADIUS_CELLS",
    "Navigator",
    "Target",
    "TeamView",
    "goal_seen",
    "team_view",
]

#: Radius by which known obstacles are grown before planning [cells]. One cell keeps
#: paths off walls (a 1.8-cell move from a cell next to a wall may graze its corner)
#: while leaving the small test worlds' 3-cell doors passable.
INFLATION_RADIUS_CELLS = 1.0

_OFFSETS = np.array([(dr, dc) for dr in (-1, 0, 1) for dc in (-1, 0, 1)], dtype=np.int64)
_OFFSET_LENGTHS = np.hypot(_OFFSETS[:, 0], _OFFSETS[:, 1])
_PROGRESS_EPS = 1e-9


@dataclass(frozen=True)
class Target:
    """Where a robot should go.

    Attributes:
        cells: ``int64[k, 2]`` target cells ``(row, col)`` (a frontier's cells, or the
            goal cell).
        through_unknown: Plan through unknown cells as if free (the optimistic
            assumption); otherwise unknown cells other than the targets block.
        frontier_id: The frontier's id, or ``None`` for the goal.
    """

    cells: np.ndarray
    through_unknown: bool = False
    frontier_id: int | None = None

    @classmethod
    def goal(cls, goal_cell: tuple[int, int], through_unknown: bool) -> Target:
        """The goal cell as a target."""
        return cls(np.array([goal_cell], dtype=np.int64), through_unknown, None)


@dataclass(frozen=True)
class TeamView:
    """The team state read off one step's observations, in cells.

    Attributes:
        known: ``int8[rows, cols]`` the team map (-1 unknown, 0 free, 1 occupied).
        agents: Agents that act this step, in robot-index order.
        positions: ``float64[k, 2]`` their positions ``(row, col)`` [cells].
        cells: ``int64[k, 2]`` the cells that hold them.
        masks: ``int8[k, num_headings + 1]`` their action masks.
        goal_cell: ``(row, col)`` of the goal.
    """

    known: np.ndarray
    agents: tuple[str, ...]
    positions: np.ndarray
    cells: np.ndarray
    masks: np.ndarray
    goal_cell: tuple[int, int]


def team_view(observations: Mapping[str, Mapping[str, np.ndarray]], task: TaskInfo) -> TeamView:
    """Read the team state from observations: ``(row, col) = (y, x) / resolution_m``.

    Args:
        observations: ``{agent: observation}`` for the agents that act this step.
        task: The task description.

    Raises:
        ValueError: no observations, or an agent the task does not know.
    """
    if not observations:
        raise ValueError("act() needs at least one observation")
    unknown = sorted(set(observations) - set(task.agents))
    if unknown:
        raise ValueError(f"unknown agents {unknown}; the task's agents are {list(task.agents)}")
    agents = tuple(a for a in task.agents if a in observations)
    first = observations[agents[0]]
    res = task.resolution_m
    poses = np.array([observations[a]["pose"][:2] for a in agents], dtype=np.float64)
    positions = poses[:, ::-1] / res
    rows, cols = task.map_shape
    cells = np.floor(positions + 0.5).astype(np.int64)
    cells[:, 0] = cells[:, 0].clip(0, rows - 1)
    cells[:, 1] = cells[:, 1].clip(0, cols - 1)
    goal_x, goal_y = (float(v) for v in first["goal"])
    goal_cell = (
        int(np.clip(np.floor(goal_y / res + 0.5), 0, rows - 1)),
        int(np.clip(np.floor(goal_x / res + 0.5), 0, cols - 1)),
    )
    masks = np.array([observations[a]["action_mask"] for a in agents], dtype=np.int8)
    return TeamView(np.asarray(first["map"]), agents, positions, cells, masks, goal_cell)


class Navigator:
    """Cost-to-go fields and greedy descent; see the module docstring for the rules.

    Args:
        task: The task description (motion model and map size).
        inflation_radius_cells: Radius by which known obstacles are grown [cells].
    """

    def __init__(
        self, task: TaskInfo, inflation_radius_cells: float = INFLATION_RADIUS_CELLS
    ) -> None:
        """Precompute the end-point offsets of the moves."""
        self.task = task
        self.inflation_radius_cells = float(inflation_radius_cells)
        self._steps = sensing.move_offsets(task.step_cells, task.num_headings)
        self._map: np.ndarray | None = None
        self._inflated: np.ndarray | None = None
        self._fields: dict[tuple[bytes, bool], tuple[np.ndarray, np.ndarray]] = {}

    def fields(self, plan_map: np.ndarray, target: Target) -> tuple[np.ndarray, np.ndarray]:
        """Return the ``(inflated, raw)`` cost-to-go fields [cells] to ``target``.

        Args:
            plan_map: ``int8[rows, cols]`` map to plan on (the team map, or the true map
                for the oracle). Fields are cached until a different array is passed.
            target: The target cells and whether unknown space counts as free.
        """
        if plan_map is not self._map:
            self._map = plan_map
            self._inflated = grid.inflate(plan_map == OCCUPIED, self.inflation_radius_cells)
            self._fields = {}
        cells = np.ascontiguousarray(target.cells, dtype=np.int64)
        key = (cells.tobytes(), target.through_unknown)
        cached = self._fields.get(key)
        if cached is None:
            free = plan_map != OCCUPIED if target.through_unknown else plan_map == FREE
            inflated = grid.distance_field(free & ~self._inflated, cells)
            raw = grid.distance_field(free, cells)
            cached = self._fields[key] = (inflated, raw)
        return cached

    def point_costs(self, field: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Cost-to-go [cells] of real ``(row, col)`` points: least ``field[q] + |p - q|``.

        ``q`` ranges over the 3 x 3 cells around each point's cell; ``inf`` when all
        are unreachable or outside the grid.
        """
        rows, cols = field.shape
        centre = np.floor(points + 0.5).astype(np.int64)
        q = centre[:, None, :] + _OFFSETS[None, :, :]
        inside = (q[..., 0] >= 0) & (q[..., 0] < rows) & (q[..., 1] >= 0) & (q[..., 1] < cols)
        qr = q[..., 0].clip(0, rows - 1)
        qc = q[..., 1].clip(0, cols - 1)
        offset = np.hypot(points[:, None, 0] - qr, points[:, None, 1] - qc)
        values = np.where(inside, field[qr, qc] + offset, np.inf)
        return values.min(axis=1)

    def action(
        self, plan_map: np.ndarray, position: np.ndarray, mask: np.ndarray, target: Target
    ) -> int:
        """Return the allowed move that most reduces the cost-to-go to ``target``.

        Args:
            plan_map: ``int8[rows, cols]`` map to plan on.
            position: ``float64[2]`` the robot's ``(row, col)`` [cells].
            mask: ``int8[num_headings + 1]`` the observation's action mask.
            target: Where to go.

        Returns:
            An action in ``[0, num_headings]``; ``num_headings`` (stay) when no allowed
            move reduces the cost-to-go on either field.
        """
        allowed = np.flatnonzero(np.asarray(mask[: self.task.num_headings]) > 0)
        if allowed.size == 0:
            return self.task.stay_action
        here = np.asarray(position, dtype=np.float64)[None, :]
        ends = here + self._steps[allowed]
        for field in self.fields(plan_map, target):
            current = self.point_costs(field, here)[0]
            if not np.isfinite(current):
                continue
            scores = self.point_costs(field, ends)
            best = int(np.argmin(scores))  # first minimum: the lowest action index
            if scores[best] < current - _PROGRESS_EPS:
                return int(allowed[best])
        return self.task.stay_action

    def move_changes(
        self, plan_map: np.ndarray, position: np.ndarray, mask: np.ndarray, target: Target
    ) -> np.ndarray:
        """Each move's change of the cost-to-go to ``target`` on both fields [cells].

        The quantities :meth:`action` compares: row 0 the inflated field, row 1 the raw
        one; column ``a`` is the score of move ``a``'s end point less the robot's own
        score. ``inf`` where the mask forbids the move, its end is unreachable, or the
        robot's own score on that field is ``inf``.

        Returns:
            ``float64[2, num_headings]``.
        """
        out = np.full((2, self.task.num_headings), np.inf)
        allowed = np.flatnonzero(np.asarray(mask[: self.task.num_headings]) > 0)
        if allowed.size == 0:
            return out
        here = np.asarray(position, dtype=np.float64)[None, :]
        ends = here + self._steps[allowed]
        for k, field in enumerate(self.fields(plan_map, target)):
            current = self.point_costs(field, here)[0]
            if np.isfinite(current):
                out[k, allowed] = self.point_costs(field, ends) - current
        return out

    def drive(
        self, view: TeamView, targets: Sequence[Target], plan_map: np.ndarray | None = None
    ) -> dict[str, int]:
        """Return ``{agent: action}`` driving each robot of ``view`` to its target.

        Args:
            view: The team state.
            targets: One target per agent of ``view``, in the same order.
            plan_map: Map to plan on; the team map by default.
        """
        plan = view.known if plan_map is None else plan_map
        return {
            agent: self.action(plan, view.positions[k], view.masks[k], targets[k])
            for k, agent in enumerate(view.agents)
        }


def goal_seen(navigator: Navigator, view: TeamView) -> bool:
    """Whether the goal is known free and some robot reaches it through known free cells."""
    row, col = view.goal_cell
    if view.known[row, col] != FREE:
        return False
    _, raw = navigator.fields(view.known, Target.goal(view.goal_cell, through_unknown=False))
    return bool(np.isfinite(raw[view.cells[:, 0], view.cells[:, 1]]).any())
