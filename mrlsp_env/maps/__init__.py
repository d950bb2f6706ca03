"""Seeded, pure world generators: ``office.generate(seed, cfg)`` and ``maze.generate(seed, cfg)``.

Each returns a frozen :class:`~mrlsp_env.maps.world.World`.
"""

from mrlsp_env.maps.world import OCCUPIED, FREE, UNKNOWN, Pose, Semantic, World

__all__ = ["FREE", "OCCUPIED", "UNKNOWN", "Pose", "Semantic", "World"]
