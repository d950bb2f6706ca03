"""mrlsp-env: multi-robot navigation in partially mapped buildings.

``env = mrlsp_env.office_v0(num_robots=2)`` and ``mrlsp_env.maze_v0(...)`` give the
PettingZoo ``ParallelEnv``s; ``mrlsp_env.office_v0.env()`` the AEC version;
``mrlsp_env.make(kind, small=False, **kwargs)`` either by name (:mod:`mrlsp_env.worlds`).
The package also holds the world generators (:mod:`mrlsp_env.maps`), the grid toolkit
(:mod:`mrlsp_env.grid`) and the sensors (:mod:`mrlsp_env.sensing`).

Conventions: grids are ``[row, col]``; world coordinates are metres with
``x = col * resolution_m`` and ``y = row * resolution_m``; occupancy values are
unknown = -1, free = 0, occupied = 1.
"""

from importlib.metadata import PackageNotFoundError, version

from mrlsp_env import _shadowing

_shadowing.check()  # before anything can import a foreign ``agents`` or ``benchmarks``

from mrlsp_env import _core, maze_v0, office_v0  # noqa: E402
from mrlsp_env.registration import register_envs  # noqa: E402
from mrlsp_env.worlds import make  # noqa: E402

try:
    __version__ = version("mrlsp-env")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = _core.__version__

register_envs()

__all__ = ["__version__", "make", "maze_v0", "office_v0"]
