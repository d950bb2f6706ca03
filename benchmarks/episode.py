"""One leaderboard episode: what identifies it, the env and planner it builds, its record.

:func:`run_episode` is what a worker runs (a local process or a Ray task): it builds the
env (camera off unless the planner sets ``needs_camera``) and the planner of an
:class:`EpisodeSpec`, plays the episode and returns its results record. A planner that
raises is recorded with its error (type, message, traceback tail) instead of stopping the
run. :func:`record_video` plays one episode with the camera on and saves its video.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from benchmarks.diagnostics import EpisodeTrace
from benchmarks.records import EpisodeKey
from mrlsp_env.worlds import make as make_world_env

#: Lines of traceback kept in an error record.
TRACEBACK_LINES = 12
PlannerFactory = Callable[[], Any]


@dataclass(frozen=True)
class EpisodeSpec:
    """Everything a worker needs to play one episode.

    Attributes:
        world: World kind.
        planner: Planner name.
        robots: Team size.
        seed: World seed (``env.reset(seed=seed)``), also the planner's seed.
        env_kwargs: Keyword arguments of the env besides ``num_robots`` and ``camera``.
        small: Use the small world config.
        factory: A picklable function that builds the planner; ``None`` means
            ``agents.registry.make_agent(planner)`` in the worker.
    """

    world: str
    planner: str
    robots: int
    seed: int
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    small: bool = False
    factory: PlannerFactory | None = None

    @property
    def key(self) -> EpisodeKey:
        """``(world, planner, robots, seed)``: what identifies an episode."""
        return (self.world, self.planner, self.robots, self.seed)


def make_planner(spec: EpisodeSpec) -> Any:
    """Build the planner of ``spec`` in this process."""
    if spec.factory is not None:
        return spec.factory()
    from agents.registry import make_agent

    return make_agent(spec.planner)


def make_env(spec: EpisodeSpec, camera: bool, render_mode: str | None = None) -> Any:
    """Build the ``ParallelEnv`` of ``spec``."""
    return make_world_env(
        spec.world,
        small=spec.small,
        num_robots=spec.robots,
        camera=camera,
        render_mode=render_mode,
        **spec.env_kwargs,
    )


def _reset_planner(planner: Any, env: Any, seed: int) -> None:
    from agents.protocol import TaskInfo

    world = env.world if planner.uses_true_world else None
    planner.reset(TaskInfo.from_env(env), world=world, seed=seed)


def _error(err: BaseException) -> dict[str, str]:
    lines = traceback.format_exception(type(err), err, err.__traceback__)
    tail = "".join(lines).splitlines()[-TRACEBACK_LINES:]
    return {"type": type(err).__name__, "message": str(err), "traceback": "\n".join(tail)}


def run_episode(spec: EpisodeSpec) -> dict[str, Any]:
    """Play one episode and return its results record; never raises for planner errors.

    Returns:
        A JSON-ready record: the key fields, ``success``, ``cost_m`` (``None`` unless
        success), ``elapsed_m`` (minus the sum of ``robot_0``'s rewards: the cost so
        far when the episode ended, equal to ``cost_m`` on success and steps x step
        length otherwise), ``steps``, ``team_distance_m``, ``distances_m`` (per robot),
        ``decision_ms_mean`` (planner time per step), ``reset_ms``, ``wall_s``,
        ``error`` (``None``, or ``type``, ``message`` and ``traceback``),
        ``diagnostics`` (:class:`benchmarks.diagnostics.EpisodeTrace`: reversals, cells
        visited, decision churn, over the steps played) and, for planners with a
        ``stats`` mapping (e.g. network time per step), ``planner_stats``.
    """
    started = time.perf_counter()
    record: dict[str, Any] = {
        "world": spec.world,
        "planner": spec.planner,
        "robots": spec.robots,
        "seed": spec.seed,
        "success": False,
        "cost_m": None,
        "elapsed_m": None,
        "steps": 0,
        "team_distance_m": None,
        "distances_m": None,
        "decision_ms_mean": None,
        "reset_ms": None,
        "wall_s": None,
        "error": None,
        "diagnostics": None,
    }
    decision_s = 0.0
    elapsed_m = 0.0
    trace: EpisodeTrace | None = None
    try:
        planner = make_planner(spec)
        env = make_env(spec, camera=bool(getattr(planner, "needs_camera", False)))
        observations, infos = env.reset(seed=spec.seed)
        reset_started = time.perf_counter()
        _reset_planner(planner, env, spec.seed)
        record["reset_ms"] = 1e3 * (time.perf_counter() - reset_started)
        agents = list(env.possible_agents)
        trace = EpisodeTrace(env.world.resolution_m)
        trace.observe(observations)
        while env.agents:
            step_started = time.perf_counter()
            actions = planner.act(observations)
            decision_s += time.perf_counter() - step_started
            trace.decide(planner)
            observations, rewards, _, _, infos = env.step(actions)
            trace.observe(observations)
            elapsed_m -= float(rewards[agents[0]])
            record["steps"] += 1
        last = infos[agents[0]]
        record.update(
            success=bool(last["success"]),
            cost_m=float(last["cost_m"]) if last["success"] else None,
            elapsed_m=elapsed_m,
            steps=int(last["steps"]),
            team_distance_m=float(last["team_distance_m"]),
            distances_m=[float(infos[a]["distance_m"]) for a in agents],
        )
        stats = getattr(planner, "stats", None)
        if stats:
            record["planner_stats"] = {k: float(v) for k, v in dict(stats).items()}
    except Exception as err:  # a failing planner is a result, not the end of the run
        record["error"] = _error(err)
        record["elapsed_m"] = elapsed_m
    if record["steps"]:
        record["decision_ms_mean"] = 1e3 * decision_s / record["steps"]
    record["diagnostics"] = None if trace is None else trace.summary()
    record["wall_s"] = time.perf_counter() - started
    return record


def record_video(spec: EpisodeSpec, path: Path, poster: Path | None = None) -> dict[str, Any]:
    """Play one episode with the camera on and save its video to ``path``.

    Args:
        spec: The episode.
        path: Video file (``.mp4`` or ``.gif``).
        poster: Also save the last frame (the end of the episode) as this PNG.

    Returns:
        The summary of :func:`mrlsp_env.video.record_episode`.
    """
    from mrlsp_env.render import save_png
    from mrlsp_env.video import record_episode

    planner = make_planner(spec)
    env = make_env(spec, camera=True, render_mode="rgb_array")
    # The policy resets the planner on the first call: record_episode resets the env.
    started: list[bool] = []

    def policy(observations: Mapping[str, Any], env: Any) -> Mapping[str, Any]:
        if not started:
            _reset_planner(planner, env, spec.seed)
            started.append(True)
        return planner.act(dict(observations))

    try:
        summary = record_episode(env, path, policy=policy, seed=spec.seed)
        if poster is not None:
            save_png(env.render(), poster)
        return summary
    finally:
        env.close()
