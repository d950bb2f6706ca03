"""Office floorplan: straight hallways that may close loops, lined with rooms.

This is the office world of DESIGN.md section 3, after the reference generator "office2"
of Khanal and Stein (ICRA 2023), itself after Stein et al. (LSP, CoRL 2018) (ref). The
default is a 500 x 300 grid of 0.5 m cells (250 m x 150 m). The generator works in five
stages, all driven by one ``numpy`` generator seeded with ``seed``:

1. Hallway network (as the reference's ``generate_random_lines``). Up to
   ``max_hallways`` straight one-cell lines. Each try draws a random interior point
   (more than ``boundary_margin_cells`` from every edge) and grows a line from it to
   the boundary margin, trying the four
   axis directions from the farthest boundary to the nearest. A direction is skipped
   when its line would run in a barred row (horizontal) or column (vertical), and is
   accepted when its line touches an accepted line (8-connected), so that all lines
   stay one connected network; a line may cross several others, so hallways can close
   loops. An accepted line bars the ``min_hallway_spacing_cells`` rows (or columns) on
   either side of it to parallel lines, and a band of as many cells behind its start
   to perpendicular ones. The lines are then dilated to ``hallway_width_cells``
   (:attr:`Semantic.HALLWAY`).
2. Connecting rooms (the reference's "special rooms"). Two parallel hallways whose
   centrelines are ``connecting_distance_min_cells`` to ``connecting_distance_max_cells``
   apart, both crossed by a third hallway, are walked along from that crossing on each
   side. Where the walk reaches the end of one of the two before meeting another
   hallway across the gap, and more than a room's length from the crossing, a room of
   ``room_length_max_cells`` fills the gap at that end, with a door onto each hallway at
   opposite corners (at most ``max_connecting_rooms_per_pair`` per crossing). With the
   hallway loops, they are the loops of the floorplan.
3. Rooms. An end room caps each end of every hallway where it fits, its door centred
   on the hallway's end (as the reference). Then rooms of depth ``room_depth_cells`` and
   random length line both sides of every hallway, one wall away from it; neighbours
   share one wall. Each has one door of ``door_width_cells`` in its hallway-facing wall,
   ``door_corner_gap_cells`` from one of its corners, placed only where the hallway runs
   alongside so the door opens fully into it. No room overlaps a hallway, a room or the
   wall ring of either.
4. Tables (:attr:`Semantic.CLUTTER`): up to ``max_tables_per_room`` per room, sides from
   ``table_sides_cells``, at least ``table_clearance_cells`` free cells from the walls
   and not touching each other, so every room stays connected.
5. Walls and poses. Occupied cells 8-adjacent to hallway or door cells become
   :attr:`Semantic.HALLWAY_WALL`, those adjacent only to room cells
   :attr:`Semantic.ROOM_WALL`; the rest stays :attr:`Semantic.OUTSIDE`. Free space is
   one 8-connected component by construction; any pocket that is not (none is known) is
   filled. Start and goal: pairs of free cells are drawn uniformly and the first pair at
   least ``min_start_goal_path_cells`` apart by shortest path is kept (rejection
   sampling, as the reference). Unlike the reference, both cells are drawn from cells
   farther than ``start_goal_clearance_cells`` (2) from every obstacle, so that robots
   never start against a wall. The start rule of ``start_mode`` then places the robots.

How close the worlds come to the reference's: ``python -m benchmarks.world_stats``
(``benchmarks/results/worlds.md``). Changes that alter the world of a seed bump
:data:`~mrlsp_env.maps.world.GENERATOR_VERSIONS`.

Example:
    >>> from mrlsp_env.maps import office
    >>> world = office.generate(0, office.OfficeConfig.small())
    >>> world.shape
    (64, 48)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mrlsp_env import grid
from mrlsp_env.maps.common import check_seed, place_start_and_goal
from mrlsp_env.maps.office_config import OfficeConfig
from mrlsp_env.maps.office_hallways import Rect, _hallways
from mrlsp_env.maps.office_hallways import _Hallway as _Hallway
from mrlsp_env.maps.office_rooms import (
    _classify_walls,
    _connecting_rooms,
    _end_rooms,
    _fill_unreachable,
    _side_rooms,
    _tables,
)
from mrlsp_env.maps.world import FREE, Semantic, World, occupancy_from_semantic

__all__ = ["OfficeConfig", "OfficeLayout", "generate", "generate_with_layout"]

# Bounded retries, so that generation always ends. They are not config fields because
# they change no property of the worlds, only how hard the generator tries.
_LAYOUT_ATTEMPTS = 10
"""Whole layouts drawn before giving up on a start-goal pair that is far enough apart."""
_START_ATTEMPTS = 100
"""Start-goal pairs drawn per layout, each checked with one distance field."""


def _start_goal(
    rng: np.random.Generator, occupancy: np.ndarray, cfg: OfficeConfig
) -> tuple[tuple[int, int], tuple[int, int], np.ndarray] | None:
    """Draw a start and a goal far enough apart by path; None when none is found.

    Returns:
        ``(start, goal, path)`` with ``path`` the ``int64[k, 2]`` shortest path
        from start to goal, or None.
    """
    free = occupancy == FREE
    pool = free
    if cfg.start_goal_clearance_cells > 0:
        clear = free & ~grid.inflate(~free, float(cfg.start_goal_clearance_cells))
        if clear.any():
            pool = clear
    cells = np.flatnonzero(pool)
    if cells.size < 2:
        return None
    cols = occupancy.shape[1]
    # Pairs are drawn uniformly and kept when far enough apart (rejection sampling, as
    # the reference): every pair at least the least path length apart is equally likely.
    for _ in range(_START_ATTEMPTS):
        start_index, goal_index = (int(v) for v in rng.choice(cells.size, size=2, replace=False))
        start, goal = divmod(int(cells[start_index]), cols), divmod(int(cells[goal_index]), cols)
        dist = grid.distance_field(free, [start])
        if dist[goal] >= cfg.min_start_goal_path_cells:
            return start, goal, grid.shortest_path(dist, goal)
    return None


def _resolve(cfg: object) -> OfficeConfig:
    """Return ``cfg``, or the default config for None; reject anything else."""
    if cfg is None:
        return OfficeConfig()
    if not isinstance(cfg, OfficeConfig):
        raise TypeError(f"cfg must be an OfficeConfig or None, got {type(cfg).__name__}")
    return cfg


@dataclass(frozen=True)
class OfficeLayout:
    """The parts an office was built from, for statistics and tests.

    Attributes:
        hallways: Hallway centrelines as inclusive ``(row0, row1, col0, col1)`` boxes of
            one-cell lines, in the order they were accepted.
        rooms: Every room as a half-open ``(row0, row1, col0, col1)`` block.
        connecting_rooms: How many of :attr:`rooms` (the first ones) are connecting
            rooms with a door onto each of two hallways.
    """

    hallways: tuple[tuple[int, int, int, int], ...]
    rooms: tuple[Rect, ...]
    connecting_rooms: int


def _floorplan(
    rng: np.random.Generator, cfg: OfficeConfig
) -> tuple[np.ndarray, OfficeLayout] | None:
    """Draw one floorplan's semantic grid (stages 1-5 but the poses); None if no hallway."""
    halls = _hallways(rng, cfg)
    if not halls:
        return None
    semantic = np.zeros((cfg.rows, cfg.cols), dtype=np.uint8)  # all Semantic.OUTSIDE
    half = cfg.hallway_width_cells // 2
    for hall in halls:
        r0, r1, c0, c1 = hall.box()
        semantic[r0 - half : r1 + half + 1, c0 - half : c1 + half + 1] = Semantic.HALLWAY
    rooms = _connecting_rooms(semantic, halls, cfg)
    connecting = len(rooms)
    rooms += _end_rooms(rng, semantic, halls, cfg)
    rooms += _side_rooms(rng, semantic, halls, cfg)
    _tables(rng, semantic, rooms, cfg)
    _fill_unreachable(semantic, halls)
    _classify_walls(semantic)
    layout = OfficeLayout(tuple(h.box() for h in halls), tuple(rooms), connecting)
    return semantic, layout


