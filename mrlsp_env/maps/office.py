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
import numbers
from dataclasses import dataclass

import numpy as np

from mrlsp_env import grid
from mrlsp_env.maps.common import (
    StartMode,
    check_positive_float,
    check_positive_int,
    check_seed,
    check_start_mode,
    place_start_and_goal,
)
from mrlsp_env.maps.world import FREE, Semantic, World, occupancy_from_semantic

__all__ = ["OfficeConfig", "OfficeLayout", "generate", "generate_with_layout"]

# Bounded retries, so that generation always ends. They are not config fields because
# they change no property of the worlds, only how hard the generator tries.
_LAYOUT_ATTEMPTS = 10
"""Whole layouts drawn before giving up on a start-goal pair that is far enough apart."""
_START_ATTEMPTS = 100
"""Start-goal pairs drawn per layout, each checked with one distance field."""

Rect = tuple[int, int, int, int]
"""``(row0, row1, col0, col1)``: a half-open block of grid cells."""


@dataclass(frozen=True)
class OfficeConfig:
    """Parameters of the office floorplan generator.

    The defaults reproduce the reference "office2" floorplan (DESIGN.md section 3):
    500 x 300 cells at 0.5 m. Use :meth:`small` for an office of a few dozen cells for
    fast tests. Every length is in grid cells.

    Attributes:
        rows: Grid rows [cells].
        cols: Grid columns [cells].
        resolution_m: Cell size [m].
        max_hallways: Most straight hallways in the network (fewer when candidates
            keep being rejected).
        hallway_tries: Random points drawn for hallway lines before the network is
            final (the reference's ``max_iter``).
        boundary_margin_cells: Hallway centrelines stay at least this far inside the
            grid edge [cells]; the margin holds the rooms of hallways near the edge.
            Must be at least ``hallway_width_cells // 2 + wall_thickness_cells`` so
            that hallways keep an outer wall.
        min_hallway_spacing_cells: An accepted line bars this many rows (or columns)
            on either side of it to parallel lines, so parallel centrelines are more
            than this far apart, and as many behind its start to perpendicular lines
            [cells]. At least ``hallway_width_cells``, so that hallways never merge.
        hallway_width_cells: Width of every hallway [cells]; odd, since each hallway
            is a one-cell line dilated by the same amount on both sides.
        room_depth_cells: Depth of the rooms along hallways, from the hallway-facing
            wall to the back wall [cells].
        room_length_min_cells: Shortest room along its hallway [cells]; at least
            ``door_width_cells + door_corner_gap_cells`` so the door fits.
        room_length_max_cells: Longest room along its hallway [cells].
        wall_thickness_cells: Thickness of walls between hallways and rooms and
            between neighbouring rooms [cells].
        door_width_cells: Width of every door [cells].
        door_corner_gap_cells: Wall left between a door and the nearer room corner
            [cells]; may be 0.
        connecting_distance_min_cells: Least centreline distance of two parallel
            hallways that get connecting rooms between them [cells]. More than
            ``hallway_width_cells + 2 * wall_thickness_cells`` so the room is at
            least one cell deep.
        connecting_distance_max_cells: Greatest such distance [cells].
        max_connecting_rooms_per_pair: Most connecting rooms between one pair of
            parallel hallways and one hallway crossing both (one on each side of it);
            0 gives an office whose only loops are those of the hallways.
        max_tables_per_room: Tables tried per room; may be 0.
        table_sides_cells: Side lengths a table may have, drawn for each side
            independently [cells].
        table_clearance_cells: Least number of free cells between a table and the
            room's walls [cells], at least 1 so tables never cut a room apart.
        min_start_goal_path_cells: Least shortest-path length from the generator's
            start to the goal, on the free cells [cells].
        start_goal_clearance_cells: Start and goal are drawn from free cells farther
            than this from every obstacle when there are any [cells]; may be 0 (the
            reference's start and goal need no clearance).
        start_mode: ``"midpoint"`` (reference start rule, the default): robots start
            at the midpoint of the known-map shortest path from the generator's start
            to the goal, heading along it. ``"generator"``: robots start at the
            generator's start.
    """

    rows: int = 500
    cols: int = 300
    resolution_m: float = 0.5
    max_hallways: int = 5
    hallway_tries: int = 10000
    boundary_margin_cells: int = 30
    min_hallway_spacing_cells: int = 30
    hallway_width_cells: int = 11
    room_depth_cells: int = 20
    room_length_min_cells: int = 25
    room_length_max_cells: int = 34
    wall_thickness_cells: int = 1
    door_width_cells: int = 8
    door_corner_gap_cells: int = 1
    connecting_distance_min_cells: int = 40
    connecting_distance_max_cells: int = 60
    max_connecting_rooms_per_pair: int = 2
    max_tables_per_room: int = 2
    table_sides_cells: tuple[int, ...] = (4, 6, 8)
    table_clearance_cells: int = 3
    min_start_goal_path_cells: float = 150.0
    start_goal_clearance_cells: int = 2
    start_mode: StartMode = "midpoint"

    def __post_init__(self) -> None:
        """Validate every field; raise ``TypeError``/``ValueError`` naming the field."""
        for name in (
            "rows",
            "cols",
            "max_hallways",
            "hallway_tries",
            "boundary_margin_cells",
            "min_hallway_spacing_cells",
            "hallway_width_cells",
            "room_depth_cells",
            "room_length_min_cells",
            "room_length_max_cells",
            "wall_thickness_cells",
            "door_width_cells",
            "connecting_distance_min_cells",
            "connecting_distance_max_cells",
            "table_clearance_cells",
        ):
            check_positive_int(name, getattr(self, name))
        for name in (
            "door_corner_gap_cells",
            "max_connecting_rooms_per_pair",
            "max_tables_per_room",
            "start_goal_clearance_cells",
        ):
            check_positive_int(name, getattr(self, name), minimum=0)
        check_positive_float("resolution_m", self.resolution_m)
        check_positive_float("min_start_goal_path_cells", self.min_start_goal_path_cells)
        check_start_mode(self.start_mode)
        self._check_tables()
        self._check_geometry()

    def _check_tables(self) -> None:
        sides = self.table_sides_cells
        if not isinstance(sides, tuple):
            raise TypeError(
                f"table_sides_cells must be a tuple of integers, got {type(sides).__name__}"
                f" {sides!r}; write e.g. (4, 6, 8)"
            )
        if not sides:
            raise ValueError("table_sides_cells must hold at least one side length")
        for side in sides:
            if isinstance(side, bool) or not isinstance(side, numbers.Integral):
                raise TypeError(f"table_sides_cells must hold integers, got {side!r}")
            if side < 1:
                raise ValueError(f"table_sides_cells must be at least 1, got {side}")

    def _check_geometry(self) -> None:
        """Check that the sizes fit together; each message names the fields involved."""
        width = self.hallway_width_cells
        if width % 2 == 0:
            raise ValueError(f"hallway_width_cells must be odd, got {width}")
        if width >= min(self.rows, self.cols):
            raise ValueError(
                f"hallway_width_cells ({width}) must be smaller than the map "
                f"({self.rows} x {self.cols} rows x cols)"
            )
        least_margin = width // 2 + self.wall_thickness_cells
        if self.boundary_margin_cells < least_margin:
            raise ValueError(
                f"boundary_margin_cells ({self.boundary_margin_cells}) must be at least "
                f"hallway_width_cells // 2 + wall_thickness_cells = {least_margin}"
            )
        if 2 * self.boundary_margin_cells >= min(self.rows, self.cols):
            raise ValueError(
                f"boundary_margin_cells ({self.boundary_margin_cells}) leaves no room for "
                f"hallways: it must be less than half of min(rows, cols) = "
                f"{min(self.rows, self.cols)}"
            )
        if self.min_hallway_spacing_cells < width:
            raise ValueError(
                f"min_hallway_spacing_cells ({self.min_hallway_spacing_cells}) must be at "
                f"least hallway_width_cells ({width}), or hallways could merge"
            )
        if self.room_length_min_cells > self.room_length_max_cells:
            raise ValueError(
                f"room_length_min_cells ({self.room_length_min_cells}) must not exceed "
                f"room_length_max_cells ({self.room_length_max_cells})"
            )
        door_span = self.door_width_cells + self.door_corner_gap_cells
        if self.room_length_min_cells < door_span:
            raise ValueError(
                f"room_length_min_cells ({self.room_length_min_cells}) must be at least "
                f"door_width_cells + door_corner_gap_cells = {door_span}, or doors do not fit"
            )
        if self.connecting_distance_min_cells > self.connecting_distance_max_cells:
            raise ValueError(
                f"connecting_distance_min_cells ({self.connecting_distance_min_cells}) must "
                f"not exceed connecting_distance_max_cells "
                f"({self.connecting_distance_max_cells})"
            )
        least_gap = width + 2 * self.wall_thickness_cells + 1
        if self.connecting_distance_min_cells < least_gap:
            raise ValueError(
                f"connecting_distance_min_cells ({self.connecting_distance_min_cells}) must "
                f"be at least hallway_width_cells + 2 * wall_thickness_cells + 1 = "
                f"{least_gap}"
            )

    @classmethod
    def small(cls, start_mode: StartMode = "midpoint") -> OfficeConfig:
        """Return a 64 x 48 cell office with scaled hallways, rooms and doors, for tests.

        Args:
            start_mode: See :attr:`start_mode`.
        """
        return cls(
            rows=64,
            cols=48,
            max_hallways=5,
            boundary_margin_cells=12,
            min_hallway_spacing_cells=10,
            hallway_width_cells=5,
            room_depth_cells=8,
            room_length_min_cells=9,
            room_length_max_cells=12,
            door_width_cells=3,
            connecting_distance_min_cells=14,
            connecting_distance_max_cells=22,
            table_sides_cells=(2, 4),
            table_clearance_cells=2,
            min_start_goal_path_cells=30.0,
            start_goal_clearance_cells=1,
            start_mode=start_mode,
        )


