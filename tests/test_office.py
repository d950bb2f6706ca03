"""Invariants of the office floorplan generator, read back off the generated grids.

The checks recover hallways, rooms, doors and tables from the semantic grid with
scipy's morphology, so they do not trust the generator's internals.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest
import scipy.ndimage as ndi

from mrlsp_env import grid
from mrlsp_env.maps import office
from mrlsp_env.maps.common import path_midpoint
from mrlsp_env.maps.office import OfficeConfig
from mrlsp_env.maps.world import FREE, OCCUPIED, Semantic, World, occupancy_from_semantic

SMALL = OfficeConfig.small()
FULL = OfficeConfig()
SMALL_SEEDS = range(100)
FULL_SEEDS = range(1000, 1010)
#: Small seeds checked in the default tier; the rest of SMALL_SEEDS run with ``-m slow``.
DEFAULT_SMALL_SEEDS = 30
CASES = [
    ("small", s) if s < DEFAULT_SMALL_SEEDS else pytest.param("small", s, marks=pytest.mark.slow)
    for s in SMALL_SEEDS
] + [("full", s) for s in FULL_SEEDS]
CONFIGS = {"small": SMALL, "full": FULL}

OFFICE_CLASSES = {
    Semantic.OUTSIDE,
    Semantic.HALLWAY,
    Semantic.ROOM,
    Semantic.DOOR,
    Semantic.CLUTTER,
    Semantic.HALLWAY_WALL,
    Semantic.ROOM_WALL,
}
EIGHT = np.ones((3, 3), dtype=bool)


@cache
def world(size: str, seed: int) -> World:
    return office.generate(seed, CONFIGS[size])


@dataclasses.dataclass(frozen=True)
class Rooms:
    """Rooms recovered from a world: 8-connected components of ROOM and CLUTTER cells."""

    labels: np.ndarray
    count: int
    doors_per_room: np.ndarray  # [count + 1], index 0 unused
    door_labels: np.ndarray
    door_count: int
    door_room: np.ndarray  # [door_count + 1]: the room each door opens into


@cache
def rooms(size: str, seed: int) -> Rooms:
    sem = world(size, seed).semantic
    labels, count = ndi.label(np.isin(sem, (Semantic.ROOM, Semantic.CLUTTER)), structure=EIGHT)
    door_labels, door_count = ndi.label(sem == Semantic.DOOR, structure=EIGHT)
    doors_per_room = np.zeros(count + 1, dtype=np.int64)
    door_room = np.zeros(door_count + 1, dtype=np.int64)
    for index, box in enumerate(ndi.find_objects(door_labels), start=1):
        grown = tuple(slice(max(s.start - 1, 0), s.stop + 1) for s in box)
        door = ndi.binary_dilation(door_labels[grown] == index, structure=EIGHT)
        touched = np.unique(labels[grown][door])
        touched = touched[touched > 0]
        assert len(touched) == 1, f"door {index} touches rooms {touched}"
        doors_per_room[touched[0]] += 1
        door_room[index] = touched[0]
    return Rooms(labels, count, doors_per_room, door_labels, door_count, door_room)


def holes(occupied: np.ndarray) -> int:
    """Loops of the free space: 4-connected occupied components other than the outer one."""
    assert (
        occupied[0].all() and occupied[-1].all() and occupied[:, 0].all() and occupied[:, -1].all()
    )
    return grid.connected_components(occupied, connectivity=4)[1] - 1


def square(k: int) -> np.ndarray:
    return np.ones((k, k), dtype=bool)


# --- Invariants over many worlds ------------------------------------------------------


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_grids_agree_and_use_office_classes(size, seed):
    w, cfg = world(size, seed), CONFIGS[size]
    assert w.kind == "office" and w.seed == seed and w.params == cfg
    assert w.shape == (cfg.rows, cfg.cols)
    assert w.resolution_m == cfg.resolution_m
    np.testing.assert_array_equal(w.occupancy, occupancy_from_semantic(w.semantic))
    assert set(np.unique(w.semantic).tolist()) <= {int(c) for c in OFFICE_CLASSES}
    for cls in (Semantic.HALLWAY, Semantic.ROOM, Semantic.DOOR, Semantic.HALLWAY_WALL):
        assert (w.semantic == cls).any(), cls
    # The map's rim is solid, so every room keeps an outer wall.
    occ = w.occupancy
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_free_space_is_one_component(size, seed):
    free = world(size, seed).occupancy == FREE
    _, count = grid.connected_components(free, connectivity=8)
    assert count == 1


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_poses_are_free_and_far_apart(size, seed):
    w, cfg = world(size, seed), CONFIGS[size]
    for cell in (w.start_cell, w.goal_cell, w.cell_of(w.generator_start)):
        assert w.occupancy[cell] == FREE
    d_goal = grid.distance_field(w.occupancy == FREE, [w.goal_cell])
    assert d_goal[w.cell_of(w.generator_start)] >= cfg.min_start_goal_path_cells
    assert np.isfinite(d_goal[w.start_cell])
    assert w.goal.yaw == 0.0


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_start_is_the_path_midpoint(size, seed):
    w = world(size, seed)
    generator_cell = w.cell_of(w.generator_start)
    d_goal = grid.distance_field(w.occupancy == FREE, [w.goal_cell])
    # The midpoint is the first path cell at least half way along: within one step.
    assert abs(d_goal[w.start_cell] - d_goal[generator_cell] / 2) <= math.sqrt(2) + 1e-9
    cell, yaw = path_midpoint(w.occupancy, generator_cell, w.goal_cell)
    assert w.start_cell == cell
    assert w.start.yaw == pytest.approx(yaw)


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_hallways_are_exactly_the_configured_width(size, seed):
    hall = world(size, seed).semantic == Semantic.HALLWAY
    width = CONFIGS[size].hallway_width_cells
    # Every hallway cell lies in a full width x width square of hallway ...
    np.testing.assert_array_equal(ndi.binary_opening(hall, structure=square(width)), hall)
    # ... and no square one cell wider fits anywhere, so no hallway is wider.
    assert not ndi.binary_erosion(hall, structure=square(width + 1)).any()


@cache
def layout(size: str, seed: int) -> office.OfficeLayout:
    found, drawn = office.generate_with_layout(seed, CONFIGS[size])
    assert found == world(size, seed), "generate_with_layout gives generate's world"
    return drawn


def lines_mask(shape: tuple[int, int], lines) -> np.ndarray:
    mask = np.zeros(shape, dtype=bool)
    for r0, r1, c0, c1 in lines:
        mask[r0 : r1 + 1, c0 : c1 + 1] = True
    return mask


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_hallways_are_the_dilated_lines_of_one_network(size, seed):
    w, cfg, lines = world(size, seed), CONFIGS[size], layout(size, seed).hallways
    assert 1 <= len(lines) <= cfg.max_hallways
    centre = lines_mask(w.shape, lines)
    half = cfg.hallway_width_cells // 2
    np.testing.assert_array_equal(
        w.semantic == Semantic.HALLWAY, ndi.binary_dilation(centre, structure=square(2 * half + 1))
    )
    # The reference's rule: all lines together are one 8-connected set ...
    assert ndi.label(centre, structure=EIGHT)[1] == 1
    # ... and each line touched the network accepted before it.
    for k in range(1, len(lines)):
        assert ndi.label(lines_mask(w.shape, lines[: k + 1]), structure=EIGHT)[1] == 1


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_hallway_lines_follow_the_reference_rules(size, seed):
    cfg, lines = CONFIGS[size], layout(size, seed).hallways
    spacing, low = cfg.min_hallway_spacing_cells, cfg.boundary_margin_cells + 1
    ends = {True: cfg.cols - low, False: cfg.rows - low}  # last cell along, per axis
    parsed = []
    for r0, r1, c0, c1 in lines:
        horizontal = r0 == r1
        assert horizontal or c0 == c1, "one-cell straight lines"
        fixed, lo, hi = (r0, c0, c1) if horizontal else (c0, r0, r1)
        assert low <= fixed < (cfg.rows if horizontal else cfg.cols) - low
        # Grown from an interior point to the margin: one end is at the margin.
        assert lo == low or hi == ends[horizontal]
        parsed.append((horizontal, fixed, lo, hi))
    for i, (h_i, f_i, lo_i, hi_i) in enumerate(parsed):
        start = hi_i if lo_i == low else lo_i  # the random point (ambiguous at full span)
        for h_j, f_j, _, _ in parsed[i + 1 :]:
            if h_j == h_i:
                assert abs(f_j - f_i) > spacing, "parallel lines keep out of the band"
            elif not (lo_i == low and hi_i == ends[h_i]):
                # Perpendicular lines keep out of the band behind a line's start.
                behind = (
                    range(start + 1, start + spacing)
                    if lo_i == low
                    else range(start - spacing, start)
                )
                assert f_j not in behind


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_loops_are_hallway_loops_plus_connecting_rooms(size, seed):
    w, found, drawn = world(size, seed), rooms(size, seed), layout(size, seed)
    hall = w.semantic == Semantic.HALLWAY
    # Tables are islands that would each count as a loop; fill them in first.
    structural = (w.occupancy == OCCUPIED) & (w.semantic != Semantic.CLUTTER)
    connecting = int((found.doors_per_room[1:] == 2).sum())
    assert connecting == drawn.connecting_rooms
    assert holes(structural) == holes(~hall) + connecting


def test_some_worlds_have_loops_and_connecting_rooms():
    for size, seeds in (("small", SMALL_SEEDS), ("full", FULL_SEEDS)):
        loops = [holes(world(size, s).semantic != Semantic.HALLWAY) for s in seeds]
        assert sum(n > 0 for n in loops) >= 2, (size, loops)
    connecting = [layout("full", s).connecting_rooms for s in FULL_SEEDS]
    assert sum(n > 0 for n in connecting) >= 2, connecting


@pytest.mark.slow  # 100 full worlds; the golden record pins the worlds in the default tier
def test_training_maps_match_the_reference_statistics():
    # Regression guard on training maps 1000-1099 (the acceptance bands of issue 14 are
    # measured on the test maps by benchmarks.world_stats; these bands are looser).
    from benchmarks.world_stats import measure_worlds

    stats = measure_worlds("office", range(1000, 1100))["stats"]
    assert 0.6 <= stats["hallway_loops"]["mean"] <= 1.0
    assert 1.3 <= stats["free_space_loops"]["mean"] <= 2.3
    assert 0.29 <= stats["free_fraction"]["mean"] <= 0.31
    assert 4.5 <= stats["hallway_intersections"]["mean"] <= 5.1
    assert 135 <= stats["midpoint_goal_path_cells"]["mean"] <= 165


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_doors_are_exactly_the_configured_width(size, seed):
    sem, cfg, found = world(size, seed).semantic, CONFIGS[size], rooms(size, seed)
    expected = {
        (cfg.wall_thickness_cells, cfg.door_width_cells),
        (cfg.door_width_cells, cfg.wall_thickness_cells),
    }
    assert found.door_count > 0
    hall_or_room = {int(Semantic.HALLWAY), int(Semantic.ROOM)}
    for index, box in enumerate(ndi.find_objects(found.door_labels), start=1):
        door = found.door_labels[box] == index
        assert door.shape in expected and door.all()
        # A door joins a hallway and a room: it has one on either side.
        grown = tuple(slice(s.start - 1, s.stop + 1) for s in box)
        around = ndi.binary_dilation(found.door_labels[grown] == index, structure=EIGHT)
        assert hall_or_room <= set(np.unique(sem[grown][around]).tolist())


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_rooms_are_rectangles_with_a_door(size, seed):
    cfg, found = CONFIGS[size], rooms(size, seed)
    assert found.count > 0
    assert (found.doors_per_room[1:] >= 1).all()
    assert (found.doors_per_room[1:] <= 2).all()
    lengths = range(cfg.room_length_min_cells, cfg.room_length_max_cells + 1)
    # A connecting room spans the gap between two hallways, less two walls.
    spare = cfg.hallway_width_cells + 2 * cfg.wall_thickness_cells
    gaps = range(
        cfg.connecting_distance_min_cells - spare, cfg.connecting_distance_max_cells - spare + 1
    )
    for index, box in enumerate(ndi.find_objects(found.labels), start=1):
        assert (found.labels[box] == index).all(), "rooms fill their bounding box"
        dims = [s.stop - s.start for s in box]
        depths = gaps if found.doors_per_room[index] == 2 else [cfg.room_depth_cells]
        assert any(dims in ([d, n], [n, d]) for d in depths for n in lengths), dims


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_doors_sit_near_a_corner_or_centred_on_a_hallway_end(size, seed):
    cfg, found = CONFIGS[size], rooms(size, seed)
    room_boxes = ndi.find_objects(found.labels)
    gap, width = cfg.door_corner_gap_cells, cfg.door_width_cells
    for index, box in enumerate(ndi.find_objects(found.door_labels), start=1):
        room = room_boxes[found.door_room[index] - 1]
        # The axis along which the door runs is the one where it is door_width long.
        axis = 1 if box[1].stop - box[1].start == width else 0
        offset = box[axis].start - room[axis].start
        length = room[axis].stop - room[axis].start
        # Side and connecting rooms: gap from a corner; end rooms: centred (as the ref).
        assert offset in {gap, length - gap - width, length // 2 - width // 2}


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_tables_keep_clear_of_walls_and_each_other(size, seed):
    sem, cfg, found = world(size, seed).semantic, CONFIGS[size], rooms(size, seed)
    table = sem == Semantic.CLUTTER
    clear = cfg.table_clearance_cells
    wall_side = ndi.binary_dilation(
        ~np.isin(sem, (Semantic.ROOM, Semantic.CLUTTER)), structure=square(2 * clear + 1)
    )
    assert not (table & wall_side).any()
    labels, count = ndi.label(table, structure=EIGHT)
    per_room = np.zeros(found.count + 1, dtype=np.int64)
    for index, box in enumerate(ndi.find_objects(labels), start=1):
        assert (labels[box] == index).all(), "tables are rectangles"
        assert {s.stop - s.start for s in box} <= set(cfg.table_sides_cells)
        per_room[found.labels[box].max()] += 1
    assert per_room.max(initial=0) <= cfg.max_tables_per_room


@pytest.mark.parametrize(("size", "seed"), CASES)
def test_walls_are_classified_by_what_they_face(size, seed):
    sem = world(size, seed).semantic
    near_hall = ndi.binary_dilation(np.isin(sem, (Semantic.HALLWAY, Semantic.DOOR)), EIGHT)
    near_room = ndi.binary_dilation(sem == Semantic.ROOM, EIGHT)
    solid = np.isin(sem, (Semantic.OUTSIDE, Semantic.HALLWAY_WALL, Semantic.ROOM_WALL))
    np.testing.assert_array_equal(sem == Semantic.HALLWAY_WALL, solid & near_hall)
    np.testing.assert_array_equal(sem == Semantic.ROOM_WALL, solid & ~near_hall & near_room)
    assert not (near_hall & (sem == Semantic.CLUTTER)).any()


# --- Determinism and start modes ------------------------------------------------------


def test_same_seed_same_world():
    for size, seed in (("small", 3), ("full", 1000)):
        again = office.generate(seed, CONFIGS[size])
        assert again == world(size, seed)
        assert again.fingerprint() == world(size, seed).fingerprint()


def test_fingerprint_names_the_generator_version(monkeypatch):
    from mrlsp_env import maps

    w = world("small", 3)
    before = w.fingerprint()
    monkeypatch.setitem(maps.GENERATOR_VERSIONS, "office", maps.GENERATOR_VERSIONS["office"] + 1)
    assert w.fingerprint() != before
    with pytest.raises(ValueError, match="world kind"):
        maps.generator_version("castle")


def test_different_seeds_different_worlds():
    prints = {world("small", s).fingerprint() for s in SMALL_SEEDS}
    assert len(prints) == len(SMALL_SEEDS)
    layouts = {world("small", s).occupancy.tobytes() for s in SMALL_SEEDS}
    assert len(layouts) == len(SMALL_SEEDS)


def test_default_config_is_the_reference_office():
    cfg = OfficeConfig()
    assert (cfg.rows, cfg.cols, cfg.resolution_m) == (500, 300, 0.5)
    assert (cfg.max_hallways, cfg.boundary_margin_cells, cfg.min_hallway_spacing_cells) == (
        5,
        30,
        30,
    )
    assert (cfg.hallway_width_cells, cfg.room_depth_cells, cfg.door_width_cells) == (11, 20, 8)
    assert (cfg.room_length_min_cells, cfg.room_length_max_cells) == (25, 34)
    assert (cfg.connecting_distance_min_cells, cfg.connecting_distance_max_cells) == (40, 60)
    assert (cfg.max_tables_per_room, cfg.table_sides_cells, cfg.table_clearance_cells) == (
        2,
        (4, 6, 8),
        3,
    )
    assert cfg.min_start_goal_path_cells == 150
    assert cfg.start_mode == "midpoint"
    assert office.generate(7) == office.generate(7, OfficeConfig())


@pytest.mark.parametrize("seed", range(10))
def test_generator_start_mode_keeps_the_layout(seed):
    cfg = OfficeConfig.small(start_mode="generator")
    w, ref = office.generate(seed, cfg), world("small", seed)
    assert w.start == w.generator_start == ref.generator_start
    assert w.goal == ref.goal
    np.testing.assert_array_equal(w.semantic, ref.semantic)


def test_config_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        SMALL.rows = 3  # type: ignore[misc]


# --- Input errors ---------------------------------------------------------------------


@pytest.mark.parametrize(
    ("seed", "error"), [(1.5, TypeError), ("3", TypeError), (True, TypeError), (-1, ValueError)]
)
def test_bad_seed(seed, error):
    with pytest.raises(error, match="seed"):
        office.generate(seed, SMALL)


def test_bad_cfg_type():
    with pytest.raises(TypeError, match="cfg"):
        office.generate(0, {"rows": 64})  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("changes", "error", "match"),
    [
        ({"rows": 0}, ValueError, "rows"),
        ({"cols": 2.5}, TypeError, "cols"),
        ({"rows": True}, TypeError, "rows"),
        ({"resolution_m": float("nan")}, ValueError, "resolution_m"),
        ({"resolution_m": -0.5}, ValueError, "resolution_m"),
        ({"resolution_m": "0.5"}, TypeError, "resolution_m"),
        ({"max_hallways": 0}, ValueError, "max_hallways"),
        ({"hallway_tries": 0}, ValueError, "hallway_tries"),
        ({"hallway_width_cells": 4}, ValueError, "hallway_width_cells"),
        ({"hallway_width_cells": 65}, ValueError, "hallway_width_cells"),
        ({"boundary_margin_cells": 2}, ValueError, "boundary_margin_cells"),
        ({"boundary_margin_cells": 24}, ValueError, "boundary_margin_cells"),
        ({"min_hallway_spacing_cells": 4}, ValueError, "min_hallway_spacing_cells"),
        ({"room_depth_cells": 0}, ValueError, "room_depth_cells"),
        ({"room_length_min_cells": 13}, ValueError, "room_length_min_cells"),
        ({"room_length_min_cells": 3}, ValueError, "room_length_min_cells"),
        ({"wall_thickness_cells": 0}, ValueError, "wall_thickness_cells"),
        ({"door_width_cells": 0}, ValueError, "door_width_cells"),
        ({"door_corner_gap_cells": -1}, ValueError, "door_corner_gap_cells"),
        ({"connecting_distance_min_cells": 30}, ValueError, "connecting_distance_min_cells"),
        ({"connecting_distance_min_cells": 7}, ValueError, "connecting_distance_min_cells"),
        ({"max_connecting_rooms_per_pair": -1}, ValueError, "max_connecting_rooms_per_pair"),
        ({"max_tables_per_room": -1}, ValueError, "max_tables_per_room"),
        ({"table_sides_cells": [2, 4]}, TypeError, "table_sides_cells"),
        ({"table_sides_cells": ()}, ValueError, "table_sides_cells"),
        ({"table_sides_cells": (2, 0)}, ValueError, "table_sides_cells"),
        ({"table_sides_cells": (2, 1.5)}, TypeError, "table_sides_cells"),
        ({"table_clearance_cells": 0}, ValueError, "table_clearance_cells"),
        ({"min_start_goal_path_cells": 0}, ValueError, "min_start_goal_path_cells"),
        ({"start_goal_clearance_cells": -1}, ValueError, "start_goal_clearance_cells"),
        ({"start_mode": "random"}, ValueError, "start_mode"),
    ],
)
def test_bad_config(changes, error, match):
    with pytest.raises(error, match=match):
        dataclasses.replace(SMALL, **changes)


def test_unreachable_path_length_is_reported():
    cfg = dataclasses.replace(SMALL, min_start_goal_path_cells=1e6)
    with pytest.raises(RuntimeError, match="min_start_goal_path_cells"):
        office.generate(0, cfg)


def test_office_without_connecting_rooms_or_tables():
    cfg = dataclasses.replace(SMALL, max_connecting_rooms_per_pair=0, max_tables_per_room=0)
    full = dataclasses.replace(FULL, max_connecting_rooms_per_pair=0)
    for seed, c in [(s, cfg) for s in range(10)] + [(1001, full), (1002, full)]:
        w, drawn = office.generate_with_layout(seed, c)
        assert drawn.connecting_rooms == 0
        if c is cfg:
            assert not (w.semantic == Semantic.CLUTTER).any()
        # The only loops left are those of the hallways.
        structural = (w.occupancy == OCCUPIED) & (w.semantic != Semantic.CLUTTER)
        assert holes(structural) == holes(w.semantic != Semantic.HALLWAY)


def test_unreachable_pockets_are_filled():
    # The construction never leaves a pocket; check the repair on a handmade grid.
    sem = np.zeros((12, 12), dtype=np.uint8)
    sem[2:5, 1:11] = Semantic.HALLWAY
    sem[8:10, 3:6] = Semantic.ROOM
    office._fill_unreachable(sem, [office._Hallway(True, 3, 2, 9)])
    assert (sem[8:10, 3:6] == Semantic.OUTSIDE).all()
    assert (sem[2:5, 1:11] == Semantic.HALLWAY).all()


def test_class_mask_is_isin_for_every_dtype():
    from mrlsp_env.maps.world import OCCUPIED_CLASSES, class_mask

    rng = np.random.default_rng(0)
    for dtype in (np.uint8, np.int8, np.int64):
        grid_ = rng.integers(0, 12, (30, 20)).astype(dtype)
        for classes in (OCCUPIED_CLASSES, (Semantic.HALLWAY, Semantic.DOOR), (Semantic.ROOM,)):
            expected = np.isin(grid_, np.array([int(c) for c in classes]))
            np.testing.assert_array_equal(class_mask(grid_, classes), expected)
