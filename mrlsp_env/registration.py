"""Register the environments with PettingZoo's and Gymnasium's registries.

PettingZoo: ``pettingzoo.make("parallel", "mrlsp/office-v0")`` (and ``"aec"``), the same
for ``mrlsp/maze-v0``. Gymnasium (one robot): ``gymnasium.make("mrlsp/office-single-v0")``
and ``"mrlsp/maze-single-v0"``.
"""

from __future__ import annotations

import gymnasium
import pettingzoo

from mrlsp_env import worlds


def register_envs() -> None:
    """Register every id once (importing :mod:`mrlsp_env` calls this)."""
    for kind in worlds.WORLD_KINDS:
        module = worlds.spec(kind).env_module
        env_id = f"mrlsp/{kind}-v0"
        if env_id not in pettingzoo.parallel_registry:
            pettingzoo.register("parallel", env_id, entry_point=f"{module}:parallel_env")
        if env_id not in pettingzoo.aec_registry:
            pettingzoo.register("aec", env_id, entry_point=f"{module}:env")
        single_id = f"mrlsp/{kind}-single-v0"
        if single_id not in gymnasium.registry:
            gymnasium.register(
                single_id,
                entry_point="mrlsp_env.wrappers.single_robot:SingleRobotEnv",
                kwargs={"world_kind": kind},
            )
