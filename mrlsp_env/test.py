"""The conformance battery that every environment of the package passes: :func:`check`.

It wraps PettingZoo's own tests and adds our invariants, so a new world gets the whole
battery by writing one ``env_fn``. Example::

    import functools

    from mrlsp_env import office_v0
    from mrlsp_env.maps.office import OfficeConfig
    from mrlsp_env.test import check

    check(functools.partial(office_v0.parallel_env, world_config=OfficeConfig.small()))

``env_fn(**overrides)`` must build a fresh ``ParallelEnv`` each call and accept the
keyword overrides ``render_mode``, ``human_display`` and ``max_cycles`` (a
``functools.partial`` of ``office_v0.parallel_env`` does).
"""

from __future__ import annotations

import logging
import math
import pickle
import time
import types
import warnings
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    seed_test,
)
from pettingzoo.utils import parallel_to_aec

from mrlsp_env.checks import check_int

logger = logging.getLogger(__name__)

EnvFn = Callable[..., ParallelEnv]

# PettingZoo's tests expect Box/Discrete observations and warn about our Dict ones; these
# messages say nothing about a fault, so the battery hides them (and only them).
_BENIGN_WARNINGS = (
    r"Observation is not a NumPy array",
    r"Observation space for each agent probably should be gymnasium\.spaces\.box",
)


class ConformanceError(AssertionError):
    """A conformance check failed; the message names the check and what differed."""


def check(
    env_fn: EnvFn, *, num_cycles: int = 100, render: bool = True, seed: int = 0
) -> dict[str, float]:
    """Run the whole battery on the env that ``env_fn`` builds; raise on the first failure.

    The checks, in order:

    * ``parallel_api_test``, ``aec_api_test``: PettingZoo's API tests on the
      ``ParallelEnv`` and on its AEC form (``parallel_to_aec``).
    * ``aec_seed_test``, ``parallel_seed_test``: PettingZoo's same-seed rollouts.
    * ``max_cycles_test``: PettingZoo's step-limit test, through ``max_cycles``, with
      its unseeded resets and actions seeded by ``seed`` (an episode that ends early
      would fail it at random).
    * ``render_test`` (with ``render``): PettingZoo's, for ``"rgb_array"`` and for
      ``"human"`` through a ``human_display`` callback that must receive RGB frames.
    * ``render_frames`` (with ``render``): every ``rgb_array`` frame of an episode, and
      of an episode on another seed, has one size, ``uint8`` RGB.
    * ``episode_determinism``: two envs play a whole seeded episode (ending at
      ``max_cycles = num_cycles`` at the latest) with seeded random legal actions, and
      the first env plays it again after a new ``reset``; every observation, reward,
      termination, truncation and info must be identical, bit for bit. Every step of
      these episodes is also checked: observations inside the observation space with
      its dtypes, a legal action in every action mask, rewards finite floats,
      termination and truncation flags ``bool``, returned keys only for agents live
      before the step, and no agent back in ``agents`` after it is done.
    * ``pickle_roundtrip``: a fresh env pickles; an env pickled after ``reset`` and a
      few steps, then unpickled, continues exactly like the original under the same
      actions, and both draw the same next world on ``reset()`` without a seed.

    Args:
        env_fn: Builds a fresh ``ParallelEnv`` from keyword overrides (see the module
            docstring).
        num_cycles: Steps per episode in the checks (PettingZoo's default is 1000; keep
            it small on small worlds for a fast suite).
        render: Also run the render checks.
        seed: Seed of the episodes and of the random actions.

    Returns:
        Seconds each check took, by name.

    Raises:
        ConformanceError: The first check that failed, with its name and the reason.
    """
    check_int("num_cycles", num_cycles, 1)
    checks: list[tuple[str, Callable[[], None]]] = [
        ("parallel_api_test", lambda: parallel_api_test(env_fn(), num_cycles=num_cycles)),
        ("aec_api_test", lambda: api_test(parallel_to_aec(env_fn()), num_cycles=num_cycles)),
        ("aec_seed_test", lambda: seed_test(lambda: parallel_to_aec(env_fn()), num_cycles)),
        ("parallel_seed_test", lambda: parallel_seed_test(env_fn, num_cycles)),
        ("max_cycles_test", lambda: max_cycles_test(_max_cycles_module(env_fn, seed))),
    ]
    if render:
        checks += [
            ("render_test", lambda: _render_test(env_fn)),
            ("render_frames", lambda: _render_frames(env_fn, num_cycles, seed)),
        ]
    checks += [
        ("episode_determinism", lambda: _episode_determinism(env_fn, num_cycles, seed)),
        ("pickle_roundtrip", lambda: _pickle_roundtrip(env_fn, num_cycles, seed)),
    ]
    seconds: dict[str, float] = {}
    for name, run in checks:
        start = time.perf_counter()
        try:
            with warnings.catch_warnings():
                for message in _BENIGN_WARNINGS:
                    warnings.filterwarnings("ignore", message=message)
                run()
        except Exception as error:
            raise ConformanceError(f"{name} failed: {type(error).__name__}: {error}") from error
        seconds[name] = time.perf_counter() - start
        logger.info("%s passed in %.2f s", name, seconds[name])
    return seconds


