"""The PettingZoo environments; use them through ``mrlsp_env.office_v0`` and ``maze_v0``."""

from mrlsp_env.envs.config import NavConfig
from mrlsp_env.envs.model import SimState, Simulator
from mrlsp_env.envs.navigation import NavigationEnv

__all__ = ["NavConfig", "NavigationEnv", "SimState", "Simulator"]
