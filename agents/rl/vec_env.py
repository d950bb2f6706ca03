"""Parameter sharing: a PettingZoo ``ParallelEnv`` team as a Stable-Baselines3 ``VecEnv``.

Every robot of every env copy is one slot of the ``VecEnv``, so one policy drives all
robots and learns from all of them. SuperSuit's ``pettingzoo_env_to_vec_env_v1`` does
the same in principle, but (3.11) its ``black_death`` never ends episodes, it drops
``TimeLimit.truncated`` (timeouts become terminal), it rejects ``Dict`` observations
and it cannot hand action masks to ``MaskablePPO``; this adapter does all four:

- each slot's observation is the robot's :class:`~agents.rl.observations.RobotView`
  observation, stacked over slots;
- the reward of a slot is the team reward (the envs give every robot the same);
- when an episode ends, every slot of that copy is ``done``, its info holds the last
  observation as ``terminal_observation`` and ``TimeLimit.truncated`` (True when the
  episode was cut off rather than won), and the copy is reset at once;
- ``env_method("action_masks")`` returns each slot's legal-move mask (what sb3-contrib's
  ``MaskablePPO`` asks for);
- ``seed(s)`` seeds copy ``i`` with ``s + i`` at the next ``reset()`` (``env.reset(seed=)``);
  later episodes draw from each env's own seeded generator, so a run is reproducible.

Copies can have different team sizes (one policy for 1, 2 and 3 robots). With
``workers > 0`` the copies live in that many subprocesses (round-robin); ``workers=0``
steps them in this process. Create the envs with ``camera_threads=1`` when they run in
parallel processes. The envs of this package end every robot's episode together; a
``ParallelEnv`` that drops some agents mid-episode is refused with ``RuntimeError``.

Example:
    >>> from mrlsp_env import maze_v0
    >>> from mrlsp_env.maps import small_config
    >>> from agents.rl.observations import ObservationConfig
    >>> make = lambda n: (lambda: maze_v0.parallel_env(
    ...     num_robots=n, camera=False, world_config=small_config("maze")))
    >>> venv = MultiRobotVecEnv([make(1), make(2)], ObservationConfig(panorama=False))
    >>> venv.num_envs
    3
    >>> venv.seed(1000) and venv.reset()["map"].shape
    (3, 5, 48, 48)
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import (
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from agents.rl._slots import CloudpickleWrapper, TeamCopy, serve, worker
from agents.rl.observations import ObservationConfig
from mrlsp_env.checks import check_int

__all__ = ["MultiRobotVecEnv", "TeamCopy"]

MASK_METHOD = "action_masks"


class MultiRobotVecEnv(VecEnv):
    """Stable-Baselines3 ``VecEnv`` over robots of ``ParallelEnv`` copies (see module doc).

    Args:
        env_fns: Functions that each build one ``ParallelEnv`` copy (picklable by
            cloudpickle when ``workers > 0``).
        view_config: How the robots' observations are built (defaults otherwise).
        workers: Subprocesses to run the copies in; 0 runs them in this process.
        start_method: ``multiprocessing`` start method of the workers.
    """

    def __init__(
        self,
        env_fns: Sequence[Callable[[], Any]],
        view_config: ObservationConfig | None = None,
        workers: int = 0,
        start_method: str = "spawn",
    ) -> None:
        """Build the copies (or start the workers) and check that they agree."""
        env_fns = list(env_fns)
        if not env_fns:
            raise ValueError("env_fns must hold at least one env factory")
        if not all(callable(fn) for fn in env_fns):
            raise TypeError("every entry of env_fns must be a callable that builds a ParallelEnv")
        check_int("workers", workers, 0)
        self._env_fns = env_fns
        self.view_config = view_config or ObservationConfig()
        self.workers = min(workers, len(env_fns))
        self._start_method = start_method
        self._closed = False
        self._actions: np.ndarray | None = None
        if self.workers == 0:
            self._copies: list[TeamCopy] | None = [
                TeamCopy(fn(), self.view_config) for fn in env_fns
            ]
            self._groups = [list(range(len(env_fns)))]
            info = serve(self._copies, "info", None)
        else:
            self._copies = None
            self._groups = [list(range(w, len(env_fns), self.workers)) for w in range(self.workers)]
            context = multiprocessing.get_context(start_method)
            self._remotes, self._processes = [], []
            for group in self._groups:
                remote, work_remote = context.Pipe()
                payload = CloudpickleWrapper(([env_fns[i] for i in group], self.view_config))
                process = context.Process(
                    target=worker, args=(work_remote, remote, payload), daemon=True
                )
                process.start()
                work_remote.close()
                self._remotes.append(remote)
                self._processes.append(process)
            info = self._gather("info", [None] * self.workers)
        spaces_seen = {repr(space) for _, space, _, _ in info}
        actions_seen = {repr(a) for _, _, a, _ in info}
        if len(spaces_seen) != 1 or len(actions_seen) != 1:
            raise ValueError(
                "every env copy must give the same observation and action spaces; got "
                f"{sorted(spaces_seen | actions_seen)}"
            )
        self.copy_slots = [slots for slots, _, _, _ in info]
        self.render_mode = info[0][3]
        self._offsets = np.cumsum([0, *self.copy_slots])
        super().__init__(int(self._offsets[-1]), info[0][1], info[0][2])
        self._copy_seeds: list[int | None] = [None] * len(env_fns)

    # ---- plumbing ---------------------------------------------------------------------

    @property
    def num_copies(self) -> int:
        """Env copies (each holds ``copy_slots[i]`` robots)."""
        return len(self._env_fns)

    def _gather(self, command: str, per_group: Sequence[Any]) -> list[Any]:
        """Send ``command`` to every worker (data per group); results in copy order."""
        if self._copies is not None:
            return list(serve(self._copies, command, per_group[0]))
        for remote, data in zip(self._remotes, per_group, strict=True):
            remote.send((command, data))
        replies = [remote.recv() for remote in self._remotes]
        errors = [value for status, value in replies if status == "error"]
        if errors:
            raise errors[0]
        by_copy: list[Any] = [None] * self.num_copies
        for group, (_, values) in zip(self._groups, replies, strict=True):
            if values is None:
                continue
            for i, value in zip(group, values, strict=True):
                by_copy[i] = value
        return by_copy

    def _per_group(self, per_copy: Sequence[Any]) -> list[list[Any]]:
        return [[per_copy[i] for i in group] for group in self._groups]

    def _copy_of_slots(self, indices: VecEnvIndices) -> list[int]:
        slots = list(self._get_indices(indices))
        for s in slots:
            if not 0 <= s < self.num_envs:
                raise IndexError(f"slot index {s} out of range [0, {self.num_envs})")
        return [int(np.searchsorted(self._offsets, s, side="right") - 1) for s in slots]

    def _stack(self, slot_obs: Iterable[dict]) -> dict[str, np.ndarray]:
        items = list(slot_obs)
        return {key: np.stack([o[key] for o in items]) for key in self.observation_space.spaces}

    # ---- VecEnv API --------------------------------------------------------------------

    def seed(self, seed: int | None = None) -> list[int | None]:
        """Seed copy ``i`` with ``seed + i`` at the next :meth:`reset`."""
        if seed is None:
            self._copy_seeds = [None] * self.num_copies
        else:
            self._copy_seeds = [int(seed) + i for i in range(self.num_copies)]
        return list(self._copy_seeds)

    def reset(self) -> VecEnvObs:
        """Reset every copy (with the seeds and options set before) and return the obs."""
        options = self._options if any(self._options) else [{}] * self.num_envs
        copy_options = [dict(options[int(self._offsets[i])]) for i in range(self.num_copies)]
        data = list(zip(self._copy_seeds, copy_options, strict=True))
        results = self._gather("reset", self._per_group(data) if self._copies is None else [data])
        self._copy_seeds = [None] * self.num_copies
        self._reset_seeds()
        self._reset_options()
        obs, infos = [], []
        for slot_obs, slot_infos in results:
            obs.extend(slot_obs)
            infos.extend(slot_infos)
        self.reset_infos = infos
        return self._stack(obs)

    def step_async(self, actions: np.ndarray) -> None:
        """Remember one action per slot."""
        actions = np.asarray(actions).reshape(-1)
        if actions.shape[0] != self.num_envs:
            raise ValueError(f"need {self.num_envs} actions (one per slot), got {actions.shape[0]}")
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        """Step every copy with the remembered actions."""
        if self._actions is None:
            raise RuntimeError("call step_async() before step_wait()")
        per_copy = [
            self._actions[self._offsets[i] : self._offsets[i + 1]].tolist()
            for i in range(self.num_copies)
        ]
        self._actions = None
        results = self._gather(
            "step", self._per_group(per_copy) if self._copies is None else [per_copy]
        )
        obs, rewards, dones, infos = [], [], [], []
        for slot_obs, slot_rewards, slot_dones, slot_infos in results:
            obs.extend(slot_obs)
            rewards.extend(slot_rewards)
            dones.extend(slot_dones)
            infos.extend(slot_infos)
        return (
            self._stack(obs),
            np.asarray(rewards, dtype=np.float32),
            np.asarray(dones, dtype=bool),
            infos,
        )

    def action_masks(self) -> np.ndarray:
        """``bool[num_envs, num_actions]``: every slot's legal moves now."""
        masks = self._gather("masks", [None] * max(self.workers, 1))
        return np.stack([m for copy in masks for m in copy])

    def close(self) -> None:
        """Close the envs and stop the workers (idempotent)."""
        if self._closed:
            return
        self._closed = True
        if self._copies is not None:
            for copy in self._copies:
                copy.env.close()
            return
        for remote in self._remotes:
            try:
                remote.send(("close", None))
                remote.recv()
            except (BrokenPipeError, EOFError):
                pass
        for process in self._processes:
            process.join(timeout=10)
            if process.is_alive():
                process.terminate()

    def get_images(self) -> Sequence[np.ndarray | None]:
        """The rendered frame of each copy (``render_mode="rgb_array"``), one per copy."""
        return self._gather("call", [("render", (), {})] * max(self.workers, 1))

    def has_attr(self, attr_name: str) -> bool:
        """Whether the copies have ``attr_name`` (``action_masks`` always)."""
        if attr_name == MASK_METHOD:
            return True
        return all(self._gather("has_attr", [attr_name] * max(self.workers, 1)))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """``attr_name`` of the env copy of each slot in ``indices``."""
        copies = self._copy_of_slots(indices)
        values = self._gather("get_attr", [attr_name] * max(self.workers, 1))
        return [values[c] for c in copies]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set ``attr_name`` on the env copies of the slots in ``indices``."""
        chosen = set(self._copy_of_slots(indices))
        current = (
            self._gather("get_attr", [attr_name] * max(self.workers, 1))
            if len(chosen) < self.num_copies
            else [None] * self.num_copies
        )
        values = [value if i in chosen else current[i] for i in range(self.num_copies)]
        data = self._per_group(values) if self._copies is None else [values]
        self._gather("set_attr", [(attr_name, v) for v in data])

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        """Call ``method_name`` for each slot in ``indices``.

        ``action_masks`` gives each slot's mask; other methods are called on each
        slot's env copy (once per copy).
        """
        if method_name == MASK_METHOD:
            masks = self.action_masks()
            return [masks[i] for i in self._get_indices(indices)]
        copies = self._copy_of_slots(indices)
        values = self._gather(
            "call", [(method_name, method_args, method_kwargs)] * max(self.workers, 1)
        )
        return [values[c] for c in copies]

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        """Slots are robots of ``ParallelEnv`` copies, never Gymnasium-wrapped: all False."""
        return [False for _ in self._get_indices(indices)]

    # ---- pickling ----------------------------------------------------------------------

    def __getstate__(self) -> dict[str, Any]:
        """In-process mode pickles everything; worker mode pickles how to rebuild it."""
        if self._copies is None:
            spec = (self._env_fns, self.view_config, self.workers, self._start_method)
            return {"rebuild": CloudpickleWrapper(spec)}
        state = self.__dict__.copy()
        state["_env_fns"] = CloudpickleWrapper(self._env_fns)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore (in-process) or start fresh workers (worker mode; call ``reset()``)."""
        if "rebuild" in state:
            env_fns, view_config, workers, start_method = state["rebuild"].var
            self.__init__(env_fns, view_config, workers, start_method)  # type: ignore[misc]
            return
        state["_env_fns"] = state["_env_fns"].var
        self.__dict__.update(state)