@dataclass(frozen=True)
class _Hallway:
    """A hallway's one-cell centreline.

    Attributes:
        horizontal: True for a line along a row, False for one along a column.
        fixed: Row (horizontal) or column (vertical) of the line.
        lo: First cell along the line (column or row).
        hi: Last cell along the line, inclusive.
    """

    horizontal: bool
    fixed: int
    lo: int
    hi: int

    def box(self) -> tuple[int, int, int, int]:
        """Return the line's cells as inclusive ``(row0, row1, col0, col1)``."""
        if self.horizontal:
            return self.fixed, self.fixed, self.lo, self.hi
        return self.lo, self.hi, self.fixed, self.fixed

    def rect(self, along0: int, along1: int, across0: int, across1: int) -> Rect:
        """Return the grid rect of a block given along and across the hallway."""
        if self.horizontal:
            return across0, across1, along0, along1
        return along0, along1, across0, across1


def _touches(a: _Hallway, b: _Hallway) -> bool:
    """Whether two lines' cells touch or cross (8-connected: Chebyshev gap at most 1)."""
    ar0, ar1, ac0, ac1 = a.box()
    br0, br1, bc0, bc1 = b.box()
    return max(0, ar0 - br1, br0 - ar1) <= 1 and max(0, ac0 - bc1, bc0 - ac1) <= 1


