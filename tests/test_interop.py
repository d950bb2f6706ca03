"""Real clients wrap both environments: TorchRL's PettingZooWrapper (TorchRL, BenchMARL).

TorchRL builds its specs from the observations and infos at reset, so every value there
must be numeric; a masked random rollout must play only legal moves.
"""

from __future__ import annotations

from importlib.util import find_spec

import pytest

from mrlsp_env import maze_v0, office_v0
from mrlsp_env.maps.maze import MazeConfig
from mrlsp_env.maps.office import OfficeConfig

# TorchRL takes seconds to import: the tests import it, not collection (which every
# test worker runs).
pytestmark = pytest.mark.skipif(find_spec("torchrl") is None, reason="torchrl is not installed")

WORLDS = {"office": (office_v0, OfficeConfig.small), "maze": (maze_v0, MazeConfig.small)}


def _wrapped(kind: str, camera: bool):
    from torchrl.envs import ActionMask, PettingZooWrapper, TransformedEnv

    module, config = WORLDS[kind]
    pz = module.parallel_env(num_robots=2, camera=camera, world_config=config(), max_cycles=40)
    env = PettingZooWrapper(env=pz, return_state=False, categorical_actions=True, seed=3)
    return TransformedEnv(
        env, ActionMask(action_key=("robot", "action"), mask_key=("robot", "action_mask"))
    )


@pytest.mark.parametrize("camera", [False, pytest.param(True, marks=pytest.mark.slow)])
@pytest.mark.parametrize("kind", ["office", "maze"])
def test_torchrl_pettingzoo_wrapper_checks_and_rolls_out(kind, camera):
    from torchrl.envs.utils import check_env_specs

    env = _wrapped(kind, camera)
    check_env_specs(env)
    rollout = env.rollout(12)
    actions = rollout["robot", "action"]
    masks = rollout["robot", "action_mask"]
    assert masks.gather(-1, actions.unsqueeze(-1)).all(), "a masked action was played"
    assert ("robot", "info", "cost_m") in rollout.keys(include_nested=True)
    if camera:
        assert rollout["robot", "observation", "panorama"].shape[-3:] == (128, 512, 3)
    env.close()
