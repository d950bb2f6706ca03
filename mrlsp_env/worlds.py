"""One registry of the world kinds: what each kind's generator, config and env are.

Everything that dispatches on a world kind (``"office"``, ``"maze"``) asks this module
instead of keeping its own table:

    >>> import mrlsp_env
    >>> env = mrlsp_env.make("maze", small=True, num_robots=2, camera=False)
    >>> env.possible_agents
    ['robot_0', 'robot_1']

A :class:`WorldSpec` also holds the env settings that the small test-size worlds need
(:attr:`WorldSpec.small_env_kwargs`): the small maze's corridors are narrower than the
default goal radius of 3 steps, so its goal is reached at 1 step.
"""

from __future__ import annotations

import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from mrlsp_env.maps import maze, office

__all__ = ["WORLD_KINDS", "WorldSpec", "make", "spec"]


@dataclass(frozen=True)
class WorldSpec:
    """What the package knows about one world kind.

    Attributes:
        kind: The kind's name.
        generator: Module with ``generate(seed, cfg)`` (:mod:`mrlsp_env.maps.office`).
        config_cls: The generator's config class; ``config_cls.small()`` is the small
            test-size world.
        env_module: Name of the env module (``mrlsp_env.office_v0``).
        grid_shape: ``config -> (rows, cols)`` of the worlds a config makes.
        small_env_kwargs: Env keyword arguments the small world needs.
    """

    kind: str
    generator: types.ModuleType
    config_cls: type
    env_module: str
    grid_shape: Callable[[Any], tuple[int, int]]
    small_env_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def config(self, small: bool = False) -> Any:
        """The generator config: the default size, or the small test size."""
        return self.config_cls.small() if small else self.config_cls()

    def env_kwargs(self, small: bool = False, **kwargs: Any) -> dict[str, Any]:
        """Env keyword arguments for this kind: ``kwargs`` plus the small world's settings.

        With ``small``, ``world_config`` becomes the small config and the small world's
        env settings apply unless ``kwargs`` names them.
        """
        if not small:
            return dict(kwargs)
        return {**self.small_env_kwargs, "world_config": self.config(small=True), **kwargs}


_SPECS: dict[str, WorldSpec] = {
    "office": WorldSpec(
        "office",
        office,
        office.OfficeConfig,
        "mrlsp_env.office_v0",
        lambda cfg: (int(cfg.rows), int(cfg.cols)),
    ),
    "maze": WorldSpec(
        "maze",
        maze,
        maze.MazeConfig,
        "mrlsp_env.maze_v0",
        maze.grid_shape,
        {"goal_radius_steps": 1.0},
    ),
}
#: The world kinds, in the order tables list them.
WORLD_KINDS: tuple[str, ...] = tuple(_SPECS)


def spec(kind: str) -> WorldSpec:
    """The :class:`WorldSpec` of ``kind``; ``ValueError`` naming the kinds otherwise."""
    try:
        return _SPECS[kind]
    except (KeyError, TypeError):
        raise ValueError(f"world kind must be one of {WORLD_KINDS}, got {kind!r}") from None


def make(kind: str, small: bool = False, **kwargs: Any) -> Any:
    """The ``ParallelEnv`` of world ``kind``.

    Args:
        kind: ``"office"`` or ``"maze"``.
        small: Use the small test-size world (and the env settings it needs).
        **kwargs: Env keyword arguments (``num_robots``, ``camera``, ... as in the env
            card).

    Raises:
        ValueError: an unknown kind, or a bad env argument (named by the env).
    """
    import importlib

    world = spec(kind)
    module = importlib.import_module(world.env_module)
    return module.parallel_env(**world.env_kwargs(small, **kwargs))