def _hallways(rng: np.random.Generator, cfg: OfficeConfig) -> list[_Hallway]:
    """Grow the hallway centrelines (stage 1 of the module docstring)."""
    spacing = cfg.min_hallway_spacing_cells
    low = cfg.boundary_margin_cells + 1
    row_end, col_end = (
        cfg.rows - cfg.boundary_margin_cells - 1,
        cfg.cols - cfg.boundary_margin_cells - 1,
    )
    # Rows barred to horizontal lines and columns barred to vertical lines.
    barred_rows: set[int] = set()
    barred_cols: set[int] = set()
    accepted: list[_Hallway] = []
    for _ in range(cfg.hallway_tries):
        if len(accepted) >= cfg.max_hallways:
            break
        row = int(rng.integers(low, row_end))
        col = int(rng.integers(low, col_end))
        # Room to grow towards each boundary: down, up, left, right.
        room = (row_end - row, row - low + 1, col - low + 1, col_end - col)
        for direction in sorted(range(4), key=lambda d: -room[d]):
            vertical = direction < 2
            if (col in barred_cols) if vertical else (row in barred_rows):
                continue
            if direction == 0:
                cand = _Hallway(False, col, row, row_end)
            elif direction == 1:
                cand = _Hallway(False, col, low, row)
            elif direction == 2:
                cand = _Hallway(True, row, low, col)
            else:
                cand = _Hallway(True, row, col, col_end)
            # The lines must stay one 8-connected network.
            if accepted and not any(_touches(cand, other) for other in accepted):
                continue
            accepted.append(cand)
            if vertical:
                barred_cols.update(range(max(col - spacing, low), min(col + spacing + 1, col_end)))
                behind = (
                    range(max(row - spacing, low), row)
                    if direction == 0
                    else range(row, min(row + spacing, row_end))
                )
                barred_rows.update(behind)
            else:
                barred_rows.update(range(max(row - spacing, low), min(row + spacing + 1, row_end)))
                behind = (
                    range(col, min(col + spacing, col_end))
                    if direction == 2
                    else range(max(col - spacing, low), col)
                )
                barred_cols.update(behind)
            break
    return accepted


