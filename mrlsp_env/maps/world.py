"""The frozen ``World`` value that every generator returns.

Conventions (the same everywhere in the package):

* Grids are ``numpy`` arrays indexed ``[row, col]``.
* World coordinates are metres with ``x = col * resolution_m`` and
  ``y = row * resolution_m``: ``x`` grows with the column, ``y`` grows with the row.
  In a top-down picture row 0 is the top row, so ``+y`` points down the image.
  Headings (``yaw``) are radians measured from ``+x`` towards ``+y``.
* Occupancy values: unknown = -1, free = 0, occupied = 1. A true map holds no unknown.
"""

from __future__ import annotations

import enum
import hashlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

UNKNOWN = -1
FREE = 0
OCCUPIED = 1

GENERATOR_VERSIONS: dict[str, int] = {"office": 2, "maze": 1}
"""Version of each world kind's generator: bumped whenever a seed's world changes.

It is part of :meth:`World.fingerprint` and is stored with data sets, weights and
policies made from the worlds, so that they cannot be mixed with worlds of another
version without an error. History: office 2 (hallways may close loops, lines grow
towards the farthest boundary first, the reference's spacing bands, connecting rooms at
the open ends of parallel hallway pairs, start-goal pairs drawn uniformly); office 1 and
maze 1, the first generators.
"""


def generator_version(kind: str) -> int:
    """Return the generator version of world ``kind``; ``ValueError`` for an unknown kind."""
    try:
        return GENERATOR_VERSIONS[kind]
    except KeyError:
        raise ValueError(
            f"world kind must be one of {tuple(GENERATOR_VERSIONS)}, got {kind!r}"
        ) from None


def version_mismatch(kind: str, stored: int | None) -> str | None:
    """Why something made from ``kind`` worlds of generator ``stored`` does not fit, or None.

    Args:
        kind: World kind.
        stored: The generator version it was made from; ``None`` (written before versions
            were recorded) counts as 1.

    Returns:
        ``None`` when ``stored`` is the current version, else a clause for an error
        message: ``"made from office worlds of generator version 1, but this code
        generates version 2; the worlds differ"``.
    """
    stored = 1 if stored is None else int(stored)
    current = generator_version(kind)
    if stored == current:
        return None
    return (
        f"made from {kind} worlds of generator version {stored}, but this code generates"
        f" version {current}; the worlds differ"
    )


class Semantic(enum.IntEnum):
    """Semantic class of a cell of the true map."""

    OUTSIDE = 0
    """Solid space outside the building (occupied)."""
    HALLWAY = 1
    ROOM = 2
    DOOR = 3
    CLUTTER = 4
    """Tables and other obstacles inside rooms (occupied)."""
    HALLWAY_WALL = 5
    """Wall cells that face a hallway (occupied)."""
    ROOM_WALL = 6
    """Wall cells that face only rooms (occupied)."""
    MAZE_FLOOR = 7
    MAZE_PATH = 8
    """Floor of the maze's guide path, drawn green (free)."""
    MAZE_WALL = 9


OCCUPIED_CLASSES: frozenset[Semantic] = frozenset(
    {
        Semantic.OUTSIDE,
        Semantic.CLUTTER,
        Semantic.HALLWAY_WALL,
        Semantic.ROOM_WALL,
        Semantic.MAZE_WALL,
    }
)


def class_mask(semantic: np.ndarray, classes: Iterable[int]) -> np.ndarray:
    """``np.isin(semantic, classes)`` for a semantic grid; a table lookup for ``uint8`` grids."""
    values = [int(c) for c in classes]
    if semantic.dtype != np.uint8:
        return np.isin(semantic, np.array(values, dtype=np.int64))
    table = np.zeros(256, dtype=bool)
    table[np.array(values, dtype=np.int64)] = True
    return table[semantic]


def occupancy_from_semantic(semantic: np.ndarray) -> np.ndarray:
    """Return the ``int8`` occupancy grid (0 free, 1 occupied) implied by a semantic grid."""
    return class_mask(semantic, OCCUPIED_CLASSES).astype(np.int8)


@dataclass(frozen=True)
class Pose:
    """A planar pose in world metres.

    Attributes:
        x: Position along the columns [m].
        y: Position along the rows [m].
        yaw: Heading [rad], from ``+x`` towards ``+y``.
    """

    x: float
    y: float
    yaw: float = 0.0

    @classmethod
    def from_cell(cls, row: int, col: int, resolution_m: float, yaw: float = 0.0) -> Pose:
        """Return the pose at the centre of cell ``(row, col)``."""
        return cls(x=float(col) * resolution_m, y=float(row) * resolution_m, yaw=float(yaw))

    def cell(self, resolution_m: float) -> tuple[int, int]:
        """Return the ``(row, col)`` of the cell that holds this pose."""
        return int(round(self.y / resolution_m)), int(round(self.x / resolution_m))


def _frozen_copy(array: np.ndarray, dtype: Any) -> np.ndarray:
    out = np.array(array, dtype=dtype, copy=True, order="C")
    out.flags.writeable = False
    return out


