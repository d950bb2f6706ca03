"""The pure simulation model: initial state, transition, observation pieces, termination.

The environment and any planner that simulates the team use this one model, so their
dynamics cannot drift apart. A :class:`SimState` is an immutable value; the
:class:`Simulator` holds only settings and precomputed sensor tables, never episode
state.

Motion model (shared by every planner): a holonomic point robot with ``num_headings``
headings plus "stay". Action ``a < num_headings`` moves ``step_cells`` along bearing
``2 pi a / num_headings`` (from ``+x``, the column axis, towards ``+y``, the row axis);
the move is blocked, and the robot stays put, when the straight segment would touch a
cell that is not free in the true map. Robots do not collide with each other (ref).
Positions are float ``(row, col)`` in cells; the laser sits at the centre of the robot's
cell, the camera at the robot's exact position.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from mrlsp_env import grid, sensing
from mrlsp_env.envs.config import NavConfig
from mrlsp_env.maps.world import OCCUPIED, UNKNOWN, World


@lru_cache(maxsize=16)
def _laser(num_beams: int, range_cells: float) -> sensing.Laser:
    """One :class:`~mrlsp_env.sensing.Laser` per setting, shared by the models that use it.

    Building one precomputes its beams (a few ms); a laser is never modified, so the
    environments of a vector or a test suite can share it.
    """
    return sensing.Laser(num_beams, range_cells)


@dataclass(frozen=True, eq=False)
class SimState:
    """The team's state after some steps of an episode (arrays are read-only).

    Attributes:
        positions: ``float64[n, 2]`` robot positions ``(row, col)`` [cells].
        headings: ``float64[n]`` headings of the last move [rad].
        travelled_cells: ``float64[n]`` distance each robot has travelled [cells].
        known: ``int8[rows, cols]`` the team's shared map (-1 unknown, 0 free, 1 occupied).
        steps: Steps taken.
        first_arrival: Index of the first robot to reach the goal (lowest index on
            ties), or -1.
        cost_cells: Distance travelled by that robot when it arrived [cells]; ``nan``
            while no robot has arrived.
        failed: A robot travelled farther than ``max_distance_cells``.
    """

    positions: np.ndarray
    headings: np.ndarray
    travelled_cells: np.ndarray
    known: np.ndarray
    steps: int
    first_arrival: int
    cost_cells: float
    failed: bool

    def __post_init__(self) -> None:
        """Make the arrays read-only, so a state can be shared without copies."""
        for name in ("positions", "headings", "travelled_cells", "known"):
            getattr(self, name).flags.writeable = False

    @property
    def cells(self) -> np.ndarray:
        """``int64[n, 2]`` the cell ``(row, col)`` that holds each robot."""
        return np.floor(self.positions + 0.5).astype(np.int64)

    @property
    def reached_goal(self) -> bool:
        """Whether a robot has reached the goal."""
        return self.first_arrival >= 0


class Simulator:
    """Transition and sensing for one team size and world resolution.

    Args:
        cfg: Environment settings.
        resolution_m: Cell size of the worlds it will simulate [m].
    """

    def __init__(self, cfg: NavConfig, resolution_m: float) -> None:
        """Precompute the sensor tables."""
        self.cfg = cfg
        self.resolution_m = float(resolution_m)
        self.laser = _laser(cfg.laser_beams, cfg.laser_range_m / self.resolution_m)
        self.camera = (
            sensing.Camera(
                height=cfg.camera_height_px,
                width=cfg.camera_width_px,
                resolution_m=self.resolution_m,
                threads=cfg.camera_threads,
            )
            if cfg.camera
            else None
        )
        self.goal_radius_cells = cfg.goal_radius_steps * cfg.step_cells
        self._heading_of_action = 2.0 * math.pi * np.arange(cfg.num_actions) / cfg.num_headings

    def initial_state(self, world: World) -> SimState:
        """All robots at the world's start, the map revealed by their first scan."""
        self._check_world(world)
        n = self.cfg.num_robots
        row, col = world.start_cell
        positions = np.tile(np.array([row, col], dtype=np.float64), (n, 1))
        known = np.full(world.shape, UNKNOWN, dtype=np.int8)
        known = self.laser.scan(world.occupancy, known, np.floor(positions + 0.5).astype(np.int64))
        state = SimState(
            positions=positions,
            headings=np.full(n, world.start.yaw, dtype=np.float64),
            travelled_cells=np.zeros(n, dtype=np.float64),
            known=known,
            steps=0,
            first_arrival=-1,
            cost_cells=math.nan,
            failed=False,
        )
        return self._arrivals(world, state)

    def step(self, world: World, state: SimState, actions: np.ndarray) -> SimState:
        """Move every robot by its action at once, then sense; return the new state.

        Args:
            world: The true world.
            state: The state before the step.
            actions: ``int64[n]`` one valid action per robot (checked by the caller).
        """
        cfg = self.cfg
        positions, moved = sensing.move(
            world.occupancy, state.positions, actions, cfg.step_cells, cfg.num_headings
        )
        headings = np.where(moved > 0, self._heading_of_action[actions], state.headings)
        travelled = state.travelled_cells + moved
        cells = np.floor(positions + 0.5).astype(np.int64)
        after = SimState(
            positions=positions,
            headings=headings,
            travelled_cells=travelled,
            known=self.laser.scan(world.occupancy, state.known, cells),
            steps=state.steps + 1,
            first_arrival=state.first_arrival,
            cost_cells=state.cost_cells,
            failed=bool(travelled.max() > cfg.max_distance_cells),
        )
        return self._arrivals(world, after)

    def _arrivals(self, world: World, state: SimState) -> SimState:
        """Record the first robot (lowest index) that has reached the goal, if any."""
        if state.reached_goal:
            return state
        goal = world.goal_cell
        offset = state.positions - np.array(goal, dtype=np.float64)
        near = (offset * offset).sum(axis=1) <= self.goal_radius_cells**2
        if not near.any():
            return state
        for i in np.flatnonzero(near):
            if sensing.segment_clear(world.occupancy, state.positions[i], goal):
                return replace(
                    state, first_arrival=int(i), cost_cells=float(state.travelled_cells[i])
                )
        return state

    def terminated(self, state: SimState) -> bool:
        """The episode ended because a robot reached the goal."""
        return state.reached_goal

    def truncated(self, state: SimState) -> bool:
        """The episode ended without success: distance limit or step limit."""
        return not state.reached_goal and (state.failed or state.steps >= self.cfg.max_cycles)

    def action_masks(self, state: SimState) -> np.ndarray:
        """``int8[n, num_actions]``: 1 for moves that stay on known-free cells, and "stay"."""
        return sensing.action_masks(
            state.known, state.positions, self.cfg.step_cells, self.cfg.num_headings
        )

    def panoramas(self, world: World, state: SimState) -> np.ndarray:
        """``uint8[n, H, W, 3]`` each robot's panorama of the true world."""
        if self.camera is None:
            raise RuntimeError("the camera is off (camera=False)")
        return self.camera.render(world.semantic, state.positions)

    def goal_potential_m(self, world: World, state: SimState) -> float:
        """Minus the optimistic distance [m] of the closest robot to the goal.

        Optimistic: through every cell not known to be occupied, as the optimistic
        planner assumes. Used for potential-based reward shaping.
        """
        dist = grid.distance_field(state.known != OCCUPIED, [world.goal_cell])
        cells = state.cells
        best = float(dist[cells[:, 0], cells[:, 1]].min())
        if not math.isfinite(best):
            best = float(self.cfg.max_distance_cells)
        return -best * self.resolution_m

    def _check_world(self, world: World) -> None:
        if world.resolution_m != self.resolution_m:
            raise ValueError(
                f"world resolution {world.resolution_m} m differs from the simulator's "
                f"{self.resolution_m} m"
            )
