"""Sensing and motion: the laser, the panoramic camera and the holonomic motion model.

Thin, validated wrappers over the Rust core (``mrlsp_env._core``); DESIGN.md section 4.

Conventions. Positions are in grid cells, float ``(row, col)``; the centre of cell
``(r, c)`` is exactly ``(r, c)``, so a cell covers ``[r - 0.5, r + 0.5) x [c - 0.5, c + 0.5)``.
Bearings and headings are radians from ``+x`` (increasing column) towards ``+y``
(increasing row): a direction ``theta`` moves ``(d_row, d_col) = (sin theta, cos theta)``.
Occupancy grids are ``int8`` with unknown -1, free 0, occupied 1.

Cell traversal. Rays and segments visit the cells they pass through in order (an exact
supercover traversal after Amanatides and Woo, 1987). When a ray passes exactly through
a cell corner (within 1e-9 cells), as diagonal rays from cell centres do, it steps
diagonally without visiting the two side cells that touch the corner; light (laser and
camera) is blocked there if **both** side cells are occupied, motion if **either** side
cell is not free.

Example:
    >>> import numpy as np
    >>> from mrlsp_env import sensing
    >>> occupancy = np.zeros((5, 7), dtype=np.int8)
    >>> occupancy[:, 6] = 1
    >>> seen = sensing.Laser(num_beams=64, range_cells=10.0).observe(occupancy, (2, 2))
    >>> int(seen[2, 6]), int(seen[2, 5])  # the wall due east, the free cell before it
    (1, 0)
    >>> new, travelled = sensing.move(occupancy, [(2.0, 2.0)], [0], step_cells=1.8)
    >>> new.tolist(), travelled.tolist()
    ([[2.0, 3.8]], [1.8])
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from mrlsp_env import _core
from mrlsp_env.checks import ArgumentTypeError, cell_array, check_int, int8_grid
from mrlsp_env.maps.world import OCCUPIED_CLASSES, Semantic
from mrlsp_env.palette import (
    CAMERA_APPROACH_WALL,
    CAMERA_CEILING_RGB,
    CAMERA_FACING_WALLS,
    CAMERA_FLOOR_RGB,
    CAMERA_WALL_RGB,
    RGB,
)

__all__ = [
    "CAMERA_APPROACH_WALL",
    "CAMERA_CEILING_RGB",
    "CAMERA_FACING_WALLS",
    "CAMERA_FLOOR_RGB",
    "CAMERA_WALL_RGB",
    "SHADE_FAR",
    "SHADE_LENGTH_M",
    "Camera",
    "CameraConfig",
    "ColumnHits",
    "Laser",
    "action_masks",
    "depth_shade",
    "move",
    "move_offsets",
    "segment_cells",
    "segment_clear",
]

#: Depth shading: colours seen ``d`` metres away are multiplied by
#: ``SHADE_FAR + (1 - SHADE_FAR) * exp(-d / SHADE_LENGTH_M)`` and rounded.
SHADE_FAR = 0.3
SHADE_LENGTH_M = 25.0


def depth_shade(distance_m: float | np.ndarray) -> float | np.ndarray:
    """Return the factor that darkens a colour seen ``distance_m`` metres away.

    Args:
        distance_m: Horizontal distance [m], scalar or array.

    Returns:
        ``0.3 + 0.7 * exp(-distance_m / 25)``: 1 at the camera, tending to 0.3.
    """
    return SHADE_FAR + (1.0 - SHADE_FAR) * np.exp(-np.asarray(distance_m) / SHADE_LENGTH_M)


# ---------------------------------------------------------------------------------
# Argument checks shared by the wrappers.


def _positions(name: str, positions: Any) -> np.ndarray:
    array = np.asarray(positions)
    if array.size == 0:
        return np.zeros((0, 2), dtype=np.float64)
    if array.ndim == 1 and array.shape[0] == 2:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name} must be a list of (row, col) positions, got shape {array.shape}")
    if array.dtype.kind not in "fiu":
        raise TypeError(f"{name} must hold real (row, col) positions, got dtype {array.dtype}")
    return np.ascontiguousarray(array, dtype=np.float64)


def _point(name: str, point: Sequence[float]) -> tuple[float, float]:
    array = np.asarray(point, dtype=np.float64)
    if array.shape != (2,):
        raise ValueError(f"{name} must be one (row, col) position, got shape {array.shape}")
    return float(array[0]), float(array[1])


def _integer(name: str, value: Any, lowest: int) -> int:
    return check_int(name, value, lowest)


def _real(name: str, value: Any) -> float:
    """A real number that is not NaN (infinities are the core's to refuse, by name)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentTypeError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if math.isnan(value):
        raise ValueError(f"{name} must be a number, got nan")
    return value


# ---------------------------------------------------------------------------------
# Laser.


class Laser:
    """A 2-D laser scanner of ``num_beams`` beams over 360 degrees, perfect within range.

    The sensor sits at the centre of the robot's cell. Beam ``k`` has bearing
    ``2 pi k / num_beams`` and visits the cells of its ray in order while the distance
    from the sensor to where the ray enters the cell is at most ``range_cells``: a cell
    outside the grid ends the beam; free cells are observed free; the first occupied
    cell is observed occupied and ends the beam; at a corner whose two side cells are
    both occupied, both are observed occupied and the beam ends. The reference setting
    (MR-LSP) is 1024 beams and 12 m, i.e. 24 cells at 0.5 m or 40 cells at 0.3 m.

    The beams are precomputed once, merged into a prefix tree of cell offsets, so
    build one ``Laser`` and reuse it. Instances pickle (they are rebuilt from
    ``(num_beams, range_cells)``).

    Args:
        num_beams: Number of beams, at least 1.
        range_cells: Range [cells], finite and non-negative (at most 4096).
    """

    __slots__ = ("_core",)

    def __init__(self, num_beams: int = 1024, range_cells: float = 24.0) -> None:
        """Precompute the beams; see the class docstring for the arguments."""
        num_beams = _integer("num_beams", num_beams, 1)
        range_cells = _real("range_cells", range_cells)
        self._core = _core.Laser(num_beams, range_cells)

    @property
    def num_beams(self) -> int:
        """Number of beams."""
        return self._core.num_beams

    @property
    def range_cells(self) -> float:
        """Range [cells]."""
        return self._core.range_cells

    def scan(self, occupancy: np.ndarray, known: np.ndarray, cells: Any) -> np.ndarray:
        """Return ``known`` merged with what robots at ``cells`` observe in ``occupancy``.

        Merging: occupied wins over free wins over unknown, i.e. the elementwise
        ``max(known, observed)``.

        Args:
            occupancy: ``int8[rows, cols]`` true map, 0 free and 1 occupied.
            known: ``int8[rows, cols]`` team map, -1 unknown, 0 free, 1 occupied.
            cells: ``int64[n, 2]`` integer ``(row, col)`` cells of the robots (round
                float positions first), or one ``(row, col)``.

        Returns:
            A fresh ``int8[rows, cols]`` map; ``known`` is not modified.

        Raises:
            TypeError: a grid is not ``int8`` or ``cells`` are not integers.
            ValueError: wrong shapes, or values outside the allowed ones.
            IndexError: a cell lies outside the grid.
        """
        occupancy = int8_grid("occupancy", occupancy)
        known = int8_grid("known", known)
        return self._core.scan(occupancy, known, cell_array("cells", cells))

    def observe(self, occupancy: np.ndarray, cell: Sequence[int]) -> np.ndarray:
        """Return what a robot in ``cell`` observes, on an otherwise unknown map.

        Args:
            occupancy: ``int8[rows, cols]`` true map, 0 free and 1 occupied.
            cell: Integer ``(row, col)`` of the robot.

        Returns:
            ``int8[rows, cols]``: -1 unobserved, 0 observed free, 1 observed occupied.
        """
        occupancy = int8_grid("occupancy", occupancy)
        unknown = np.full(occupancy.shape, -1, dtype=np.int8)
        return self._core.scan(occupancy, unknown, cell_array("cell", [cell]))

    def beam_offsets(self, k: int) -> np.ndarray:
        """Return ``int64[m, 2]`` cell offsets of beam ``k``, from the sensor's own cell."""
        return self._core.beam_offsets(_integer("k", k, 0))

    def __reduce__(self) -> tuple[type[Laser], tuple[int, float]]:
        """Pickle as the constructor arguments."""
        return (Laser, (self.num_beams, self.range_cells))

    def __eq__(self, other: object) -> bool:
        """Lasers with the same beams and range are equal."""
        if not isinstance(other, Laser):
            return NotImplemented
        return (self.num_beams, self.range_cells) == (other.num_beams, other.range_cells)

    def __hash__(self) -> int:
        """Hash of the constructor arguments."""
        return hash((self.num_beams, self.range_cells))

    def __repr__(self) -> str:
        """``Laser(num_beams=..., range_cells=...)``."""
        return f"Laser(num_beams={self.num_beams}, range_cells={self.range_cells})"


# ---------------------------------------------------------------------------------
# Camera.


def _rgb_table(name: str, palette: Mapping[Any, Sequence[int]]) -> np.ndarray:
    table = np.zeros((256, 3), dtype=np.uint8)
    for key, rgb in palette.items():
        cls = int(key)
        if not 0 <= cls < 256:
            raise ValueError(f"{name}: class {key!r} is outside 0..255")
        colour = np.asarray(rgb)
        if colour.shape != (3,) or not ((colour >= 0) & (colour <= 255)).all():
            raise ValueError(f"{name}[{key!r}] must be an (r, g, b) triple of 0..255, got {rgb!r}")
        table[cls] = colour
    return table


@dataclasses.dataclass(frozen=True)
class CameraConfig:
    """Geometry and colours of the panoramic camera.

    Attributes:
        height: Image height [pixels].
        width: Image width [pixels]; the columns span the full circle of bearings.
        vertical_fov_deg: Vertical field of view [degrees], in (0, 180).
        camera_height_m: Height of the camera above the floor [m].
        wall_height_m: Height of the walls [m], above ``camera_height_m``.
        resolution_m: Cell size of the worlds it renders [m] (use the world's
            ``resolution_m``: 0.5 for offices, 0.3 for mazes).
        wall_rgb: Wall colour of each solid class.
        floor_rgb: Floor colour of each free class.
        ceiling_rgb: Ceiling colour.
    """

    height: int = 128
    width: int = 512
    vertical_fov_deg: float = 90.0
    camera_height_m: float = 1.0
    wall_height_m: float = 2.5
    resolution_m: float = 0.5
    wall_rgb: Mapping[Semantic, RGB] = dataclasses.field(
        default_factory=lambda: dict(CAMERA_WALL_RGB)
    )
    floor_rgb: Mapping[Semantic, RGB] = dataclasses.field(
        default_factory=lambda: dict(CAMERA_FLOOR_RGB)
    )
    ceiling_rgb: RGB = CAMERA_CEILING_RGB

    def __post_init__(self) -> None:
        """Check the field types; the values are checked when a camera is built."""
        _integer("height", self.height, 1)
        _integer("width", self.width, 1)
        for name in ("vertical_fov_deg", "camera_height_m", "wall_height_m", "resolution_m"):
            _real(name, getattr(self, name))


class ColumnHits(NamedTuple):
    """What each column's ray hits.

    Attributes:
        distance_cells: ``float64[width]`` horizontal distance to where the ray enters
            the hit cell [cells].
        hit_class: ``uint8[width]`` semantic class of the hit cell.
        wall_class: ``uint8[width]`` class whose wall colour the column shows.
    """

    distance_cells: np.ndarray
    hit_class: np.ndarray
    wall_class: np.ndarray


class Camera:
    """Panoramic RGB camera rendered from a world's semantic grid by ray casting.

    Column ``j`` looks along the world bearing ``2 pi (j + 0.5) / width`` (whatever the
    robot's heading; roll the image to get a robot-centred view) and row ``i`` along the
    elevation ``phi_i = vfov / 2 - (i + 0.5) vfov / height``. Each column casts one ray
    from the robot's exact position to the first solid cell (:data:`OCCUPIED_CLASSES`;
    leaving the grid counts as an ``OUTSIDE`` wall), at horizontal distance ``D``. Rows
    with ``-atan(h_cam / D) <= phi <= atan((h_wall - h_cam) / D)`` show the wall in
    :data:`CAMERA_WALL_RGB` of the hit class, except that hallway and room walls show
    the colour :data:`CAMERA_APPROACH_WALL` gives for the last free cell before the
    hit (tan from a room, grey from a hallway or door). Rows above show the ceiling;
    rows below show the floor ``d = h_cam / tan(-phi)`` along the ray, in
    :data:`CAMERA_FLOOR_RGB` of the cell there. Wall and floor colours are multiplied by
    :func:`depth_shade` of their distance.

    Instances pickle (they are rebuilt from their config).

    Args:
        config: Geometry and colours; :class:`CameraConfig` defaults if omitted.
        threads: Most threads :meth:`render` draws with by default (the images do not
            depend on it).
        **overrides: Fields of :class:`CameraConfig` to replace, e.g.
            ``Camera(resolution_m=world.resolution_m)``.

    Example:
        >>> import numpy as np
        >>> from mrlsp_env.maps.world import Semantic
        >>> semantic = np.full((9, 9), Semantic.HALLWAY_WALL, dtype=np.uint8)
        >>> semantic[1:8, 1:8] = Semantic.HALLWAY
        >>> camera = Camera(height=16, width=64)
        >>> camera.render(semantic, [(4.0, 4.0)]).shape
        (1, 16, 64, 3)
    """

    __slots__ = ("_config", "_core", "_threads")

    def __init__(
        self, config: CameraConfig | None = None, threads: int = 2, **overrides: Any
    ) -> None:
        """Build the camera's tables; see the class docstring for the arguments."""
        self._threads = _integer("threads", threads, 1)
        config = CameraConfig() if config is None else config
        if not isinstance(config, CameraConfig):
            raise TypeError(f"config must be a CameraConfig, got {type(config).__name__}")
        if overrides:
            config = dataclasses.replace(config, **overrides)
        solid = np.zeros(256, dtype=np.uint8)
        solid[[int(c) for c in OCCUPIED_CLASSES]] = 1
        facing = np.zeros(256, dtype=np.uint8)
        facing[[int(c) for c in CAMERA_FACING_WALLS]] = 1
        approach = np.full(256, -1, dtype=np.int16)
        for floor, wall in CAMERA_APPROACH_WALL.items():
            approach[int(floor)] = int(wall)
        ceiling = _rgb_table("ceiling_rgb", {0: config.ceiling_rgb})[0]
        self._config = config
        self._core = _core.Camera(
            config.height,
            config.width,
            float(config.vertical_fov_deg),
            float(config.camera_height_m),
            float(config.wall_height_m),
            float(config.resolution_m),
            solid,
            facing,
            approach,
            _rgb_table("wall_rgb", config.wall_rgb),
            _rgb_table("floor_rgb", config.floor_rgb),
            np.ascontiguousarray(ceiling),
        )

    @property
    def config(self) -> CameraConfig:
        """The camera's geometry and colours."""
        return self._config

    @property
    def threads(self) -> int:
        """Default number of threads of :meth:`render`."""
        return self._threads

    @property
    def height(self) -> int:
        """Image height [pixels]."""
        return self._config.height

    @property
    def width(self) -> int:
        """Image width [pixels]."""
        return self._config.width

    def render(
        self, semantic: np.ndarray, positions: Any, threads: int | None = None
    ) -> np.ndarray:
        """Render one panorama per robot.

        Args:
            semantic: ``uint8[rows, cols]`` semantic grid of the true world.
            positions: ``float64[n, 2]`` robot positions ``(row, col)`` [cells], or one
                ``(row, col)``.
            threads: Most threads to draw with, :attr:`threads` if omitted (the result
                does not depend on it).

        Returns:
            ``uint8[n, height, width, 3]`` RGB images.

        Raises:
            TypeError: ``semantic`` is not ``uint8`` or positions are not numbers.
            ValueError: wrong shapes, NaN positions or a bad ``threads``.
            IndexError: a position lies outside the grid.
        """
        grid = np.asarray(semantic)
        if grid.dtype != np.uint8:
            raise TypeError(
                f"semantic must be a uint8 array of Semantic classes, got dtype {grid.dtype}"
            )
        if grid.ndim != 2:
            raise ValueError(f"semantic must be 2-D [rows, cols], got shape {grid.shape}")
        threads = self._threads if threads is None else _integer("threads", threads, 1)
        return self._core.render(
            np.ascontiguousarray(grid), _positions("positions", positions), threads
        )

    def column_hits(self, semantic: np.ndarray, position: Sequence[float]) -> ColumnHits:
        """Return what each column's ray hits from ``position`` (for tests and depth cues).

        Args:
            semantic: ``uint8[rows, cols]`` semantic grid.
            position: ``(row, col)`` [cells].
        """
        grid = np.asarray(semantic)
        if grid.dtype != np.uint8 or grid.ndim != 2:
            raise TypeError(f"semantic must be a 2-D uint8 array, got {grid.dtype} {grid.shape}")
        row, col = _point("position", position)
        return ColumnHits(*self._core.column_hits(np.ascontiguousarray(grid), row, col))

    def __reduce__(self) -> tuple[type[Camera], tuple[CameraConfig, int]]:
        """Pickle as the config and thread count."""
        return (Camera, (self._config, self._threads))

    def __repr__(self) -> str:
        """``Camera(CameraConfig(...), threads=...)``."""
        return f"Camera({self._config!r}, threads={self._threads})"


# ---------------------------------------------------------------------------------
# Motion.


def move_offsets(step_cells: float = 1.8, num_headings: int = 16) -> np.ndarray:
    """The displacement of each move of the motion model (what :func:`move` adds).

    The one source of the move geometry outside the simulator: planners that look ahead
    (the navigation layer, the RL observations) take their offsets from here, so that
    they cannot drift from what a move does.

    Args:
        step_cells: Step length [cells].
        num_headings: Number of headings.

    Returns:
        ``float64[num_headings, 2]``: row ``a`` is ``step_cells * (sin, cos)`` of
        ``2 pi a / num_headings``, the ``(row, col)`` displacement of action ``a``
        [cells] ("stay", action ``num_headings``, moves nothing and has no row).
    """
    step = _real("step_cells", step_cells)
    count = _integer("num_headings", num_headings, 1)
    headings = 2.0 * np.pi * np.arange(count) / count
    return step * np.column_stack([np.sin(headings), np.cos(headings)])


def move(
    occupancy: np.ndarray,
    positions: Any,
    actions: Any,
    step_cells: float = 1.8,
    num_headings: int = 16,
) -> tuple[np.ndarray, np.ndarray]:
    """Move every robot by one action of the holonomic motion model.

    Action ``a < num_headings`` moves ``step_cells`` in direction
    ``2 pi a / num_headings`` (by :func:`move_offsets`); action ``num_headings`` stays.
    A move is blocked (the
    robot stays put and travels 0) unless every cell of its segment is inside the grid
    and free (value 0) in ``occupancy``, with the motion corner rule. Robots do not
    collide with each other.

    Args:
        occupancy: ``int8[rows, cols]`` map that blocks moves (the true map).
        positions: ``float64[n, 2]`` positions ``(row, col)`` [cells].
        actions: ``int[n]`` actions in ``[0, num_headings]``.
        step_cells: Step length [cells].
        num_headings: Number of headings.

    Returns:
        ``(new_positions float64[n, 2], travelled_cells float64[n])``.

    Raises:
        ValueError: an action is out of range, shapes disagree, NaN positions.
        IndexError: a position lies outside the grid.
    """
    grid = int8_grid("occupancy", occupancy)
    where = _positions("positions", positions)
    acts = np.asarray(actions)
    if acts.ndim == 0:
        acts = acts[None]
    if acts.size and acts.dtype.kind not in "iu":
        raise TypeError(f"actions must be integers in [0, {num_headings}], got dtype {acts.dtype}")
    acts = np.ascontiguousarray(acts, dtype=np.int64)
    if acts.ndim != 1:
        raise ValueError(f"actions must be 1-D (one per robot), got shape {acts.shape}")
    return _core.move_robots(
        grid,
        where,
        acts,
        _real("step_cells", step_cells),
        _integer("num_headings", num_headings, 1),
    )


def action_masks(
    known: np.ndarray, positions: Any, step_cells: float = 1.8, num_headings: int = 16
) -> np.ndarray:
    """Return which actions keep each robot on known-free cells.

    Args:
        known: ``int8[rows, cols]`` map (the team's known map: unknown cells block).
        positions: ``float64[n, 2]`` positions ``(row, col)`` [cells].
        step_cells: Step length [cells].
        num_headings: Number of headings.

    Returns:
        ``int8[n, num_headings + 1]``: 1 where :func:`move` on ``known`` would not be
        blocked; the last column ("stay") is always 1.
    """
    return _core.action_masks(
        int8_grid("known", known),
        _positions("positions", positions),
        _real("step_cells", step_cells),
        _integer("num_headings", num_headings, 1),
    )


def segment_clear(grid: np.ndarray, start: Sequence[float], end: Sequence[float]) -> bool:
    """Return whether every cell on the segment from ``start`` to ``end`` is free.

    Uses the motion corner rule: both side cells of a corner crossing must be free too;
    cells outside the grid are not free.

    Args:
        grid: ``int8[rows, cols]`` map; only value 0 is free.
        start: ``(row, col)`` [cells].
        end: ``(row, col)`` [cells].
    """
    return _core.segment_clear(
        int8_grid("grid", grid), *_point("start", start), *_point("end", end)
    )


def segment_cells(start: Sequence[float], end: Sequence[float]) -> np.ndarray:
    """Return the cells the segment from ``start`` to ``end`` passes through, in order.

    Corner crossings step diagonally; their two side cells are not listed.

    Args:
        start: ``(row, col)`` [cells].
        end: ``(row, col)`` [cells].

    Returns:
        ``int64[k, 2]`` cells ``(row, col)``, from the cell of ``start`` to that of ``end``.
    """
    cells, _, _ = _core.segment_cells(*_point("start", start), *_point("end", end))
    return cells