# ---- adapters for PettingZoo's tests --------------------------------------------------


class _SeededResets:
    """A ``ParallelEnv`` whose unseeded resets use ``seed``, and reseed the action spaces.

    PettingZoo's ``max_cycles_test`` resets without a seed and samples unseeded actions;
    an episode that reaches the goal early would fail it at random. Through this proxy
    it plays the same episodes on every run.
    """

    def __init__(self, env: ParallelEnv, seed: int) -> None:
        self._env = env
        self._seed = seed

    def __getattr__(self, name: str) -> Any:
        return getattr(self._env, name)

    def reset(self, seed: int | None = None, options: dict | None = None) -> Any:
        out = self._env.reset(seed=self._seed if seed is None else seed, options=options)
        for i, agent in enumerate(self._env.possible_agents):
            self._env.action_space(agent).seed(self._seed + i)
        return out


def _max_cycles_module(env_fn: EnvFn, seed: int) -> types.SimpleNamespace:
    """The module shape ``max_cycles_test`` wants: ``env(max_cycles=)``, ``parallel_env(...)``."""

    def parallel_env(max_cycles: int) -> Any:
        return _SeededResets(env_fn(max_cycles=max_cycles), seed)

    return types.SimpleNamespace(
        parallel_env=parallel_env,
        env=lambda max_cycles: parallel_to_aec(parallel_env(max_cycles)),
    )


def _render_test(env_fn: EnvFn) -> None:
    shown: list[np.ndarray] = []

    def human_display(frame: np.ndarray) -> None:
        shown.append(frame)

    def aec_fn(render_mode: str | None = None) -> Any:
        extra = {"human_display": human_display} if render_mode == "human" else {}
        return parallel_to_aec(env_fn(render_mode=render_mode, **extra))

    render_test(aec_fn)
    if not shown:
        raise AssertionError("render_mode='human' never called human_display with a frame")
    for frame in shown:
        _check_rgb(frame, "a frame passed to human_display")


def _check_rgb(frame: Any, what: str) -> None:
    if not (isinstance(frame, np.ndarray) and frame.dtype == np.uint8 and frame.ndim == 3):
        raise AssertionError(f"{what} must be a uint8[h, w, 3] array, got {_describe(frame)}")
    if frame.shape[2] != 3:
        raise AssertionError(f"{what} must have 3 channels (RGB), got shape {frame.shape}")


# ---- our own checks -------------------------------------------------------------------


def _render_frames(env_fn: EnvFn, num_cycles: int, seed: int) -> None:
    env = env_fn(render_mode="rgb_array")
    shape = None
    for episode_seed in (seed, seed + 1):
        observations, _ = env.reset(seed=episode_seed)
        policy = _RandomLegal(episode_seed)
        for step in range(min(num_cycles, 20) + 1):
            frame = env.render()
            _check_rgb(frame, f"render() at step {step} of seed {episode_seed}")
            if shape is None:
                shape = frame.shape
            elif frame.shape != shape:
                raise AssertionError(
                    f"render() at step {step} of seed {episode_seed} returned {frame.shape}, "
                    f"the first frame {shape}: frames of one env config must keep one size"
                )
            if not env.agents:
                break
            observations, *_ = env.step(policy(observations, env))
    env.close()


