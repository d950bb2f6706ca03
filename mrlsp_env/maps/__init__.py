"""Seeded, pure world generators: ``office.generate(seed, cfg)`` and ``maze.generate(seed, cfg)``.

Each returns a frozen :class:`~mrlsp_env.maps.world.World`. :func:`generate` picks the
generator by name.
"""

from __future__ import annotations

from typing import Any

from mrlsp_env.maps import maze, office
from mrlsp_env.maps.world import (
    FREE,
    GENERATOR_VERSIONS,
    OCCUPIED,
    UNKNOWN,
    Pose,
    Semantic,
    World,
    generator_version,
    version_mismatch,
)

WORLD_KINDS: tuple[str, ...] = ("office", "maze")
_MODULES = {"office": office, "maze": maze}


def _module(kind: str) -> Any:
    try:
        return _MODULES[kind]
    except KeyError:
        raise ValueError(f"world kind must be one of {WORLD_KINDS}, got {kind!r}") from None


def generate(kind: str, seed: int, cfg: Any = None) -> World:
    """Generate the world of ``kind`` (``"office"`` or ``"maze"``) from ``seed``."""
    return _module(kind).generate(seed, cfg)


def small_config(kind: str) -> Any:
    """Return the small, fast test-size config of ``kind``."""
    module = _module(kind)
    return (module.OfficeConfig if kind == "office" else module.MazeConfig).small()


__all__ = [
    "FREE",
    "GENERATOR_VERSIONS",
    "OCCUPIED",
    "UNKNOWN",
    "WORLD_KINDS",
    "Pose",
    "Semantic",
    "World",
    "generate",
    "generator_version",
    "maze",
    "office",
    "small_config",
    "version_mismatch",
]
