"""Observation preprocessing for learning: what an RL policy sees of one robot.

The raw observation of ``office_v0`` / ``maze_v0`` holds the whole team map, the
full-size panorama and world coordinates. A policy shared by every robot (parameter
sharing) needs a fixed-size, robot-centred view instead. :class:`ObservationConfig`
says how it is made and :class:`RobotView` makes it:

- ``map``: ``uint8[5, S, S]``, an egocentric crop of the team map centred on the robot
  (``crop_cells`` wide, average-pooled by ``pool``) with channels free, occupied and
  unknown (fraction of the pooled block, times 255; outside the world counts as
  occupied), teammates and the goal (255 where one lies in the crop).
- ``panorama`` (when ``panorama=True``): ``uint8[3, h, w]``, the panorama shrunk by
  block averaging (``panorama_pool``), channels first.
- ``vector``: ``float32[D]``: the goal relative to the robot (metres over
  ``goal_scale_m``, clipped to +-4), its unit direction and ``log1p`` distance, the
  robot's heading (cos, sin), the ``teammates`` closest teammates relative to the
  robot (dx, dy, present), the legal-move mask and (``goal_progress=True``) what each
  move would do to the optimistic distance to the goal, by the ``progress`` rule:

  - ``"navigator"`` (the default): the navigation layer's own scores
    (:meth:`agents.navigation.Navigator.move_changes` toward the goal through unknown
    space): each move's change of the cost-to-go on the inflated field, then on the raw
    field, in step lengths (clipped to +-1.5; 1.5 for forbidden or unreachable moves,
    0 for "stay"), then a one-hot of the move the navigation layer would take
    (:meth:`~agents.navigation.Navigator.action`): ``3 * num_actions`` values.
  - ``"cells"`` (policies trained before it): the change of the 8-connected optimistic
    distance between the cells the robot and each move's end point lie in:
    ``num_actions`` values.

The optimistic distance is the path length to the goal through every cell of the team
map not known to be occupied, computed from observations only (the team map and the
goal), once per step for the whole team. Without it, a reactive policy has to
rediscover shortest paths from the map crop, which PPO did not manage within this
machine's budget (the first maze policy stayed below a random walk's success rate).
The ``"cells"`` rule has local minima: the cell a 1.8-cell move lands in can be closer
on the grid while every legal move from the robot's real position leads away (a door
the moves cannot thread), so greedy descent of it reached the goal on only 35% of maze
and 30% of office validation maps 1500-1519, where descending the ``"navigator"``
scores (the optimistic planner's own rule) reached it on all of them. With it, the
policy can learn when to follow the optimistic route and when the map, panorama and
teammates say otherwise, which is the comparison the learned planners invite.

"The robot frame" is the robot's position with the world's axes: actions are world
headings (``2 pi a / num_headings``), panorama columns are world bearings, so rotating
the view by the robot's heading would only make the policy learn to rotate back.

Example:
    >>> from mrlsp_env import maze_v0
    >>> from mrlsp_env.maps import small_config
    >>> env = maze_v0.parallel_env(world_config=small_config("maze"), camera=False)
    >>> view = RobotView.from_env(env, ObservationConfig(panorama=False))
    >>> obs, _ = env.reset(seed=1000)
    >>> sorted(view.process(obs)["robot_0"])
    ['map', 'vector']
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from gymnasium import spaces

from agents.navigation import Navigator, Target
from agents.protocol import TaskInfo
from mrlsp_env import grid, sensing
from mrlsp_env.checks import check_int, check_number
from mrlsp_env.maps.common import check_positive_int

__all__ = ["MAP_CHANNELS", "ObservationConfig", "RobotView", "robot_index"]

#: Channels of the ``map`` entry, in order.
MAP_CHANNELS: tuple[str, ...] = ("free", "occupied", "unknown", "teammates", "goal")
_FREE, _OCCUPIED, _UNKNOWN = 0, 1, -1
#: The rules for the ``goal_progress`` entries (see the module doc).
PROGRESS_RULES = ("navigator", "cells")


def robot_index(agent: str) -> int:
    """The index ``i`` of agent ``"robot_i"``; ``ValueError`` for other names."""
    prefix, _, number = str(agent).rpartition("_")
    if prefix != "robot" or not number.isdigit():
        raise ValueError(f"agent names must be 'robot_<i>', got {agent!r}")
    return int(number)


@dataclass(frozen=True)
class ObservationConfig:
    """How :class:`RobotView` builds a robot's learning observation.

    Attributes:
        crop_cells: Side of the egocentric map crop [cells]; a multiple of ``pool``.
        pool: Average-pooling factor of the crop (``crop_cells / pool`` pixels a side).
        panorama: Include the shrunk panorama (the env must have ``camera=True``).
        panorama_pool: Block size of the panorama shrinking; must divide the camera's
            height and width.
        teammates: How many of the closest teammates the vector describes (absent ones
            are zeros with ``present = 0``).
        goal_scale_m: Scale of the relative positions in the vector [m].
        goal_progress: Add each move's change of the optimistic distance to the goal
            to the vector.
        progress: How that change is measured: ``"navigator"`` (the navigation
            layer's scores and its move) or ``"cells"`` (grid cells; policies trained
            before ``"navigator"`` existed, whose stored configs lack this key).
    """

    crop_cells: int = 96
    pool: int = 2
    panorama: bool = True
    panorama_pool: int = 4
    teammates: int = 2
    goal_scale_m: float = 50.0
    goal_progress: bool = True
    progress: str = "navigator"

    def __post_init__(self) -> None:
        """Check every field; raise ``TypeError``/``ValueError`` naming it."""
        check_positive_int("crop_cells", self.crop_cells)
        check_positive_int("pool", self.pool)
        if self.crop_cells % self.pool:
            raise ValueError(
                f"crop_cells ({self.crop_cells}) must be a multiple of pool ({self.pool})"
            )
        for name in ("panorama", "goal_progress"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} must be True or False, got {getattr(self, name)!r}")
        check_positive_int("panorama_pool", self.panorama_pool)
        check_int("teammates", self.teammates, 0)
        if self.progress not in PROGRESS_RULES:
            raise ValueError(
                f"progress must be one of {list(PROGRESS_RULES)}, got {self.progress!r}"
            )
        check_number("goal_scale_m", self.goal_scale_m, above=0, unit="m")

    @property
    def map_pixels(self) -> int:
        """Side of the pooled map crop [pixels]."""
        return self.crop_cells // self.pool

    def to_json(self) -> str:
        """The config as a JSON object (stored beside a trained policy)."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> ObservationConfig:
        """Read a config written by :meth:`to_json`; unknown keys raise ``ValueError``.

        A config without ``progress`` was written before that key existed, when the
        rule was ``"cells"``.
        """
        data = json.loads(text)
        known = {f.name for f in dataclasses.fields(cls)}
        if not isinstance(data, dict) or set(data) - known:
            raise ValueError(f"not an ObservationConfig: {text!r}; allowed keys {sorted(known)}")
        data.setdefault("progress", "cells")
        return cls(**data)