@dataclass(frozen=True, eq=False)
class World:
    """A generated world: the true map and where the robots start and must go.

    Instances are immutable: the arrays are read-only copies. Two worlds compare
    equal when every array and every field is identical, bit for bit.

    Attributes:
        kind: Generator name, ``"office"`` or ``"maze"``.
        seed: The seed the world was generated from.
        occupancy: ``int8[rows, cols]`` true map, 0 free and 1 occupied.
        semantic: ``uint8[rows, cols]`` values of :class:`Semantic`.
        resolution_m: Cell size [m].
        start: Pose all robots start from (after the start rule of the config).
        goal: Goal pose.
        generator_start: The generator's own start pose, before the start rule.
        guide_path: ``int64[k, 2]`` cells ``(row, col)`` of the maze's guide path
            (empty for worlds without one).
        params: The frozen config the world was generated with.
    """

    kind: str
    seed: int
    occupancy: np.ndarray
    semantic: np.ndarray
    resolution_m: float
    start: Pose
    goal: Pose
    generator_start: Pose
    params: Any
    guide_path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))

    def __post_init__(self) -> None:
        """Freeze the arrays and check that the fields agree with each other."""
        occupancy = _frozen_copy(self.occupancy, np.int8)
        semantic = _frozen_copy(self.semantic, np.uint8)
        guide_path = _frozen_copy(np.asarray(self.guide_path).reshape(-1, 2), np.int64)
        if occupancy.ndim != 2:
            raise ValueError(f"occupancy must be 2-D [rows, cols], got shape {occupancy.shape}")
        if semantic.shape != occupancy.shape:
            raise ValueError(
                f"semantic shape {semantic.shape} differs from occupancy shape {occupancy.shape}"
            )
        if not np.isin(occupancy, (FREE, OCCUPIED)).all():
            raise ValueError("occupancy of a true map must hold only 0 (free) and 1 (occupied)")
        if not (np.isfinite(self.resolution_m) and self.resolution_m > 0):
            raise ValueError(
                f"resolution_m must be a positive finite number, got {self.resolution_m}"
            )
        object.__setattr__(self, "occupancy", occupancy)
        object.__setattr__(self, "semantic", semantic)
        object.__setattr__(self, "guide_path", guide_path)
        object.__setattr__(self, "resolution_m", float(self.resolution_m))
        for name in ("start", "goal", "generator_start"):
            row, col = self.cell_of(getattr(self, name))
            if not self.in_bounds(row, col) or occupancy[row, col] != FREE:
                raise ValueError(f"{name} {getattr(self, name)} is not on a free cell")

    @property
    def shape(self) -> tuple[int, int]:
        """``(rows, cols)`` of the grids."""
        return self.occupancy.shape  # type: ignore[return-value]

    @property
    def start_cell(self) -> tuple[int, int]:
        """``(row, col)`` of :attr:`start`."""
        return self.cell_of(self.start)

    @property
    def goal_cell(self) -> tuple[int, int]:
        """``(row, col)`` of :attr:`goal`."""
        return self.cell_of(self.goal)

    def cell_of(self, pose: Pose) -> tuple[int, int]:
        """Return the ``(row, col)`` cell that holds ``pose``."""
        return pose.cell(self.resolution_m)

    def to_metres(self, row: float, col: float) -> tuple[float, float]:
        """Return ``(x, y)`` [m] of the centre of cell ``(row, col)``."""
        return float(col) * self.resolution_m, float(row) * self.resolution_m

    def in_bounds(self, row: int, col: int) -> bool:
        """Whether ``(row, col)`` lies inside the grid."""
        rows, cols = self.shape
        return 0 <= row < rows and 0 <= col < cols

    def fingerprint(self) -> str:
        """Return a SHA-256 digest of every array and field and the generator version."""
        h = hashlib.sha256()
        version = GENERATOR_VERSIONS.get(self.kind)
        h.update(f"{self.kind}|v{version}|{self.seed}|{self.resolution_m!r}|{self.shape}".encode())
        for pose in (self.start, self.goal, self.generator_start):
            h.update(repr((pose.x, pose.y, pose.yaw)).encode())
        for array in (self.occupancy, self.semantic, self.guide_path):
            h.update(array.tobytes())
        h.update(repr(self.params).encode())
        return h.hexdigest()

    def __eq__(self, other: object) -> bool:
        """Bit-for-bit equality of arrays and fields."""
        if not isinstance(other, World):
            return NotImplemented
        return (
            self.kind == other.kind
            and self.seed == other.seed
            and self.resolution_m == other.resolution_m
            and self.start == other.start
            and self.goal == other.goal
            and self.generator_start == other.generator_start
            and self.params == other.params
            and np.array_equal(self.occupancy, other.occupancy)
            and np.array_equal(self.semantic, other.semantic)
            and np.array_equal(self.guide_path, other.guide_path)
        )

    __hash__ = None  # type: ignore[assignment]
