"""The panoramic camera: hand-built worlds, a pixel reference, palette, errors."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from mrlsp_env import sensing
from mrlsp_env.maps.world import OCCUPIED_CLASSES, Semantic
from mrlsp_env.render import SEMANTIC_RGB
from tests import reference_sensing as ref
from tests.test_sensing import free_cells

S = Semantic


# ---------------------------------------------------------------------------------
# Camera.

H, W = 96, 512
RES = 0.5


def hand_world() -> np.ndarray:
    """A hallway (rows 10-19) with a green floor strip, a room below it through a door.

    Walls: HALLWAY_WALL around the hallway (rows 9 and 20, columns 0 and 39), ROOM_WALL
    around the room (row 29, columns 4 and 21); a door in row 20 at columns 10-13; a
    table at rows 24-25, columns 14-15; the strip at columns 25-27 of the hallway.
    """
    sem = np.full((31, 41), S.OUTSIDE, np.uint8)
    sem[9:21, 0:40] = S.HALLWAY_WALL
    sem[10:20, 1:39] = S.HALLWAY
    sem[10:20, 25:28] = S.MAZE_PATH
    sem[20:30, 4:22] = S.ROOM_WALL
    sem[20, 4:22] = S.HALLWAY_WALL
    sem[21:29, 5:21] = S.ROOM
    sem[20, 10:14] = S.DOOR
    sem[24:26, 14:16] = S.CLUTTER
    return sem


@pytest.fixture(scope="module")
def camera():
    return sensing.Camera(height=H, width=W, resolution_m=RES)


def column(j_bearing: float) -> int:
    """The column whose bearing is nearest ``j_bearing`` [rad]."""
    return round(j_bearing / (2 * math.pi) * W - 0.5) % W


def wall_rows(dist_m: float) -> np.ndarray:
    fov = math.pi / 2
    phi = fov / 2 - (np.arange(H) + 0.5) * fov / H
    return np.flatnonzero((-math.atan(1.0 / dist_m) <= phi) & (phi <= math.atan(1.5 / dist_m)))


def shaded(cls: Semantic, dist_m: float) -> list[int]:
    return list(ref.shaded(sensing.CAMERA_WALL_RGB[cls], ref.shade(dist_m)))


@pytest.mark.parametrize(
    ("position", "bearing", "entry_cells", "hit", "shown"),
    [
        # In the hallway at (14, 8): east wall far, west wall near, north, south (no door).
        ((14.0, 8.0), 0.0, 30.5, S.HALLWAY_WALL, S.HALLWAY_WALL),
        ((14.0, 8.0), math.pi, 7.5, S.HALLWAY_WALL, S.HALLWAY_WALL),
        ((14.0, 8.0), 1.5 * math.pi, 4.5, S.HALLWAY_WALL, S.HALLWAY_WALL),
        ((14.0, 8.0), 0.5 * math.pi, 5.5, S.HALLWAY_WALL, S.HALLWAY_WALL),
        # South through the door: the room's far wall, seen from the room (tan).
        ((14.0, 12.0), 0.5 * math.pi, 14.5, S.ROOM_WALL, S.ROOM_WALL),
        # In the room at (25, 8): the hallway wall looks like a room wall from this side.
        ((25.0, 8.0), 1.5 * math.pi, 4.5, S.HALLWAY_WALL, S.ROOM_WALL),
        ((25.0, 8.0), math.pi, 3.5, S.ROOM_WALL, S.ROOM_WALL),
        ((25.0, 8.0), 0.0, 5.5, S.CLUTTER, S.CLUTTER),
        ((25.0, 8.0), 0.5 * math.pi, 3.5, S.ROOM_WALL, S.ROOM_WALL),
        # North from the room through the door: the hallway's far wall (grey).
        ((25.0, 12.0), 1.5 * math.pi, 15.5, S.HALLWAY_WALL, S.HALLWAY_WALL),
    ],
)
def test_hand_built_world_walls(camera, position, bearing, entry_cells, hit, shown):
    sem = hand_world()
    j = column(bearing)
    theta = 2 * math.pi * (j + 0.5) / W
    # Column bearings are half a column off the axis: the distance grows by 1 / cos.
    dist_cells = entry_cells / abs(math.cos(theta - bearing))
    hits = camera.column_hits(sem, position)
    assert hits.hit_class[j] == hit and hits.wall_class[j] == shown
    assert hits.distance_cells[j] == pytest.approx(dist_cells, abs=1e-9)
    image = camera.render(sem, [position])[0]
    rows = wall_rows(dist_cells * RES)
    expected = shaded(shown, dist_cells * RES)
    assert (image[rows, j] == expected).all()
    assert (image[: rows[0], j] == sensing.CAMERA_CEILING_RGB).all()
    assert not (image[rows[-1] + 1 :, j] == expected).all(axis=1).any()


def test_room_and_hallway_walls_look_different_from_either_side(camera):
    sem = hand_world()
    grey = np.array(sensing.CAMERA_WALL_RGB[S.HALLWAY_WALL], float)
    tan = np.array(sensing.CAMERA_WALL_RGB[S.ROOM_WALL], float)
    # The same wall cells (row 20), seen from the hallway and from the room, same distance.
    above = camera.render(sem, [(16.0, 8.0)])[0][H // 2 - 2, column(0.5 * math.pi)].astype(float)
    below = camera.render(sem, [(24.0, 8.0)])[0][H // 2 - 2, column(1.5 * math.pi)].astype(float)
    # Both at 3.5 cells: compare hues, the shading factor is the same.
    assert np.allclose(above / above.max(), grey / grey.max(), atol=0.02)
    assert np.allclose(below / below.max(), tan / tan.max(), atol=0.02)
    assert abs(above - below).max() > 40


def test_green_strip_shows_on_the_floor_in_the_right_columns(camera):
    sem = hand_world()
    position = (14.0, 8.0)
    image = camera.render(sem, [position])[0]
    fov = math.pi / 2
    green = sensing.CAMERA_FLOOR_RGB[S.MAZE_PATH]
    j = 0
    theta = 2 * math.pi * (j + 0.5) / W
    for i in range(H // 2, H):
        phi = fov / 2 - (i + 0.5) * fov / H
        floor_m = 1.0 / math.tan(-phi)
        col = position[1] + floor_m / RES * math.cos(theta)
        if i in wall_rows(30.5 / math.cos(theta) * RES):
            continue
        on_strip = 24.5 < col < 27.5
        expected_cls = S.MAZE_PATH if on_strip else S.HALLWAY
        expected = ref.shaded(sensing.CAMERA_FLOOR_RGB[expected_cls], ref.shade(floor_m))
        assert tuple(image[i, j]) == expected, (i, col)
    # Looking west, north or south there is no green anywhere.
    for bearing in (math.pi, 0.5 * math.pi, 1.5 * math.pi):
        pixels = image[:, column(bearing)].astype(int)
        assert not (np.abs(pixels - np.array(green) * 0.3).max(axis=1) < 1).any()
        g_dominant = (pixels[:, 1] > pixels[:, 0] + 40) & (pixels[:, 1] > pixels[:, 2] + 40)
        assert not g_dominant.any()


def test_shading_darkens_with_distance(camera):
    sem = hand_world()
    image = camera.render(sem, [(14.0, 8.0)])[0].astype(int)
    # The hallway floor looking west: brightness never increases towards the horizon.
    west = image[H // 2 :, column(math.pi)].sum(axis=1)[::-1]
    floor = west[: len(west) - len(wall_rows(7.5 * RES)) + 1]
    assert (np.diff(floor[floor > 0]) <= 0).all()
    # The far (east) hallway wall is darker than the near (west) one.
    assert image[H // 2, column(0.0)].sum() < image[H // 2, column(math.pi)].sum()
    assert sensing.depth_shade(0.0) == 1.0 and sensing.depth_shade(1e9) == pytest.approx(0.3)


def camera_reference(config: sensing.CameraConfig, semantic, position):
    return ref.panorama(
        semantic,
        position,
        height=config.height,
        width=config.width,
        vertical_fov_deg=config.vertical_fov_deg,
        camera_height_m=config.camera_height_m,
        wall_height_m=config.wall_height_m,
        resolution_m=config.resolution_m,
        solid={int(c) for c in OCCUPIED_CLASSES},
        facing={int(c) for c in sensing.CAMERA_FACING_WALLS},
        approach={int(k): int(v) for k, v in sensing.CAMERA_APPROACH_WALL.items()},
        wall_rgb={int(k): v for k, v in config.wall_rgb.items()},
        floor_rgb={int(k): v for k, v in config.floor_rgb.items()},
        ceiling_rgb=config.ceiling_rgb,
    )


def test_camera_matches_pixel_reference(small_worlds):
    for k, world in enumerate(small_worlds):
        config = sensing.CameraConfig(
            height=20, width=48, vertical_fov_deg=70.0 + 10 * k, resolution_m=world.resolution_m
        )
        camera = sensing.Camera(config)
        rng = np.random.default_rng(k)
        cells = free_cells(world.occupancy, 3, k)
        positions = [(r + rng.uniform(-0.45, 0.45), c + rng.uniform(-0.45, 0.45)) for r, c in cells]
        positions.append(tuple(float(v) for v in cells[0]))  # exactly at a centre
        images = camera.render(world.semantic, positions)
        for image, position in zip(images, positions, strict=True):
            np.testing.assert_array_equal(image, camera_reference(config, world.semantic, position))


def test_hand_world_matches_pixel_reference():
    sem = hand_world()
    config = sensing.CameraConfig(height=32, width=128, resolution_m=RES)
    image = sensing.Camera(config).render(sem, [(14.0, 8.0), (25.3, 12.7)])
    for got, position in zip(image, [(14.0, 8.0), (25.3, 12.7)], strict=True):
        np.testing.assert_array_equal(got, camera_reference(config, sem, position))


def test_render_shapes_threads_and_determinism(small_worlds):
    world = small_worlds[0]
    camera = sensing.Camera(height=40, width=100, resolution_m=world.resolution_m, threads=1)
    positions = [tuple(map(float, c)) for c in free_cells(world.occupancy, 5, 3)]
    one = camera.render(world.semantic, positions)
    assert one.dtype == np.uint8 and one.shape == (5, 40, 100, 3) and one.flags.c_contiguous
    for threads in (2, 3, 8):
        np.testing.assert_array_equal(camera.render(world.semantic, positions, threads), one)
    np.testing.assert_array_equal(camera.render(world.semantic, positions), one)
    singles = np.concatenate([camera.render(world.semantic, [p]) for p in positions])
    np.testing.assert_array_equal(singles, one)
    assert camera.render(world.semantic, np.zeros((0, 2))).shape == (0, 40, 100, 3)
    assert camera.render(world.semantic, positions[0]).shape == (1, 40, 100, 3)


def test_default_camera_size_and_palette_consistency():
    camera = sensing.Camera()
    assert (camera.height, camera.width, camera.threads) == (128, 512, 2)
    for cls, rgb in sensing.CAMERA_WALL_RGB.items():
        assert cls in OCCUPIED_CLASSES and rgb == SEMANTIC_RGB[cls]
    for cls, rgb in sensing.CAMERA_FLOOR_RGB.items():
        assert cls not in OCCUPIED_CLASSES and rgb == SEMANTIC_RGB[cls]
    for floor, wall in [(S.HALLWAY, S.HALLWAY_WALL), (S.ROOM, S.ROOM_WALL)]:
        assert sum(sensing.CAMERA_FLOOR_RGB[floor]) > sum(sensing.CAMERA_WALL_RGB[wall])
    assert sensing.CAMERA_WALL_RGB[S.HALLWAY_WALL] != sensing.CAMERA_WALL_RGB[S.ROOM_WALL]


def test_camera_pickles(small_worlds):
    world = small_worlds[2]
    camera = sensing.Camera(height=16, width=32, resolution_m=world.resolution_m, threads=1)
    again = pickle.loads(pickle.dumps(camera))
    assert again.config == camera.config and again.threads == 1
    position = [tuple(map(float, free_cells(world.occupancy, 1, 0)[0]))]
    np.testing.assert_array_equal(
        again.render(world.semantic, position), camera.render(world.semantic, position)
    )


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"height": 0}, ValueError, "height"),
        ({"width": 0}, ValueError, "width"),
        ({"width": 3.5}, TypeError, "width"),
        ({"vertical_fov_deg": 180.0}, ValueError, "vertical_fov_deg"),
        ({"vertical_fov_deg": float("nan")}, ValueError, "vertical_fov_deg"),
        ({"camera_height_m": -1.0}, ValueError, "camera_height_m"),
        ({"wall_height_m": 0.5}, ValueError, "wall_height_m"),
        ({"resolution_m": 0.0}, ValueError, "resolution_m"),
        ({"threads": 0}, ValueError, "threads"),
        ({"ceiling_rgb": (1, 2)}, ValueError, "ceiling_rgb"),
        ({"wall_rgb": {S.CLUTTER: (300, 0, 0)}}, ValueError, "wall_rgb"),
    ],
)
def test_camera_rejects_bad_configs(kwargs, error, match):
    with pytest.raises(error, match=match):
        sensing.Camera(**kwargs)


def test_camera_rejects_bad_renders():
    camera = sensing.Camera(height=8, width=16)
    sem = hand_world()
    with pytest.raises(TypeError, match="semantic"):
        camera.render(sem.astype(np.int64), [(14.0, 8.0)])
    with pytest.raises(ValueError, match="semantic"):
        camera.render(sem[0], [(14.0, 8.0)])
    with pytest.raises(ValueError, match="positions"):
        camera.render(sem, [(math.nan, 8.0)])
    with pytest.raises(ValueError, match="positions"):
        camera.render(sem, [(1.0, 2.0, 3.0)])
    with pytest.raises(IndexError, match="positions"):
        camera.render(sem, [(14.0, 41.0)])
    with pytest.raises(IndexError, match="positions"):
        camera.render(sem, [(-0.6, 8.0)])
    with pytest.raises(TypeError, match="positions"):
        camera.render(sem, [("a", "b")])
    with pytest.raises(ValueError, match="threads"):
        camera.render(sem, [(14.0, 8.0)], threads=0)
    # A non-contiguous view renders like a copy; the raw binding refuses it.
    view = np.repeat(sem, 2, axis=1)[:, ::2]
    np.testing.assert_array_equal(
        camera.render(view, [(14.0, 8.0)]), camera.render(sem, [(14.0, 8.0)])
    )
    with pytest.raises(ValueError, match="C-contiguous"):
        camera._core.render(view, np.array([[14.0, 8.0]]), 1)
