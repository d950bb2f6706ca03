"""The env copies of RL training and the greedy evaluation of a policy (:mod:`agents.rl.train`).

:func:`build_env` makes one ``ParallelEnv`` of the training setup (the picklable factory of
the vectorised env's copies); :func:`evaluate` plays greedy episodes of a policy on
validation maps and :func:`summarize` sums them up per team size. Import them from
:mod:`agents.rl.train`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["build_env", "build_subgoal_env", "evaluate", "evaluate_subgoal", "summarize"]


def build_env(world: str, num_robots: int, small: bool, **kwargs: Any) -> Any:
    """One ``ParallelEnv`` of the training setup (a picklable factory via ``partial``)."""
    from mrlsp_env import make

    return make(world, small=small, num_robots=num_robots, camera_threads=1, **kwargs)


def evaluate(
    policy: Any,
    view_config: Any,
    world: str,
    seeds: Sequence[int],
    robots: Sequence[int],
    max_cycles: int,
    small: bool = False,
) -> list[dict[str, Any]]:
    """Play one greedy episode per (team size, seed); return one record each.

    Records hold ``robots``, ``seed``, ``success``, ``cost_m`` (``None`` unless success),
    ``elapsed_m`` (cost counting a failure at the step it ended) and ``steps``.
    """
    from agents.rl.observations import RobotView
    from agents.rl.policy import masked_greedy

    records = []
    for n in robots:
        env = build_env(world, int(n), small, camera=view_config.panorama, max_cycles=max_cycles)
        view = RobotView.from_env(env, view_config)
        step_m = env.cfg.step_cells * float(env.world_config.resolution_m)
        for seed in seeds:
            obs, _ = env.reset(seed=int(seed))
            agents = list(env.possible_agents)
            infos: dict[str, Any] = {}
            while env.agents:
                processed = view.process(obs)
                batch = {
                    k: np.stack([processed[a][k] for a in agents]) for k in processed[agents[0]]
                }
                masks = np.stack([obs[a]["action_mask"].astype(bool) for a in agents])
                actions = masked_greedy(policy, batch, masks)
                obs, _, _, _, infos = env.step(
                    {a: int(x) for a, x in zip(agents, actions, strict=True)}
                )
            records.append(_record(int(n), int(seed), infos[agents[0]], step_m))
        env.close()
    return records


def build_subgoal_env(world: str, num_robots: int, small: bool, config: Any, **kwargs: Any) -> Any:
    """One :class:`~agents.rl.subgoal.SubgoalParallelEnv` of the training setup."""
    from agents.rl.subgoal import SubgoalParallelEnv

    return SubgoalParallelEnv(
        build_env(world, num_robots, small, **kwargs), config, skip_choiceless=True
    )


def evaluate_subgoal(
    policy: Any,
    config: Any,
    world: str,
    seeds: Sequence[int],
    robots: Sequence[int],
    max_cycles: int,
    small: bool = False,
) -> list[dict[str, Any]]:
    """:func:`evaluate` for a subgoal policy: greedy choices through the subgoal env."""
    from agents.rl.policy import masked_greedy

    records = []
    for n in robots:
        env = build_subgoal_env(
            world, int(n), small, config, camera=config.panorama, max_cycles=max_cycles
        )
        env.skip_choiceless = False  # one episode of each seed's own world
        step_m = env.cfg.step_cells * float(env.world_config.resolution_m)
        for seed in seeds:
            obs, infos = env.reset(seed=int(seed))
            agents = list(env.possible_agents)
            while env.agents:
                rows = np.stack([obs[a]["frontiers"] for a in env.agents])
                masks = np.stack([obs[a]["action_mask"].astype(bool) for a in env.agents])
                actions = masked_greedy(policy, {"frontiers": rows}, masks)
                obs, _, _, _, infos = env.step(
                    {a: int(x) for a, x in zip(env.agents, actions, strict=True)}
                )
            records.append(_record(int(n), int(seed), infos[agents[0]], step_m))
        env.close()
    return records


def _record(robots: int, seed: int, last: dict[str, Any], step_m: float) -> dict[str, Any]:
    """One episode's record from its last info (a failure counts its elapsed distance)."""
    cost = last["cost_m"] if last["success"] else None  # inf until known
    return {
        "robots": robots,
        "seed": seed,
        "success": bool(last["success"]),
        "cost_m": cost,
        "elapsed_m": float(cost) if cost is not None else last["steps"] * step_m,
        "steps": int(last["steps"]),
    }


def summarize(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Success rate and mean costs per team size of :func:`evaluate` records."""
    out = {}
    for n in sorted({r["robots"] for r in records}):
        rows = [r for r in records if r["robots"] == n]
        costs = [r["cost_m"] for r in rows if r["success"]]
        out[str(n)] = {
            "episodes": len(rows),
            "success_rate": len(costs) / len(rows),
            "mean_cost_m": float(np.mean(costs)) if costs else None,
            "mean_elapsed_m": float(np.mean([r["elapsed_m"] for r in rows])),
        }
    return out