def _sl(rect: Rect) -> tuple[slice, slice]:
    return slice(rect[0], rect[1]), slice(rect[2], rect[3])


_Door = tuple[Rect, Rect]
"""``(door, outside)``: a door block in a wall and the hallway strip it must open onto."""


def _place_room(semantic: np.ndarray, room: Rect, doors: list[list[_Door]], wall: int) -> bool:
    """Paint ``room`` and one door from each option list, if they fit; say whether.

    The room fits when its wall ring lies inside the grid and holds no hallway, room
    or door, and each list of door options has one (tried in order) whose outside strip
    is all hallway.
    """
    rows, cols = semantic.shape
    r0, r1, c0, c1 = room
    ring = (r0 - wall, r1 + wall, c0 - wall, c1 + wall)
    if ring[0] < 0 or ring[2] < 0 or ring[1] > rows or ring[3] > cols:
        return False
    if semantic[_sl(ring)].any():
        return False
    chosen: list[Rect] = []
    for options in doors:
        for door, outside in options:
            if (semantic[_sl(outside)] == Semantic.HALLWAY).all():
                chosen.append(door)
                break
        else:
            return False
    semantic[_sl(room)] = Semantic.ROOM
    for door in chosen:
        semantic[_sl(door)] = Semantic.DOOR
    return True


def _corner_doors(
    hall: _Hallway,
    along0: int,
    along1: int,
    door_across: tuple[int, int],
    outside_across: tuple[int, int],
    cfg: OfficeConfig,
    far_first: bool,
) -> list[_Door]:
    """Return the two door options near the corners of a wall along ``hall``."""
    gap, width = cfg.door_corner_gap_cells, cfg.door_width_cells
    spans = [(along0 + gap, along0 + gap + width), (along1 - gap - width, along1 - gap)]
    if far_first:
        spans.reverse()
    return [
        (hall.rect(a0, a1, *door_across), hall.rect(a0, a1, *outside_across)) for a0, a1 in spans
    ]


def _cell(hall: _Hallway, along: int, across: int) -> tuple[int, int]:
    """Return the ``(row, col)`` of a cell given along and across ``hall``."""
    return (across, along) if hall.horizontal else (along, across)


def _stretch_end(
    semantic: np.ndarray, near: _Hallway, far: _Hallway, along: int, step: int, half: int
) -> tuple[int, bool]:
    """Walk along two parallel hallways from ``along`` towards ``step`` (+1 or -1).

    Returns ``(stop, open_end)``. ``stop`` is the first position where a gap cell just
    off either hallway's edge is hallway (another hallway crosses the gap: ``open_end``
    is False), or where the next centreline cell of either hallway is not hallway (one
    of them ends there: ``open_end`` is True).
    """
    rows, cols = semantic.shape
    while True:
        along += step
        for hall, edge in ((near, near.fixed + half + 1), (far, far.fixed - half - 1)):
            if semantic[_cell(hall, along, edge)] == Semantic.HALLWAY:
                return along, False
        for hall in (near, far):
            row, col = _cell(hall, along + step, hall.fixed)
            if not (0 <= row < rows and 0 <= col < cols) or semantic[row, col] != Semantic.HALLWAY:
                return along, True


