"""The parts of the env cards that ``office_v0`` and ``maze_v0`` share."""

from __future__ import annotations

import sys
import types
from collections.abc import Callable
from typing import Any

from pettingzoo import AECEnv
from pettingzoo.utils import parallel_to_aec, wrappers

from mrlsp_env.envs.navigation import NavigationEnv

SHARED_CARD = """
Agents:
    ``robot_0`` ... ``robot_{n-1}`` (``num_robots``, 1 to 8), all acting at once. Robots
    share one map (perfect communication) and do not collide with each other.

Observation:
    A ``Dict`` per robot (keys in this order):

    * ``action_mask``: ``int8[num_headings + 1]``, 1 for moves that stay on known-free
      cells, and for "stay".
    * ``goal``: ``float32[2]`` goal ``(x, y)`` [m].
    * ``map``: ``int8[rows, cols]`` the team's shared map, -1 unknown, 0 free,
      1 occupied; indexed ``[row, col]`` with ``x = col * res``, ``y = row * res``.
      Read-only and shared by every robot's observation.
    * ``panorama``: ``uint8[H, W, 3]`` (only with ``camera=True``, default 128 x 512):
      the true world rendered by ray casting from the robot; column ``j`` looks along
      world bearing ``2 pi (j + 0.5) / W`` (not relative to the robot), with semantic
      colours (grey hallway walls, tan room walls, brown tables, the maze's green
      guide path on the floor) and depth shading.
    * ``pose``: ``float32[3]`` the robot's ``(x, y)`` [m] and heading [rad] (the
      direction of its last move).
    * ``robots``: ``float32[n, 2]`` every robot's ``(x, y)`` [m].

    Sensing: a 360-degree laser (``laser_beams`` = 1024 beams, ``laser_range_m`` = 12 m,
    perfect within range) from the centre of each robot's cell; occupied wins over free,
    which wins over unknown, when the robots' scans merge into the team map.

Action:
    ``Discrete(num_headings + 1)``, the motion model every planner shares: a holonomic
    point robot; action ``a < num_headings`` moves ``step_cells`` (1.8 cells) along
    world bearing ``2 pi a / num_headings`` (from ``+x`` towards ``+y``), action
    ``num_headings`` stays. A move whose straight segment touches a cell that is not
    free in the true map is blocked: the robot stays put and travels nothing.

Reward:
    One team reward, the same for every robot. Each step costs ``-step_cells * res``
    metres (time at full speed); on the step a robot reaches the goal the reward is set
    so that the episode's rewards sum exactly to minus the episode cost (the distance
    travelled by the first robot to arrive). With ``shaping_coef > 0`` a
    potential-based term ``shaping_coef * (phi(s') - phi(s))`` is added, where ``phi``
    is minus the optimistic distance [m] (through cells not known to be occupied) from
    the closest robot to the goal, and ``phi = 0`` at success; it telescopes, so it
    does not change which policies are optimal.

Termination:
    Terminated for every robot when one reaches the goal: within
    ``goal_radius_steps`` (3) step lengths of it with a clear straight line. Truncated
    for every robot when one has travelled more than ``max_distance_cells`` (4000) or
    after ``max_cycles`` steps. No agent re-appears after it is done. ``infos`` hold the
    episode metrics: ``distance_m`` (this robot), ``team_distance_m``, ``cost_m`` (the
    first arrival's distance, ``inf`` before), ``steps``, ``success``, ``first_arrival``
    and ``world_seed``. Every value is a number (or bool) from ``reset`` on, so
    wrappers that build specs from the first infos work; nothing depends on wall-clock
    time.

Global state:
    ``env.state()`` (PettingZoo's hook for centralised training, e.g. a MAPPO critic) is
    ``int8[4, rows, cols]`` in ``env.state_space``: the team map, the true occupancy
    (privileged: for a critic, never for a policy that acts), the number of robots in
    each cell, and the goal cell (``mrlsp_env.envs.navigation.STATE_CHANNELS``).

Rendering:
    ``render_mode="rgb_array"`` returns the frame of the true map, the robots' trails
    and their panoramas; ``"human"`` shows it. ``render()`` without a render mode warns
    and returns ``None``, as in Gymnasium and PettingZoo.

Arguments:
    ``num_robots=1``, ``max_cycles=2500``, ``step_cells=1.8``, ``num_headings=16``,
    ``goal_radius_steps=3.0``, ``max_distance_cells=4000``, ``laser_beams=1024``,
    ``laser_range_m=12.0``, ``camera=True``, ``camera_height_px=128``,
    ``camera_width_px=512``, ``camera_threads=2``, ``shaping_coef=0.0``,
    ``render_mode=None`` (``"rgb_array"`` or ``"human"``), ``world_config=None`` (the
    full-size reference generator), ``world_seeds=None`` (draw worlds from this list
    when ``reset`` gets no explicit world), ``human_display=None``. ``reset(seed=s)``
    plays the world generated from seed ``s`` (training maps 1000-1499, test maps
    2000-2099) unless ``world_seeds`` is given; ``options={"world_seed": s}`` picks a
    world explicitly. Start rule: every robot starts at the midpoint of the known-map
    shortest path from the generator's start to the goal (ref).

"""

