"""The learning observations as env wrappers (PettingZoo parallel and Gymnasium).

- :class:`RobotViewParallelEnv` wraps an ``office_v0`` / ``maze_v0`` ``ParallelEnv`` so
  that every robot observes its :class:`~agents.rl.observations.RobotView` observation;
  rewards, terminations, truncations and infos pass through unchanged, and
  :meth:`~RobotViewParallelEnv.action_mask` gives a robot's legal moves.
- :class:`RobotViewEnv` does the same for the single-robot Gymnasium view
  (``mrlsp/maze-single-v0``) and keeps ``action_masks()`` for sb3-contrib; it passes
  Stable-Baselines3's ``check_env``.

Example:
    >>> from mrlsp_env import maze_v0
    >>> from mrlsp_env.maps import small_config
    >>> from agents.rl.observations import ObservationConfig
    >>> env = RobotViewParallelEnv(
    ...     maze_v0.parallel_env(world_config=small_config("maze"), camera=False),
    ...     ObservationConfig(panorama=False))
    >>> obs, infos = env.reset(seed=1000)
    >>> obs["robot_0"]["vector"].shape
    (30,)
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from pettingzoo.utils.wrappers import BaseParallelWrapper

from agents.rl.observations import ObservationConfig, RobotView, robot_index
from mrlsp_env.wrappers.single_robot import AGENT, SingleRobotEnv

__all__ = ["RobotViewEnv", "RobotViewParallelEnv"]


class RobotViewParallelEnv(BaseParallelWrapper):
    """Each robot observes its egocentric learning view (see the module doc).

    Args:
        env: The ``ParallelEnv``.
        config: How the views are built.
    """

    def __init__(self, env: Any, config: ObservationConfig | None = None) -> None:
        """Wrap ``env``."""
        super().__init__(env)
        self.view = RobotView.from_env(env, config)
        self._masks: dict[str, np.ndarray] = {}

    def observation_space(self, agent: str) -> gymnasium.spaces.Dict:
        """The view's space (the same for every robot)."""
        self.env.observation_space(agent)  # names a bad agent clearly
        return self.view.observation_space

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Reset the env and return the views."""
        obs, infos = self.env.reset(seed=seed, options=options)
        return self._process(obs), infos

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        """Step the env and return the views with its rewards and flags."""
        obs, rewards, terms, truncs, infos = self.env.step(actions)
        return self._process(obs), rewards, terms, truncs, infos

    def action_mask(self, agent: str) -> np.ndarray:
        """``bool[num_actions]``: ``agent``'s legal moves in the last observation."""
        if agent not in self._masks:
            raise ValueError(f"no observation of {agent!r} yet (call reset(), or it is done)")
        return self._masks[agent]

    def _process(self, obs: dict[str, dict]) -> dict[str, dict]:
        self._masks = {a: np.asarray(o["action_mask"], dtype=bool) for a, o in obs.items()}
        return self.view.process(obs)


class RobotViewEnv(gymnasium.ObservationWrapper):
    """The single-robot Gymnasium env with the learning view as its observation.

    Args:
        env: A :class:`~mrlsp_env.wrappers.single_robot.SingleRobotEnv` (or
            ``gymnasium.make("mrlsp/maze-single-v0", ...)``).
        config: How the view is built.
    """

    def __init__(self, env: gymnasium.Env, config: ObservationConfig | None = None) -> None:
        """Wrap ``env``."""
        super().__init__(env)
        base = env.unwrapped
        if not isinstance(base, SingleRobotEnv):
            raise TypeError(f"RobotViewEnv wraps a SingleRobotEnv, got {type(base).__name__}")
        self.view = RobotView.from_env(base.parallel_env, config)
        self.observation_space = self.view.observation_space
        self._index = robot_index(AGENT)

    def observation(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The view of the robot's raw observation."""
        return self.view.process_one(observation, self._index)

    def action_masks(self) -> np.ndarray:
        """``bool[num_actions]``: the legal moves now (for ``MaskablePPO``)."""
        return self.env.unwrapped.action_masks()