class RobotView:
    """Turns the env's raw observations into each robot's learning observation.

    Args:
        config: What to build.
        resolution_m: Cell size of the world [m].
        num_actions: Size of the env's action space (the mask length); the last action
            is "stay", the others headings ``2 pi a / (num_actions - 1)``.
        camera_shape: ``(height, width)`` of the env's panorama, or ``None`` when the
            camera is off (then ``config.panorama`` must be False).
        step_cells: Length of one move [cells].
    """

    def __init__(
        self,
        config: ObservationConfig,
        resolution_m: float,
        num_actions: int,
        camera_shape: tuple[int, int] | None,
        step_cells: float = 1.8,
    ) -> None:
        """Check that the env can give what ``config`` asks for, and build the space."""
        self.config = config
        self.resolution_m = float(resolution_m)
        self.num_actions = int(num_actions)
        self.step_cells = float(step_cells)
        self._moves = sensing.move_offsets(self.step_cells, self.num_actions - 1)
        if config.panorama:
            if camera_shape is None:
                raise ValueError(
                    "ObservationConfig(panorama=True) needs the env's camera: create the "
                    "env with camera=True, or use ObservationConfig(panorama=False)"
                )
            h, w = camera_shape
            if h % config.panorama_pool or w % config.panorama_pool:
                raise ValueError(
                    f"panorama_pool ({config.panorama_pool}) must divide the camera size {h} x {w}"
                )
            self.panorama_shape: tuple[int, int] | None = (
                h // config.panorama_pool,
                w // config.panorama_pool,
            )
        else:
            self.panorama_shape = None
        progress = 0
        if config.goal_progress:
            progress = self.num_actions * (3 if config.progress == "navigator" else 1)
        # The navigation layer reads only the motion model of its task.
        self._navigator = Navigator(
            TaskInfo(
                agents=("robot_0",),
                num_headings=self.num_actions - 1,
                step_cells=self.step_cells,
                resolution_m=self.resolution_m,
                map_shape=(1, 1),
                num_robots=1,
                goal_radius_cells=0.0,
            )
        )
        self.vector_size = 7 + 3 * config.teammates + self.num_actions + progress
        self.observation_space = self._space()

    @classmethod
    def from_env(cls, env: Any, config: ObservationConfig | None = None) -> RobotView:
        """The view for an ``office_v0`` / ``maze_v0`` ``ParallelEnv`` (possibly wrapped)."""
        base = getattr(env, "unwrapped", env)
        cfg = base.cfg
        camera = (cfg.camera_height_px, cfg.camera_width_px) if cfg.camera else None
        return cls(
            config or ObservationConfig(),
            float(base.world_config.resolution_m),
            int(cfg.num_actions),
            camera,
            float(cfg.step_cells),
        )

    def _space(self) -> spaces.Dict:
        s = self.config.map_pixels
        entries: dict[str, spaces.Space] = {
            "map": spaces.Box(0, 255, (len(MAP_CHANNELS), s, s), np.uint8),
            "vector": spaces.Box(-5.0, 5.0, (self.vector_size,), np.float32),
        }
        if self.panorama_shape is not None:
            entries["panorama"] = spaces.Box(0, 255, (3, *self.panorama_shape), np.uint8)
        return spaces.Dict(entries)

    # ---- building -------------------------------------------------------------------

    def process(self, observations: Mapping[str, Mapping[str, np.ndarray]]) -> dict[str, dict]:
        """Every robot's learning observation, from one step's raw observations."""
        if not observations:
            return {}
        first = next(iter(observations.values()))
        known = first["map"]
        robots_xy = np.asarray(first["robots"], dtype=np.float64)
        goal_xy = np.asarray(first["goal"], dtype=np.float64)
        poses = [np.asarray(obs["pose"], dtype=np.float64)[:2] for obs in observations.values()]
        field = None
        if self.config.goal_progress and self.config.progress == "cells":
            field = self.goal_distances(known, goal_xy, poses)
        return {
            agent: self.process_one(obs, robot_index(agent), known, robots_xy, goal_xy, field)
            for agent, obs in observations.items()
        }

    def goal_distances(
        self, known: np.ndarray, goal_xy: np.ndarray, positions: Sequence[np.ndarray]
    ) -> dict[tuple[int, int], float]:
        """Optimistic goal distance [cells] of the cells that moves from ``positions`` reach.

        The cells are those :meth:`_progress` reads (each position's cell and its moves'
        cells inside the map), from one search that stops once they are final
        (:func:`mrlsp_env.grid.distances_at`): the same values as the whole field's.
        """
        rows, cols = known.shape
        cells = sorted(
            {
                cell
                for xy in positions
                for cell in self._progress_cells(xy)
                if self._inside(cell, rows, cols)
            }
        )
        values = grid.distances_at(known != _OCCUPIED, [self._cell(goal_xy)], cells)
        return dict(zip(cells, values.tolist(), strict=True))

    def _progress_cells(self, me: np.ndarray) -> list[tuple[int, int]]:
        """The cell of position ``me`` [m] and the cell each move lands in."""
        here_rc = np.array([me[1], me[0]]) / self.resolution_m
        moves = [
            (int(math.floor(here_rc[0] + dr)), int(math.floor(here_rc[1] + dc)))
            for dr, dc in self._moves
        ]
        return [self._cell(me), *moves]

    def process_one(
        self,
        obs: Mapping[str, np.ndarray],
        index: int,
        known: np.ndarray | None = None,
        robots_xy: np.ndarray | None = None,
        goal_xy: np.ndarray | None = None,
        field: Mapping[tuple[int, int], float] | None = None,
    ) -> dict[str, np.ndarray]:
        """The learning observation of robot ``index`` from its raw observation."""
        known = obs["map"] if known is None else known
        robots_xy = np.asarray(obs["robots"], np.float64) if robots_xy is None else robots_xy
        goal_xy = np.asarray(obs["goal"], np.float64) if goal_xy is None else goal_xy
        pose = np.asarray(obs["pose"], dtype=np.float64)
        me = pose[:2]
        mates_xy = np.delete(robots_xy, index, axis=0)
        vector = self._vector(pose, mates_xy, goal_xy, obs["action_mask"])
        if self.config.goal_progress and self.config.progress == "navigator":
            mask = np.asarray(obs["action_mask"])
            vector = np.concatenate([vector, self._navigator_progress(known, me, goal_xy, mask)])
        elif self.config.goal_progress:
            if field is None:
                field = self.goal_distances(known, goal_xy, [me])
            vector = np.concatenate([vector, self._progress(field, me)])
        out = {
            "map": self._map(known, me, mates_xy, goal_xy),
            "vector": vector,
        }
        if self.panorama_shape is not None:
            if "panorama" not in obs:
                raise ValueError("the observation has no 'panorama'; the env's camera is off")
            out["panorama"] = self._panorama(obs["panorama"])
        return out

    def _cell(self, xy: np.ndarray) -> tuple[int, int]:
        return int(math.floor(xy[1] / self.resolution_m)), int(
            math.floor(xy[0] / self.resolution_m)
        )

    def _map(
        self, known: np.ndarray, me: np.ndarray, mates_xy: np.ndarray, goal_xy: np.ndarray
    ) -> np.ndarray:
        cfg = self.config
        size, half = cfg.crop_cells, cfg.crop_cells // 2
        row, col = self._cell(me)
        top, left = row - half, col - half
        crop = np.full((size, size), _OCCUPIED, dtype=np.int8)
        rows, cols = known.shape
        r0, r1 = max(top, 0), min(top + size, rows)
        c0, c1 = max(left, 0), min(left + size, cols)
        if r0 < r1 and c0 < c1:
            crop[r0 - top : r1 - top, c0 - left : c1 - left] = known[r0:r1, c0:c1]
        p, s = cfg.pool, cfg.map_pixels
        out = np.zeros((len(MAP_CHANNELS), s, s), dtype=np.uint8)
        scale = 255.0 / (p * p)
        for channel, value in enumerate((_FREE, _OCCUPIED, _UNKNOWN)):
            counts = (crop == value).reshape(s, p, s, p).sum(axis=(1, 3))
            out[channel] = np.rint(counts * scale).astype(np.uint8)
        for channel, points in ((3, mates_xy), (4, goal_xy[None, :])):
            for xy in points:
                r, c = self._cell(xy)
                pr, pc = (r - top) // p, (c - left) // p
                if 0 <= pr < s and 0 <= pc < s:
                    out[channel, pr, pc] = 255
        return out

    def _vector(
        self, pose: np.ndarray, mates_xy: np.ndarray, goal_xy: np.ndarray, mask: np.ndarray
    ) -> np.ndarray:
        cfg = self.config
        me = pose[:2]
        rel = goal_xy - me
        dist = float(np.hypot(*rel))
        unit = rel / dist if dist > 0 else np.zeros(2)
        parts = [
            np.clip(rel / cfg.goal_scale_m, -4.0, 4.0),
            unit,
            [math.log1p(dist) / 5.0, math.cos(pose[2]), math.sin(pose[2])],
        ]
        mates = mates_xy - me
        order = np.argsort(np.hypot(mates[:, 0], mates[:, 1]), kind="stable")
        others = [mates[i] for i in order[: cfg.teammates]]
        for k in range(cfg.teammates):
            if k < len(others):
                parts.append([*np.clip(others[k] / cfg.goal_scale_m, -4.0, 4.0), 1.0])
            else:
                parts.append([0.0, 0.0, 0.0])
        parts.append(np.asarray(mask, dtype=np.float64))
        return np.concatenate([np.asarray(x, dtype=np.float64).ravel() for x in parts]).astype(
            np.float32
        )

    def _progress(self, field: Mapping[tuple[int, int], float], me: np.ndarray) -> np.ndarray:
        """Each move's change of the optimistic goal distance [steps]; 0 for "stay".

        ``field`` maps cells to their distance (from :meth:`goal_distances`); cells
        outside the map are absent and count as unreachable.
        """
        here_cell, *move_cells = self._progress_cells(me)
        here = field.get(here_cell, np.inf)
        out = np.full(self.num_actions, 0.0)
        for a, cell in enumerate(move_cells):
            there = field.get(cell, np.inf)
            if np.isfinite(there) and np.isfinite(here):
                out[a] = np.clip((there - here) / self.step_cells, -1.5, 1.5)
            else:
                out[a] = 1.5
        return out.astype(np.float32)

    def _navigator_progress(
        self, known: np.ndarray, me: np.ndarray, goal_xy: np.ndarray, mask: np.ndarray
    ) -> np.ndarray:
        """The navigation layer's move scores toward the goal and its move (module doc).

        Positions and the goal cell as :func:`agents.navigation.team_view` reads them, so
        the one-hot is the move the optimistic planner's navigation takes to the goal.
        """
        rows, cols = known.shape
        position = np.array([me[1], me[0]]) / self.resolution_m
        goal = np.floor(np.array([goal_xy[1], goal_xy[0]]) / self.resolution_m + 0.5)
        target = Target.goal(
            (int(np.clip(goal[0], 0, rows - 1)), int(np.clip(goal[1], 0, cols - 1))),
            through_unknown=True,
        )
        changes = self._navigator.move_changes(known, position, mask, target)
        scores = np.zeros((2, self.num_actions))
        scores[:, :-1] = np.where(
            np.isfinite(changes), np.clip(changes / self.step_cells, -1.5, 1.5), 1.5
        )
        hint = np.zeros(self.num_actions)
        hint[self._navigator.action(known, position, mask, target)] = 1.0
        return np.concatenate([scores.ravel(), hint]).astype(np.float32)

    @staticmethod
    def _inside(cell: tuple[int, int], rows: int, cols: int) -> bool:
        return 0 <= cell[0] < rows and 0 <= cell[1] < cols

    def _panorama(self, panorama: np.ndarray) -> np.ndarray:
        assert self.panorama_shape is not None
        h, w = self.panorama_shape
        p = self.config.panorama_pool
        if panorama.shape[:2] != (h * p, w * p):
            raise ValueError(
                f"panorama of shape {panorama.shape} does not match the camera "
                f"{h * p} x {w * p} this view was built for"
            )
        # INTER_AREA with an integer factor is the block mean (rounded), 20x faster
        # than numpy's mean over a reshaped view.
        small = cv2.resize(np.ascontiguousarray(panorama), (w, h), interpolation=cv2.INTER_AREA)
        return np.ascontiguousarray(small.transpose(2, 0, 1))