def _connecting_rooms(semantic: np.ndarray, halls: list[_Hallway], cfg: OfficeConfig) -> list[Rect]:
    """Join close parallel hallways with two-door rooms where their open ends allow (stage 2).

    As the reference's "special rooms": for two parallel hallways whose centrelines are
    ``connecting_distance_min_cells`` to ``connecting_distance_max_cells`` apart and a
    third hallway that crosses both, walk from the crossing along the pair, on each
    side. Where the walk reaches the end of one of the two hallways more than a room's
    length past the crossing, without meeting another hallway across the gap, a room of
    ``room_length_max_cells`` fills the gap at that end, with a door onto each hallway at
    opposite corners. Pairs are taken nearest first; the rooms draw no random numbers.
    """
    half, wall, length = (
        cfg.hallway_width_cells // 2,
        cfg.wall_thickness_cells,
        cfg.room_length_max_cells,
    )
    pairs = []
    for i, first in enumerate(halls):
        for second in halls[i + 1 :]:
            if first.horizontal != second.horizontal:
                continue
            near, far = sorted((first, second), key=lambda h: h.fixed)
            distance = far.fixed - near.fixed
            if (
                not cfg.connecting_distance_min_cells
                <= distance
                <= cfg.connecting_distance_max_cells
            ):
                continue
            for cross in halls:
                if (
                    cross.horizontal != near.horizontal
                    and _touches(cross, near)
                    and _touches(cross, far)
                ):
                    pairs.append((distance, near, far, cross))
    pairs.sort(key=lambda p: p[0])  # stable: ties keep the hallways' order
    rooms: list[Rect] = []
    for _, near, far, cross in pairs:
        # Across the pair: the door in each inner wall and the hallway strip it opens onto.
        near_door = (near.fixed + half + 1, near.fixed + half + 1 + wall)
        near_out = (near.fixed + half, near.fixed + half + 1)
        far_door = (far.fixed - half - wall, far.fixed - half)
        far_out = (far.fixed - half, far.fixed - half + 1)
        placed = 0
        for step in (1, -1):
            if placed >= cfg.max_connecting_rooms_per_pair:
                break
            # The walk starts at the crossing hallway's edge.
            edge = cross.fixed + step * half
            stop, open_end = _stretch_end(semantic, near, far, edge, step, half)
            if not open_end:
                continue
            a0 = stop - length if step > 0 else stop + 1
            a1 = a0 + length
            room = near.rect(a0, a1, near_door[1], far_door[0])
            doors = [
                _corner_doors(near, a0, a1, near_door, near_out, cfg, False),
                _corner_doors(far, a0, a1, far_door, far_out, cfg, True),
            ]
            if _place_room(semantic, room, doors, wall):
                rooms.append(room)
                placed += 1
    return rooms


