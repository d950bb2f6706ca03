"""The per-copy work of :class:`~agents.rl.vec_env.MultiRobotVecEnv` and its worker loop.

Kept apart from :mod:`agents.rl.vec_env` so that worker subprocesses import neither
Stable-Baselines3 nor torch (faster start, less memory).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import cloudpickle
import numpy as np

from agents.rl.observations import RobotView

__all__ = ["CloudpickleWrapper", "TeamCopy", "serve", "worker"]


class CloudpickleWrapper:
    """Carries a value (e.g. env factories that are lambdas) through ``pickle``."""

    def __init__(self, var: Any) -> None:
        """Wrap ``var``."""
        self.var = var

    def __getstate__(self) -> bytes:
        """Serialise with cloudpickle."""
        return cloudpickle.dumps(self.var)

    def __setstate__(self, data: bytes) -> None:
        """Restore."""
        self.var = cloudpickle.loads(data)


class TeamCopy:
    """One env copy and its robots' slots (the work of the adapter, in one process).

    Args:
        env: An ``office_v0`` / ``maze_v0`` ``ParallelEnv`` (or any with the same
            observation keys).
        view_config: How each robot's observation is built: an
            :class:`ObservationConfig`, or a config with ``view_for(env)`` that gives
            the view of an env whose observations are already the policy's
            (:class:`agents.rl.subgoal.SubgoalConfig`).
    """

    def __init__(self, env: Any, view_config: Any) -> None:
        """Wrap ``env``; nothing is reset yet."""
        self.env = env
        view_for = getattr(view_config, "view_for", None)
        self.view = view_for(env) if view_for else RobotView.from_env(env, view_config)
        self.agents = list(env.possible_agents)
        self.pending_seed: int | None = None
        self.pending_options: dict[str, Any] = {}
        self._masks: list[np.ndarray] | None = None

    @property
    def slots(self) -> int:
        """Robots of this copy."""
        return len(self.agents)

    def reset(self) -> tuple[list[dict], list[dict]]:
        """Reset with the pending seed and options; per-slot observations and infos."""
        obs, infos = self.env.reset(seed=self.pending_seed, options=self.pending_options or None)
        self.pending_seed, self.pending_options = None, {}
        return self._slot_obs(obs), [dict(infos[a]) for a in self.agents]

    def step(self, actions: Sequence[int]) -> tuple[list[dict], list, list, list[dict]]:
        """Step every robot; reset when the episode ends. Per-slot lists."""
        if not self.env.agents:
            raise RuntimeError("the env copy has no live agents; call reset() first")
        live = list(self.env.agents)
        if live != self.agents:
            raise RuntimeError(
                f"agents {sorted(set(self.agents) - set(live))} left the episode early; "
                "MultiRobotVecEnv needs every agent live until the episode ends"
            )
        obs, rewards, terms, truncs, infos = self.env.step(
            {a: int(x) for a, x in zip(self.agents, actions, strict=True)}
        )
        slot_obs = self._slot_obs(obs)
        if self.env.agents and list(self.env.agents) != self.agents:
            raise RuntimeError(
                f"agents {sorted(set(self.agents) - set(self.env.agents))} left the episode "
                "early; MultiRobotVecEnv needs every agent live until the episode ends"
            )
        done = not self.env.agents
        out_infos = []
        for i, agent in enumerate(self.agents):
            info = dict(infos.get(agent, {}))
            if done:
                info["terminal_observation"] = slot_obs[i]
                info["TimeLimit.truncated"] = bool(truncs[agent]) and not bool(terms[agent])
            out_infos.append(info)
        dones = [done] * self.slots
        reward_list = [float(rewards[a]) for a in self.agents]
        if done:
            slot_obs, reset_infos = self.reset()
            for info, reset_info in zip(out_infos, reset_infos, strict=True):
                info["reset_info"] = reset_info
        return slot_obs, reward_list, dones, out_infos

    def masks(self) -> list[np.ndarray]:
        """``bool[num_actions]`` of every slot for the current observations."""
        if self._masks is None:
            raise RuntimeError("call reset() first")
        return self._masks

    def _slot_obs(self, obs: dict[str, dict]) -> list[dict]:
        processed = self.view.process(obs)
        self._masks = [np.asarray(obs[a]["action_mask"], dtype=bool) for a in self.agents]
        return [processed[a] for a in self.agents]


def worker(remote: Any, parent_remote: Any, payload: CloudpickleWrapper) -> None:
    """Subprocess loop: serve the commands of :class:`MultiRobotVecEnv` for some copies."""
    parent_remote.close()
    env_fns, view_config = payload.var
    copies = [TeamCopy(fn(), view_config) for fn in env_fns]
    while True:
        try:
            command, data = remote.recv()
        except EOFError:
            break
        try:
            if command == "close":
                for copy in copies:
                    copy.env.close()
                remote.send(("ok", None))
                break
            result = serve(copies, command, data)
            remote.send(("ok", result))
        except Exception as err:  # report to the parent instead of dying silently
            remote.send(("error", err))
    remote.close()


def serve(copies: list[TeamCopy], command: str, data: Any) -> Any:
    """Run one command on ``copies`` (the shared logic of both modes)."""
    if command == "step":
        return [copy.step(actions) for copy, actions in zip(copies, data, strict=True)]
    if command == "reset":
        for copy, (seed, options) in zip(copies, data, strict=True):
            copy.pending_seed, copy.pending_options = seed, options
        return [copy.reset() for copy in copies]
    if command == "masks":
        return [copy.masks() for copy in copies]
    if command == "get_attr":
        return [getattr(copy.env, data) for copy in copies]
    if command == "has_attr":
        return [hasattr(copy.env, data) for copy in copies]
    if command == "set_attr":
        name, values = data
        for copy, value in zip(copies, values, strict=True):
            setattr(copy.env, name, value)
        return None
    if command == "call":
        name, args, kwargs = data
        return [getattr(copy.env, name)(*args, **kwargs) for copy in copies]
    if command == "info":
        return [
            (
                copy.slots,
                copy.view.observation_space,
                copy.env.action_space(copy.agents[0]),
                getattr(copy.env, "render_mode", None),
            )
            for copy in copies
        ]
    raise ValueError(f"unknown command {command!r}")