def _episode_determinism(env_fn: EnvFn, num_cycles: int, seed: int) -> None:
    env_a = env_fn(max_cycles=num_cycles)
    env_b = env_fn(max_cycles=num_cycles)
    first = _play(env_a, seed, num_cycles)
    second = _play(env_b, seed, num_cycles)
    again = _play(env_a, seed, num_cycles)
    for label, other in (("a second env", second), ("the same env after reset", again)):
        if len(first) != len(other):
            raise AssertionError(
                f"same seed {seed}, same actions: {len(first) - 1} steps, but "
                f"{len(other) - 1} on {label}"
            )
        for step, (x, y) in enumerate(zip(first, other, strict=True)):
            where = _first_difference(x, y, "reset()" if step == 0 else f"step {step - 1}")
            if where is not None:
                raise AssertionError(
                    f"same seed {seed}, same actions, different episode on {label}: {where}"
                )
    if env_a.agents:
        raise AssertionError(
            f"the episode did not end within max_cycles={num_cycles} steps; agents left: "
            f"{env_a.agents}"
        )
    env_a.close()
    env_b.close()


def _pickle_roundtrip(env_fn: EnvFn, num_cycles: int, seed: int) -> None:
    pickle.loads(pickle.dumps(env_fn()))
    env = env_fn(max_cycles=num_cycles)
    observations, _ = env.reset(seed=seed)
    policy = _RandomLegal(seed)
    for _ in range(min(3, num_cycles - 1)):
        observations, *_ = env.step(policy(observations, env))
    clone = pickle.loads(pickle.dumps(env))
    if clone.agents != env.agents:
        raise AssertionError(f"unpickled agents {clone.agents} differ from {env.agents}")
    for step in range(10):
        if not env.agents:
            break
        actions = policy(observations, env)
        out, out_clone = env.step(actions), clone.step(actions)
        where = _first_difference(out, out_clone, f"step {step} after unpickling")
        if where is not None:
            raise AssertionError(f"the unpickled env does not continue like the original: {where}")
        observations = out[0]
    where = _first_difference(env.reset(), clone.reset(), "reset() without a seed")
    if where is not None:
        raise AssertionError(f"the unpickled env's random generator differs: {where}")
    env.close()
    clone.close()


