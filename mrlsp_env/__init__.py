"""mrlsp-env: multi-robot navigation in partially mapped buildings.

The package holds the world generators (:mod:`mrlsp_env.maps`), the grid toolkit
(:mod:`mrlsp_env.grid`) and, built on them, the PettingZoo environments.

Conventions: grids are ``[row, col]``; world coordinates are metres with
``x = col * resolution_m`` and ``y = row * resolution_m``; occupancy values are
unknown = -1, free = 0, occupied = 1.
"""

from importlib.metadata import PackageNotFoundError, version

from mrlsp_env import _core

try:
    __version__ = version("mrlsp-env")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = _core.__version__

__all__ = ["__version__"]
