"""Stages 2-5 of the office generator (:mod:`mrlsp_env.maps.office`) but the poses.

Connecting rooms between close parallel hallways (stage 2), end rooms and side rooms
with their doors (stage 3), tables (stage 4), and the filling of unreachable pockets
and the wall classes (stage 5), as the module docstring of :mod:`mrlsp_env.maps.office`
describes them. Each function paints the ``uint8`` semantic grid in place; those given
``rng`` draw from it in the order that ``generate_with_layout`` there documents.
"""

from __future__ import annotations

import numpy as np

from mrlsp_env import grid
from mrlsp_env.maps.office_config import OfficeConfig
from mrlsp_env.maps.office_hallways import Rect, _Hallway, _touches
from mrlsp_env.maps.world import Semantic, class_mask

# Plain ints of the classes compared in the loops below: an enum member's lookup costs
# more than the comparison it feeds.
_HALLWAY, _CLUTTER = int(Semantic.HALLWAY), int(Semantic.CLUTTER)


def _sl(rect: Rect) -> tuple[slice, slice]:
    return slice(rect[0], rect[1]), slice(rect[2], rect[3])


_Door = tuple[Rect, Rect]
"""``(door, outside)``: a door block in a wall and the hallway strip it must open onto."""


def _ring_is_clear(semantic: np.ndarray, room: Rect, wall: int) -> bool:
    """Whether ``room``'s wall ring lies inside the grid and holds no hallway, room or door."""
    rows, cols = semantic.shape
    r0, r1, c0, c1 = room
    if r0 < wall or c0 < wall or r1 + wall > rows or c1 + wall > cols:
        return False
    return not semantic[r0 - wall : r1 + wall, c0 - wall : c1 + wall].any()


def _place_room(semantic: np.ndarray, room: Rect, doors: list[list[_Door]], wall: int) -> bool:
    """Paint ``room`` and one door from each option list, if they fit; say whether.

    The room fits when its wall ring lies inside the grid and holds no hallway, room
    or door, and each list of door options has one (tried in order) whose outside strip
    is all hallway.
    """
    if not _ring_is_clear(semantic, room, wall):
        return False
    chosen: list[Rect] = []
    for options in doors:
        for door, outside in options:
            if (semantic[_sl(outside)] == _HALLWAY).all():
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
            if semantic[_cell(hall, along, edge)] == _HALLWAY:
                return along, False
        for hall in (near, far):
            row, col = _cell(hall, along + step, hall.fixed)
            if not (0 <= row < rows and 0 <= col < cols) or semantic[row, col] != _HALLWAY:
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
                if not _ring_is_clear(semantic, room, wall):  # most positions: skip the doors
                    a0 += 1
                    continue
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
            if (around == _CLUTTER).any():
                continue
            semantic[row : row + height, col : col + width] = Semantic.CLUTTER


def _fill_unreachable(semantic: np.ndarray, halls: list[_Hallway]) -> None:
    """Turn free cells that cannot reach the hallways into solid space.

    The construction keeps free space connected (each room opens onto a hallway and
    tables keep clear of walls), so this should never change a cell; it makes
    "every free cell is reachable" hold whatever the config.
    """
    free = class_mask(semantic, (Semantic.HALLWAY, Semantic.ROOM, Semantic.DOOR))
    labels, count = grid.connected_components(free, connectivity=8)
    if count <= 1:
        return
    row0, _, col0, _ = halls[0].box()
    semantic[free & (labels != labels[row0, col0])] = Semantic.OUTSIDE


def _classify_walls(semantic: np.ndarray) -> None:
    """Split solid cells into hallway-facing walls, room-facing walls and outside."""
    # A radius of 1.5 cells reaches exactly the 8 neighbours.
    near_hall = grid.inflate(class_mask(semantic, (Semantic.HALLWAY, Semantic.DOOR)), 1.5)
    near_room = grid.inflate(semantic == Semantic.ROOM, 1.5)
    outside = semantic == Semantic.OUTSIDE
    semantic[outside & near_hall] = Semantic.HALLWAY_WALL
    semantic[outside & ~near_hall & near_room] = Semantic.ROOM_WALL