class _RandomLegal:
    """Seeded uniform random actions among those each observation's action mask allows."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, observations: Mapping[str, Any], env: ParallelEnv) -> dict[str, int]:
        actions = {}
        for agent in env.agents:
            obs = observations[agent]
            if isinstance(obs, Mapping) and "action_mask" in obs:
                legal = np.flatnonzero(obs["action_mask"])
            else:
                legal = np.arange(env.action_space(agent).n)  # a Discrete space
            actions[agent] = int(legal[self.rng.integers(len(legal))])
        return actions


def _play(env: ParallelEnv, seed: int, num_cycles: int) -> list[dict[str, Any]]:
    """Play one seeded episode, checking every step; return its transcript."""
    observations, infos = env.reset(seed=seed)
    live = list(env.agents)
    if not live:
        raise AssertionError("reset() left no agents")
    _check_keys("reset()", live, observations=observations, infos=infos)
    _check_observations(env, observations, "reset()")
    transcript: list[dict[str, Any]] = [{"observations": observations, "infos": infos}]
    policy = _RandomLegal(seed)
    done: set[str] = set()
    for step in range(num_cycles):
        if not env.agents:
            break
        actions = policy(observations, env)
        observations, rewards, terminations, truncations, infos = env.step(actions)
        where = f"step {step}"
        _check_keys(
            where,
            live,
            observations=observations,
            rewards=rewards,
            terminations=terminations,
            truncations=truncations,
            infos=infos,
        )
        for agent in live:
            reward = rewards[agent]
            if not isinstance(reward, (int, float, np.floating, np.integer)) or not math.isfinite(
                float(reward)
            ):
                raise AssertionError(
                    f"{where}: reward of {agent} is {reward!r}, not a finite number"
                )
            for name, flags in (("termination", terminations), ("truncation", truncations)):
                if not isinstance(flags[agent], bool):
                    raise AssertionError(
                        f"{where}: {name} of {agent} is {flags[agent]!r}, not True or False"
                    )
            if terminations[agent] or truncations[agent]:
                done.add(agent)
        revived = done & set(env.agents)
        if revived:
            raise AssertionError(f"{where}: {sorted(revived)} are done but back in agents")
        if set(env.agents) != set(live) - done:
            raise AssertionError(
                f"{where}: agents are {env.agents}, expected the live ones "
                f"{sorted(set(live) - done)}"
            )
        _check_observations(env, {a: observations[a] for a in env.agents}, where)
        transcript.append(
            {
                "actions": actions,
                "observations": observations,
                "rewards": rewards,
                "terminations": terminations,
                "truncations": truncations,
                "infos": infos,
            }
        )
        live = list(env.agents)
    return transcript


def _check_keys(where: str, live: list[str], **dicts: Mapping[str, Any]) -> None:
    for name, value in dicts.items():
        if not isinstance(value, Mapping):
            raise AssertionError(f"{where}: {name} must be a dict, got {_describe(value)}")
        keys = set(value)
        if keys - set(live):
            raise AssertionError(
                f"{where}: {name} has keys {sorted(keys - set(live))} of agents that were not live"
            )
        if set(live) - keys:
            raise AssertionError(
                f"{where}: {name} lacks the live agents {sorted(set(live) - keys)}"
            )


def _check_observations(env: ParallelEnv, observations: Mapping[str, Any], where: str) -> None:
    for agent, obs in observations.items():
        space = env.observation_space(agent)
        if not space.contains(obs):
            raise AssertionError(
                f"{where}: the observation of {agent} is outside its space: {_outside(space, obs)}"
            )
        mismatch = _dtype_mismatch(space, obs, agent)
        if mismatch:
            raise AssertionError(f"{where}: {mismatch}")
        if isinstance(obs, Mapping) and "action_mask" in obs and not np.any(obs["action_mask"]):
            raise AssertionError(f"{where}: the action mask of {agent} allows no action")


def _outside(space: Any, obs: Any) -> str:
    """Name the entries of a ``Dict`` observation that its space does not contain."""
    if isinstance(obs, Mapping) and hasattr(space, "spaces"):
        missing = sorted(set(space.spaces) ^ set(obs))
        if missing:
            return f"keys differ: {missing}"
        bad = [k for k in space.spaces if not space.spaces[k].contains(obs[k])]
        return ", ".join(f"{k!r} ({_describe(obs[k])})" for k in bad)
    return _describe(obs)


def _dtype_mismatch(space: Any, obs: Any, path: str) -> str | None:
    if isinstance(obs, Mapping) and hasattr(space, "spaces"):
        for key, sub in space.spaces.items():
            found = _dtype_mismatch(sub, obs[key], f"{path}[{key!r}]")
            if found:
                return found
        return None
    dtype = getattr(space, "dtype", None)
    if dtype is not None and isinstance(obs, np.ndarray) and obs.dtype != dtype:
        return f"observation {path} has dtype {obs.dtype}, its space {dtype}"
    return None


def _describe(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return f"array {value.dtype}{list(value.shape)}"
    return f"{type(value).__name__} {value!r}"[:200]


def _first_difference(a: Any, b: Any, path: str) -> str | None:
    """Return where ``a`` and ``b`` first differ (types, keys, dtypes, values), or ``None``."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return f"{path}: {_describe(a)} vs {_describe(b)}"
        if a.dtype != b.dtype or a.shape != b.shape:
            return f"{path}: {_describe(a)} vs {_describe(b)}"
        equal_nan = a.dtype.kind in "fc"
        if not np.array_equal(a, b, equal_nan=equal_nan):
            index = tuple(int(i[0]) for i in np.nonzero(a != b))
            return f"{path}: arrays differ first at {index}: {a[index]!r} vs {b[index]!r}"
        return None
    if type(a) is not type(b):
        return f"{path}: {_describe(a)} vs {_describe(b)}"
    if isinstance(a, Mapping):
        if list(a) != list(b):
            return f"{path}: keys {list(a)} vs {list(b)}"
        for key in a:
            found = _first_difference(a[key], b[key], f"{path}[{key!r}]")
            if found:
                return found
        return None
    if isinstance(a, (list, tuple)):
        if len(a) != len(b):
            return f"{path}: length {len(a)} vs {len(b)}"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            found = _first_difference(x, y, f"{path}[{i}]")
            if found:
                return found
        return None
    if isinstance(a, float) and math.isnan(a) and math.isnan(b):
        return None
    if a != b:
        return f"{path}: {a!r} vs {b!r}"
    return None