VERSION_HISTORY = {
    "office": """
Version History:
    No release has been made, so the environment keeps its name ``office_v0``; what a
    seed's world looks like is versioned by ``mrlsp_env.maps.GENERATOR_VERSIONS``
    (part of every world fingerprint, and stored with data sets, weights and policies,
    which refuse worlds of another version).

    * v0, planners: the frontier planners but ``rl_subgoal`` take the reference planners'
      frontiers (the known map inflated by the navigation radius, not grouped;
      ``inflated_frontiers`` in ``agents``). Worlds, transcripts and panoramas unchanged;
      the golden decisions and episodes of those planners were regenerated.
    * v0, ``state()`` and ``state_space`` added; ``render()`` without a render mode warns
      and returns ``None`` (it raised). Worlds and episodes unchanged (golden record,
      ``tests/golden/``).
    * v0, infos: ``cost_m`` is ``inf`` (was ``None``) until a robot reaches the goal, so
      every info value is numeric from ``reset`` on (both worlds).
    * v0, office generator 2: the floorplans follow the reference generator "office2"
      more closely. Hallways may cross several others and so close loops (the old rule
      kept them a tree), lines grow towards the farthest boundary first, parallel lines
      are kept out of the reference's spacing bands, connecting rooms sit at the open
      ends of parallel hallway pairs crossed by a common hallway, and start-goal pairs
      are drawn uniformly among those far enough apart. Every seed's world changed; the
      office estimator and RL policy were retrained on the new maps.
    * v0, office generator 1: first release.
""",
    "maze": """
Version History:
    * v0, planners: the frontier planners but ``rl_subgoal`` take the reference planners'
      frontiers (the known map inflated by the navigation radius, not grouped;
      ``inflated_frontiers`` in ``agents``). Worlds, transcripts and panoramas unchanged;
      the golden decisions and episodes of those planners were regenerated.
    * v0, ``state()`` and ``state_space`` added; ``render()`` without a render mode warns
      and returns ``None`` (it raised). Worlds and episodes unchanged (golden record,
      ``tests/golden/``).
    * v0, infos: ``cost_m`` is ``inf`` (was ``None``) until a robot reaches the goal, so
      every info value is numeric from ``reset`` on (both worlds).
    * v0, maze generator 1: first release.
""",
}
"""The env cards' last section, per world kind."""


class _CallableModule(types.ModuleType):
    """A module that can be called: ``mrlsp_env.office_v0()`` is its ``parallel_env()``."""

    def __call__(self, **kwargs: Any) -> NavigationEnv:
        return self.parallel_env(**kwargs)


def env_module(module_name: str, world_kind: str) -> tuple[Callable, Callable, Callable]:
    """Make ``module_name`` callable and return its ``parallel_env``, ``raw_env``, ``env``."""

    def parallel_env(**kwargs: Any) -> NavigationEnv:
        """The native ``ParallelEnv``; keyword arguments as in the env card."""
        return NavigationEnv(world_kind, **kwargs)

    def raw_env(**kwargs: Any) -> AECEnv:
        """The AEC version, by PettingZoo's ``parallel_to_aec``."""
        return parallel_to_aec(parallel_env(**kwargs))

    def env(**kwargs: Any) -> AECEnv:
        """The AEC version with PettingZoo's order-enforcing wrapper."""
        return wrappers.OrderEnforcingWrapper(raw_env(**kwargs))

    sys.modules[module_name].__class__ = _CallableModule
    return parallel_env, raw_env, env
