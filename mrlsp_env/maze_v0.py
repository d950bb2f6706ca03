"""Guided maze: a team of robots follows (or not) a green path through a perfect maze.

Description:
    Perfect mazes on a 6 x 8 lattice (randomised Kruskal), 144 x 188 cells at 0.3 m,
    corridors 4.2 m wide. The unique route from start to goal has a green floor, a cue
    a learned planner can exploit and a non-learned one cannot. ``env =
    mrlsp_env.maze_v0(num_robots=2)`` gives the native ``ParallelEnv``;
    ``maze_v0.env()`` the AEC version.
"""

from mrlsp_env.envs.card import SHARED_CARD, VERSION_HISTORY, env_module

__doc__ += SHARED_CARD + VERSION_HISTORY["maze"]  # noqa: A001 - the shared sections complete this env card

parallel_env, raw_env, env = env_module(__name__, "maze")

__all__ = ["env", "parallel_env", "raw_env"]
