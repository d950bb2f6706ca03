"""A single-robot Gymnasium view of the navigation environments.

Registered as ``mrlsp/office-single-v0`` and ``mrlsp/maze-single-v0``::

    import gymnasium
    import mrlsp_env  # registers the ids

    env = gymnasium.make("mrlsp/maze-single-v0", camera=False)
    obs, info = env.reset(seed=1000)
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from mrlsp_env.envs.navigation import NavigationEnv

AGENT = "robot_0"


class SingleRobotEnv(gymnasium.Env):
    """One robot of :class:`~mrlsp_env.envs.navigation.NavigationEnv` as a ``gymnasium.Env``.

    Observations, actions, rewards and infos are those of ``robot_0`` (see the env card
    of :mod:`mrlsp_env.office_v0`). :meth:`action_masks` serves sb3-contrib's
    ``MaskablePPO``.

    Args:
        world_kind: ``"office"`` or ``"maze"``.
        render_mode: ``None`` or ``"rgb_array"``.
        **kwargs: Keyword arguments of the parallel env, except ``num_robots``.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, world_kind: str = "office", render_mode: str | None = None, **kwargs: Any):
        """Build the underlying one-robot parallel env."""
        if kwargs.get("num_robots", 1) != 1:
            raise ValueError(
                f"SingleRobotEnv has exactly one robot, got num_robots={kwargs['num_robots']}; "
                "use mrlsp_env.office_v0(num_robots=...) for teams"
            )
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        kwargs["num_robots"] = 1
        self.parallel_env = NavigationEnv(world_kind, render_mode=render_mode, **kwargs)
        self.render_mode = render_mode
        self.observation_space = self.parallel_env.observation_space(AGENT)
        self.action_space = self.parallel_env.action_space(AGENT)
        self._mask: np.ndarray | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode; ``seed`` picks the world as in the parallel env."""
        super().reset(seed=seed)
        observations, infos = self.parallel_env.reset(seed=seed, options=options)
        self._mask = observations[AGENT]["action_mask"]
        return observations[AGENT], infos[AGENT]

    def step(self, action: Any) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Move the robot by ``action``."""
        obs, rewards, terminations, truncations, infos = self.parallel_env.step({AGENT: action})
        self._mask = obs[AGENT]["action_mask"]
        return obs[AGENT], rewards[AGENT], terminations[AGENT], truncations[AGENT], infos[AGENT]

    def action_masks(self) -> np.ndarray:
        """``bool[num_actions]`` the legal-move mask of the current observation."""
        if self._mask is None:
            raise RuntimeError("call reset() first")
        return self._mask.astype(bool)

    def render(self) -> np.ndarray | None:
        """The parallel env's ``rgb_array`` frame."""
        return self.parallel_env.render()

    def close(self) -> None:
        """Close the underlying env."""
        self.parallel_env.close()
