"""Office: a team of robots looks for a goal in a large, partially mapped office floor.

Description:
    Procedurally generated office floorplans (ref "office2", 500 x 300 cells at 0.5 m):
    up to five connected hallways 5.5 m wide, rooms along both sides with one 4 m door
    near a corner, connecting rooms between close parallel hallways that make loops,
    and tables that hide parts of rooms. The robots know only what their lasers have
    seen. ``env = mrlsp_env.office_v0(num_robots=2)`` gives the native ``ParallelEnv``;
    ``office_v0.env()`` the AEC version.
"""

from mrlsp_env.envs.card import SHARED_CARD, VERSION_HISTORY, env_module

__doc__ += SHARED_CARD + VERSION_HISTORY["office"]  # noqa: A001 - the shared sections complete this env card

parallel_env, raw_env, env = env_module(__name__, "office")

__all__ = ["env", "parallel_env", "raw_env"]
