"""The multi-robot navigation ``ParallelEnv`` behind ``office_v0`` and ``maze_v0``.

See the env cards in :mod:`mrlsp_env.office_v0` and :mod:`mrlsp_env.maze_v0` for the
observation, action, reward and termination rules.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Callable, Iterable, Mapping
from typing import Any

import numpy as np
from gymnasium import logger, spaces
from pettingzoo import ParallelEnv

from mrlsp_env import worlds
from mrlsp_env.envs.config import RENDER_MODES, NavConfig
from mrlsp_env.envs.model import SimState, Simulator
from mrlsp_env.maps import generate
from mrlsp_env.maps.common import check_seed
from mrlsp_env.maps.world import World


def _check_world_seeds(world_seeds: Iterable[int] | None) -> tuple[int, ...] | None:
    if world_seeds is None:
        return None
    seeds = tuple(world_seeds)
    if not seeds:
        raise ValueError("world_seeds must name at least one seed, or be None")
    return tuple(check_seed(s) for s in seeds)


def _opencv_window(title: str) -> Callable[[np.ndarray], None]:
    """Return a function that shows RGB frames in an OpenCV window, or raise clearly."""
    import cv2

    gui = "GUI: NONE" not in cv2.getBuildInformation().replace("  ", " ")
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or not gui:
        raise RuntimeError(
            "render_mode='human' needs a display and OpenCV built with GUI support "
            "(opencv-python rather than opencv-python-headless). Here there is none: use "
            "render_mode='rgb_array' and mrlsp_env.video.record_episode(...) to save a "
            "video, or pass human_display=callable to show frames yourself."
        )

    def show(frame: np.ndarray) -> None:
        cv2.imshow(title, cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        cv2.waitKey(1)

    return show


#: The channels of :meth:`NavigationEnv.state`, in order.
STATE_CHANNELS: tuple[str, ...] = ("known", "occupancy", "robots", "goal")


class NavigationEnv(ParallelEnv):
    """A team of robots that must reach a goal in a partially mapped world.

    Args:
        world_kind: ``"office"`` or ``"maze"``.
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
        world_config: Generator config (``OfficeConfig`` / ``MazeConfig``); the full-size
            reference world by default.
        world_seeds: Seeds to draw worlds from when ``reset`` gets no world seed.
        human_display: Called with each RGB frame in ``"human"`` mode; by default an
            OpenCV window.
        **kwargs: Fields of :class:`~mrlsp_env.envs.config.NavConfig`.
    """

    metadata: dict[str, Any] = {
        "render_modes": list(RENDER_MODES),
        "name": "mrlsp_navigation_v0",
        "is_parallelizable": True,
        "render_fps": 10,
    }

    def __init__(
        self,
        world_kind: str,
        *,
        render_mode: str | None = None,
        world_config: Any = None,
        world_seeds: Iterable[int] | None = None,
        human_display: Callable[[np.ndarray], None] | None = None,
        **kwargs: Any,
    ) -> None:
        """Check the settings and build the spaces once."""
        world_spec = worlds.spec(world_kind)
        name = f"{world_kind}_v0"
        self.cfg = NavConfig.from_kwargs(name, kwargs)
        config_type = world_spec.config_cls
        if world_config is None:
            world_config = config_type()
        if not isinstance(world_config, config_type):
            raise TypeError(
                f"world_config of {name} must be a {config_type.__name__}, "
                f"got {type(world_config).__name__}"
            )
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be None or one of {RENDER_MODES}, got {render_mode!r}"
            )
        if human_display is not None and not callable(human_display):
            raise TypeError("human_display must be a callable taking an RGB frame, or None")
        self.world_kind = world_kind
        self.world_config = world_config
        self.world_seeds = _check_world_seeds(world_seeds)
        self.render_mode = render_mode
        self.metadata = {**type(self).metadata, "name": name}
        self._human_display = human_display
        self._opencv_window = render_mode == "human" and human_display is None
        if self._opencv_window:
            self._human_display = _opencv_window(name)

        n = self.cfg.num_robots
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self.agents: list[str] = []
        resolution_m = float(world_config.resolution_m)
        rows, cols = world_spec.grid_shape(world_config)
        self._extent_m = np.array([cols * resolution_m, rows * resolution_m], dtype=np.float32)
        self._sim = Simulator(self.cfg, resolution_m)
        self._observation_space = self._build_observation_space(rows, cols)
        self._action_space = spaces.Discrete(self.cfg.num_actions)
        self.observation_spaces = {a: self._observation_space for a in self.possible_agents}
        low = np.zeros((len(STATE_CHANNELS), rows, cols), np.int8)
        low[0] = -1
        high = np.ones((len(STATE_CHANNELS), rows, cols), np.int8)
        high[2] = n
        #: The space of :meth:`state` (PettingZoo's global-state hook).
        self.state_space = spaces.Box(low, high, dtype=np.int8)
        self.action_spaces = {a: self._action_space for a in self.possible_agents}
        self._rng = np.random.default_rng()
        self._world: World | None = None
        self._state: SimState | None = None
        self._trails: list[list[tuple[float, float]]] = []
        self._panoramas: np.ndarray | None = None
        self._goal_xy = np.zeros(2, dtype=np.float32)
        self._reward_total = 0.0
        self._potential = 0.0

    def _build_observation_space(self, rows: int, cols: int) -> spaces.Dict:
        cfg = self.cfg
        ext = self._extent_m
        entries: dict[str, spaces.Space] = {
            "action_mask": spaces.Box(0, 1, (cfg.num_actions,), np.int8),
            "goal": spaces.Box(np.zeros(2, np.float32), ext, (2,), np.float32),
            "map": spaces.Box(-1, 1, (rows, cols), np.int8),
            "pose": spaces.Box(
                np.array([0, 0, -math.pi], np.float32),
                np.array([ext[0], ext[1], math.pi], np.float32),
                (3,),
                np.float32,
            ),
            "robots": spaces.Box(
                np.zeros((cfg.num_robots, 2), np.float32),
                np.tile(ext, (cfg.num_robots, 1)),
                (cfg.num_robots, 2),
                np.float32,
            ),
        }
        if cfg.camera:
            shape = (cfg.camera_height_px, cfg.camera_width_px, 3)
            entries["panorama"] = spaces.Box(0, 255, shape, np.uint8)
        return spaces.Dict(entries)

    def observation_space(self, agent: str) -> spaces.Space:
        """The observation space of ``agent`` (the same object for every robot)."""
        self._agent_index(agent, "observation_space")
        return self._observation_space

    def action_space(self, agent: str) -> spaces.Space:
        """The action space of ``agent``: ``Discrete(num_headings + 1)``."""
        self._agent_index(agent, "action_space")
        return self._action_space

    # ---- episode -------------------------------------------------------------------

    @property
    def world(self) -> World:
        """The current true world (for oracles and rendering; planners must not use it)."""
        if self._world is None:
            raise RuntimeError("call reset() first")
        return self._world

    @property
    def task_spec(self) -> dict[str, Any]:
        """The public facts of the task, what a planner may know before it observes.

        Returns:
            ``agents`` (``possible_agents``, in robot-index order), ``num_headings``
            (action ``num_headings`` is "stay"), ``step_cells`` (one move [cells]),
            ``resolution_m``, ``map_shape`` (``(rows, cols)``), ``goal_radius_cells``
            (a robot this close to the goal with a clear line has reached it),
            ``world_kind`` and ``camera`` (whether observations hold panoramas).
            Planners build their :class:`agents.protocol.TaskInfo` from it.
        """
        rows, cols = self._observation_space["map"].shape
        return {
            "agents": tuple(self.possible_agents),
            "num_headings": int(self.cfg.num_headings),
            "step_cells": float(self.cfg.step_cells),
            "resolution_m": float(self.world_config.resolution_m),
            "map_shape": (int(rows), int(cols)),
            "goal_radius_cells": float(self._sim.goal_radius_cells),
            "world_kind": self.world_kind,
            "camera": bool(self.cfg.camera),
        }

    def state(self) -> np.ndarray:
        """The global state, for centralised training (a MAPPO critic, QMIX's mixer).

        Returns:
            ``int8[4, rows, cols]`` in :attr:`state_space`, channels
            :data:`STATE_CHANNELS`: ``known``, the team's map (-1 unknown, 0 free,
            1 occupied, as in the observations); ``occupancy``, the true map (0 free,
            1 occupied: privileged, for a critic only, never for a policy that acts);
            ``robots``, how many robots stand in each cell (the cell that holds a
            position, as planners round it); ``goal``, 1 in the goal's cell.

        Raises:
            RuntimeError: before :meth:`reset`.
        """
        state, world = self.sim_state, self.world
        out = np.zeros((len(STATE_CHANNELS), *state.known.shape), np.int8)
        out[0] = state.known
        out[1] = world.occupancy
        cells = state.cells  # robots stand on free cells, so these are on the grid
        np.add.at(out[2], (cells[:, 0], cells[:, 1]), 1)
        out[3][world.goal_cell] = 1
        return out

    @property
    def sim_state(self) -> SimState:
        """The current simulation state (:meth:`state` is PettingZoo's global-state array)."""
        if self._state is None:
            raise RuntimeError("call reset() first")
        return self._state

    def reset(
        self, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, dict[str, Any]]]:
        """Start an episode on a world chosen by ``seed`` (or ``options["world_seed"]``).

        With a seed and no ``world_seeds`` list, the world is the one generated from
        that seed, so ``reset(seed=2000)`` is test map 2000. With a ``world_seeds``
        list, the seeded generator picks from it. ``options`` may hold
        ``"world_seed"``; other keys are ignored.
        """
        # Other option keys are ignored, as Gymnasium's and PettingZoo's API tests expect.
        options = dict(options or {})
        if seed is not None:
            seed = check_seed(seed)
            self._rng = np.random.default_rng(seed)
        if "world_seed" in options:
            world_seed = check_seed(options["world_seed"])
        elif self.world_seeds is not None:
            world_seed = self.world_seeds[int(self._rng.integers(len(self.world_seeds)))]
        elif seed is not None:
            world_seed = seed
        else:
            world_seed = int(self._rng.integers(2**31))
        world = generate(self.world_kind, world_seed, self.world_config)
        state = self._sim.initial_state(world)
        self._world, self._state = world, state
        self._goal_xy = np.array([world.goal.x, world.goal.y], dtype=np.float32)
        self._goal_xy.flags.writeable = False
        self.agents = list(self.possible_agents)
        self._trails = [[(float(r), float(c))] for r, c in state.positions]
        self._reward_total = 0.0
        self._potential = self._sim.goal_potential_m(world, state) if self.cfg.shaping_coef else 0.0
        observations = self._observations(state)
        infos = self._infos(state)
        if self.render_mode == "human":
            self.render()
        return observations, infos

    def step(self, actions: Mapping[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Move every live robot by its action at once.

        Args:
            actions: ``{agent: action}`` with one integer action in
                ``[0, num_headings]`` for each agent in :attr:`agents`.

        Returns:
            ``(observations, rewards, terminations, truncations, infos)``, each keyed by
            the agents that were live before the step. When the episode ends, every
            agent is done and :attr:`agents` becomes empty.
        """
        action_array = self._check_actions(actions)
        world, before = self.world, self.sim_state
        state = self._sim.step(world, before, action_array)
        terminated = self._sim.terminated(state)
        truncated = self._sim.truncated(state)
        reward = self._team_reward(world, before, state, terminated)
        self._state = state
        for trail, (r, c) in zip(self._trails, state.positions, strict=True):
            trail.append((float(r), float(c)))
        agents = self.agents
        observations = self._observations(state)
        infos = self._infos(state)
        rewards = {a: reward for a in agents}
        terminations = {a: terminated for a in agents}
        truncations = {a: truncated for a in agents}
        if terminated or truncated:
            self.agents = []
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terminations, truncations, infos

    def _team_reward(
        self, world: World, before: SimState, state: SimState, terminated: bool
    ) -> float:
        """Minus elapsed time [m at full speed]; on success, corrected to minus the cost."""
        step_m = self.cfg.step_cells * self._sim.resolution_m
        if terminated:
            reward = -state.cost_cells * self._sim.resolution_m - self._reward_total
        else:
            reward = -step_m
        self._reward_total += reward
        if self.cfg.shaping_coef:
            potential = 0.0 if terminated else self._sim.goal_potential_m(world, state)
            reward += self.cfg.shaping_coef * (potential - self._potential)
            self._potential = potential
        return float(reward)

    def _check_actions(self, actions: Mapping[str, Any]) -> np.ndarray:
        """Validate ``actions`` completely before anything changes."""
        if self._state is None:
            raise RuntimeError("call reset() before step()")
        if not self.agents:
            raise RuntimeError("the episode is over (every agent is done); call reset()")
        if not isinstance(actions, dict) and not isinstance(actions, Mapping):
            raise TypeError(
                f"actions must be a dict {{agent: action}}, got {type(actions).__name__}"
            )
        for agent in actions:
            if agent not in self._index:
                raise ValueError(f"unknown agent {agent!r}; the agents are {self.possible_agents}")
            if agent not in self.agents:
                raise ValueError(f"agent {agent!r} is done; it takes no more actions")
        n = self.cfg.num_actions
        out = np.empty(len(self.agents), dtype=np.int64)
        for i, agent in enumerate(self.agents):
            if agent not in actions:
                raise ValueError(
                    f"no action for agent {agent!r}; step() needs one action for each "
                    f"of {self.agents}"
                )
            action = actions[agent]
            if type(action) is not int:  # the common case is checked without ABCs
                if isinstance(action, np.ndarray) and action.shape == ():
                    action = action[()]
                if isinstance(action, (bool, np.bool_)) or not isinstance(action, numbers.Integral):
                    raise TypeError(
                        f"action for {agent!r} must be an integer in [0, {n}), "
                        f"got {type(action).__name__} {action!r}"
                    )
            if not 0 <= action < n:
                raise ValueError(
                    f"action for {agent!r} must be in [0, {n}) ({n - 1} headings and "
                    f"{n - 1} = stay), got {action}"
                )
            out[i] = action
        return out

    def _agent_index(self, agent: str, where: str) -> int:
        try:
            return self._index[agent]
        except (KeyError, TypeError):
            raise ValueError(
                f"{where}(): unknown agent {agent!r}; the agents are {self.possible_agents}"
            ) from None

    # ---- observations and infos ----------------------------------------------------

    def _observations(self, state: SimState) -> dict[str, dict[str, np.ndarray]]:
        res = self._sim.resolution_m
        masks = self._sim.action_masks(state)
        robots = (state.positions[:, ::-1] * res).astype(np.float32)
        yaw = np.arctan2(np.sin(state.headings), np.cos(state.headings))
        poses = np.column_stack([robots, yaw]).astype(np.float32)
        panoramas = self._sim.panoramas(self.world, state) if self.cfg.camera else None
        self._panoramas = panoramas  # render() reuses them
        goal = self._goal_xy.copy()  # fresh each step, as Gymnasium's checker demands
        # Every robot's observation shares these read-only arrays: no copies per robot.
        for array in (masks, robots, poses, goal):
            array.flags.writeable = False
        out = {}
        for agent in self.agents:
            i = self._index[agent]
            obs = {"action_mask": masks[i], "goal": goal, "map": state.known}
            if panoramas is not None:
                obs["panorama"] = panoramas[i]
            obs["pose"] = poses[i]
            obs["robots"] = robots
            out[agent] = obs
        return out

    def _infos(self, state: SimState) -> dict[str, dict[str, Any]]:
        res = self._sim.resolution_m
        travelled = state.travelled_cells * res
        team = float(travelled.sum())
        # Numeric from reset on (inf until known), so spec-building wrappers such as
        # TorchRL's can infer a dtype from the first infos; inf == inf keeps Gymnasium's
        # determinism check (NaN would fail it), and a mean over it stays inf.
        cost = float(state.cost_cells * res) if state.reached_goal else math.inf
        success = state.reached_goal
        return {
            agent: {
                "distance_m": float(travelled[self._index[agent]]),
                "team_distance_m": team,
                "cost_m": cost,
                "steps": state.steps,
                "success": success,
                "first_arrival": self._index[agent] == state.first_arrival,
                "world_seed": self.world.seed,
            }
            for agent in self.agents
        }

    # ---- rendering -------------------------------------------------------------------

    def render(self) -> np.ndarray | None:
        """Return (``"rgb_array"``) or show (``"human"``) a frame of the current state.

        Without a render mode it warns and returns ``None``, as Gymnasium's and
        PettingZoo's environments do.
        """
        if self.render_mode is None:
            logger.warn(
                "You are calling render() without a render_mode; create the env with "
                "render_mode='rgb_array' (frames) or 'human' (a window)"
            )
            return None
        from mrlsp_env.envs.rendering import render_frame

        panoramas = self._panoramas if self.cfg.camera else None
        frame = render_frame(self.world, self.sim_state, self._trails, panoramas)
        if self._human_display is not None and self.render_mode == "human":
            self._human_display(frame)
            return None
        return frame

    def close(self) -> None:
        """Close the OpenCV window of ``"human"`` mode, if this env opened one."""
        if self._opencv_window:
            import cv2

            cv2.destroyAllWindows()