def _start_heading(path: np.ndarray) -> float:
    """Heading [rad] of a path's first step (0 for a one-cell path)."""
    d_row, d_col = (float(v) for v in path[min(1, len(path) - 1)] - path[0])
    return math.atan2(d_row, d_col) if (d_row or d_col) else 0.0


def generate(seed: int, cfg: OfficeConfig | None = None) -> World:
    """Generate an office floorplan world; a pure function of ``(seed, cfg)``.

    Args:
        seed: Non-negative integer seed of the world's single ``numpy`` generator.
        cfg: Generator parameters; ``OfficeConfig()`` (the reference office) when None.

    Returns:
        A :class:`World` of kind ``"office"``. Its semantic grid holds
        :attr:`Semantic.HALLWAY`, :attr:`Semantic.ROOM` and :attr:`Semantic.DOOR`
        (free), and :attr:`Semantic.CLUTTER`, :attr:`Semantic.HALLWAY_WALL`,
        :attr:`Semantic.ROOM_WALL` and :attr:`Semantic.OUTSIDE` (occupied). Free space
        is one 8-connected component. ``generator_start`` and ``goal`` are free cells
        at least ``cfg.min_start_goal_path_cells`` apart by shortest path; the generator
        start heads along that path. ``start`` follows ``cfg.start_mode``.

    Raises:
        TypeError: ``seed`` is not an integer or ``cfg`` is not an
            :class:`OfficeConfig`.
        ValueError: ``seed`` is negative.
        RuntimeError: no layout drawn from ``seed`` has two free cells
            ``cfg.min_start_goal_path_cells`` apart (the config asks for a path longer
            than its map can hold).
    """
    return generate_with_layout(seed, cfg)[0]


def generate_with_layout(seed: int, cfg: OfficeConfig | None = None) -> tuple[World, OfficeLayout]:
    """Return :func:`generate`'s world and the :class:`OfficeLayout` it was built from.

    Same arguments, draws and errors as :func:`generate`.
    """
    seed = check_seed(seed)
    cfg = _resolve(cfg)
    rng = np.random.default_rng(seed)
    # Draw order (part of the seed contract): hallways, end rooms, side rooms, tables,
    # start and goal; all of it again for each new layout. Connecting rooms draw none.
    for _ in range(_LAYOUT_ATTEMPTS):
        drawn = _floorplan(rng, cfg)
        if drawn is None:
            continue
        semantic, layout = drawn
        occupancy = occupancy_from_semantic(semantic)
        found = _start_goal(rng, occupancy, cfg)
        if found is not None:
            break
    else:
        raise RuntimeError(
            f"no office drawn from seed {seed} has two free cells "
            f"min_start_goal_path_cells = {cfg.min_start_goal_path_cells} apart; "
            "lower it or enlarge the map"
        )

    start_cell, goal_cell, path = found
    res = cfg.resolution_m
    start, goal, generator_start = place_start_and_goal(
        occupancy, start_cell, _start_heading(path), goal_cell, res, cfg.start_mode
    )
    world = World(
        kind="office",
        seed=seed,
        occupancy=occupancy,
        semantic=semantic,
        resolution_m=res,
        start=start,
        goal=goal,
        generator_start=generator_start,
        params=cfg,
    )
    return world, layout