def _end_rooms(
    rng: np.random.Generator, semantic: np.ndarray, halls: list[_Hallway], cfg: OfficeConfig
) -> list[Rect]:
    """Cap hallway ends with rooms whose door is centred on the hallway's end (stage 3)."""
    half, wall, depth = cfg.hallway_width_cells // 2, cfg.wall_thickness_cells, cfg.room_depth_cells
    width = cfg.door_width_cells
    rooms: list[Rect] = []
    for hall in halls:
        # (outside strip, door, room) along the hallway, beyond its low and its high end.
        ends = (
            (
                (hall.lo - half, hall.lo - half + 1),
                (hall.lo - half - wall, hall.lo - half),
                (hall.lo - half - wall - depth, hall.lo - half - wall),
            ),
            (
                (hall.hi + half, hall.hi + half + 1),
                (hall.hi + half + 1, hall.hi + half + 1 + wall),
                (hall.hi + half + 1 + wall, hall.hi + half + 1 + wall + depth),
            ),
        )
        door_across = (hall.fixed - width // 2, hall.fixed - width // 2 + width)
        for out_along, door_along, room_along in ends:
            length = int(rng.integers(cfg.room_length_min_cells, cfg.room_length_max_cells + 1))
            across0 = hall.fixed - length // 2
            room = hall.rect(*room_along, across0, across0 + length)
            door = (hall.rect(*door_along, *door_across), hall.rect(*out_along, *door_across))
            if _place_room(semantic, room, [[door]], wall):
                rooms.append(room)
    return rooms


def _side_rooms(
    rng: np.random.Generator, semantic: np.ndarray, halls: list[_Hallway], cfg: OfficeConfig
) -> list[Rect]:
    """Line both sides of every hallway with rooms that share walls (stage 3)."""
    half, wall, depth = cfg.hallway_width_cells // 2, cfg.wall_thickness_cells, cfg.room_depth_cells
    rooms: list[Rect] = []
    for hall in halls:
        before = (hall.fixed - half - wall, hall.fixed - half)
        after = (hall.fixed + half + 1, hall.fixed + half + 1 + wall)
        sides = (
            (before, (before[0] - depth, before[0]), (hall.fixed - half, hall.fixed - half + 1)),
            (after, (after[1], after[1] + depth), (hall.fixed + half, hall.fixed + half + 1)),
        )
        # Rooms may overhang the hallway's ends as long as their door opens onto it.
        start = hall.lo - half - cfg.room_length_max_cells
        stop = hall.hi + half
        count = stop - start + 1
        for door_across, room_across, out_across in sides:
            lengths = rng.integers(cfg.room_length_min_cells, cfg.room_length_max_cells + 1, count)
            flips = rng.integers(2, size=count)
            a0 = start
            while a0 <= stop:
                k = a0 - start
                length = int(lengths[k])
                room = hall.rect(a0, a0 + length, *room_across)
                doors = [
                    _corner_doors(
                        hall, a0, a0 + length, door_across, out_across, cfg, bool(flips[k])
                    )
                ]
                if _place_room(semantic, room, doors, wall):
                    rooms.append(room)
                    # The next room shares this room's end wall.
                    a0 += length + wall
                else:
                    a0 += 1
    return rooms


def _tables(
    rng: np.random.Generator, semantic: np.ndarray, rooms: list[Rect], cfg: OfficeConfig
) -> None:
    """Put tables in the rooms, clear of the walls and of each other (stage 4)."""
    sides = np.asarray(cfg.table_sides_cells, dtype=np.int64)
    clear = cfg.table_clearance_cells
    for r0, r1, c0, c1 in rooms:
        for _ in range(cfg.max_tables_per_room):
            height, width = (int(v) for v in rng.choice(sides, size=2))
            row_hi, col_hi = r1 - clear - height, c1 - clear - width
            if row_hi < r0 + clear or col_hi < c0 + clear:
                continue
            row = int(rng.integers(r0 + clear, row_hi + 1))
            col = int(rng.integers(c0 + clear, col_hi + 1))
            # One free cell around each table keeps two tables from merging into one.
            around = semantic[row - 1 : row + height + 1, col - 1 : col + width + 1]
            if (around == Semantic.CLUTTER).any():
                continue
            semantic[row : row + height, col : col + width] = Semantic.CLUTTER


def _fill_unreachable(semantic: np.ndarray, halls: list[_Hallway]) -> None:
    """Turn free cells that cannot reach the hallways into solid space.

    The construction keeps free space connected (each room opens onto a hallway and
    tables keep clear of walls), so this should never change a cell; it makes
    "every free cell is reachable" hold whatever the config.
    """
    free = np.isin(semantic, (Semantic.HALLWAY, Semantic.ROOM, Semantic.DOOR))
    labels, count = grid.connected_components(free, connectivity=8)
    if count <= 1:
        return
    row0, _, col0, _ = halls[0].box()
    semantic[free & (labels != labels[row0, col0])] = Semantic.OUTSIDE


def _classify_walls(semantic: np.ndarray) -> None:
    """Split solid cells into hallway-facing walls, room-facing walls and outside."""
    # A radius of 1.5 cells reaches exactly the 8 neighbours.
    near_hall = grid.inflate(np.isin(semantic, (Semantic.HALLWAY, Semantic.DOOR)), 1.5)
    near_room = grid.inflate(semantic == Semantic.ROOM, 1.5)
    outside = semantic == Semantic.OUTSIDE
    semantic[outside & near_hall] = Semantic.HALLWAY_WALL
    semantic[outside & ~near_hall & near_room] = Semantic.ROOM_WALL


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
