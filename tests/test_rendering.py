"""The env's frames (``render_mode="rgb_array"``), videos, and the random-policy example."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from mrlsp_env.envs.model import SimState
from mrlsp_env.envs.rendering import (
    FRAME_WIDTH_PX,
    FRONTIER_RGB,
    dimmed_rgb,
    frame_layout,
    frontier_mask,
    render_frame,
    robot_rgb,
)
from mrlsp_env.maps import FREE, UNKNOWN, generate, small_config
from mrlsp_env.render import GOAL_RGB, SEMANTIC_RGB
from mrlsp_env.video import record_episode, save_video
from tests.test_env_conformance import small_env_fn

ROOT = Path(__file__).resolve().parents[1]


def random_legal(observations, rng):
    return {
        a: int(rng.choice(np.flatnonzero(obs["action_mask"]))) for a, obs in observations.items()
    }


# ---- frames -------------------------------------------------------------------------------


@pytest.mark.parametrize("camera", [True, False])
@pytest.mark.parametrize("kind", ["office", "maze"])
def test_frame_size_and_dtype_stay_constant(kind, camera):
    env = small_env_fn(kind, 3, camera=camera, render_mode="rgb_array")()
    rng = np.random.default_rng(0)
    layout = None
    for seed in (0, 1):
        observations, _ = env.reset(seed=seed)
        for _ in range(30):
            frame = env.render()
            assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
            layout = layout or frame_layout(env.world.shape, 3, (16, 64) if camera else None)
            assert frame.shape == (layout.height, layout.width, 3)
            if not env.agents:
                break
            observations, *_ = env.step(random_legal(observations, rng))
    assert layout.width == FRAME_WIDTH_PX and layout.height % 2 == 0
    assert len(layout.panorama_boxes) == (3 if camera else 0)


def test_full_size_frames_fit_the_target_width():
    for shape in [(500, 300), (144, 188)]:
        for panorama in [None, (128, 512)]:
            for n in (1, 3, 8):
                layout = frame_layout(shape, n, panorama)
                assert layout.width == FRAME_WIDTH_PX and layout.height <= 800
                x, y = layout.map_origin
                w, h = layout.map_size
                assert x + w <= layout.width and y + h <= layout.height
                for bx, by, bw, bh in layout.panorama_boxes:
                    assert bx >= x + w and bx + bw <= layout.width and by + bh <= layout.height


def make_scene():
    """A small office, two robots in a known window around the start, the rest unknown."""
    world = generate("office", 1000, small_config("office"))
    free = np.argwhere(world.occupancy == FREE)
    goal = np.array(world.goal_cell)
    start = np.array(world.start_cell)
    # Two free cells near the start, 4+ cells apart, 10+ cells from the goal.
    near = free[(np.abs(free - start).max(axis=1) <= 6) & (np.hypot(*(free - goal).T) > 10)]
    first = near[0]
    second = next(c for c in near if np.hypot(*(c - first)) > 4)
    positions = np.array([first, second], dtype=np.float64)
    known = np.full(world.shape, UNKNOWN, dtype=np.int8)
    r0, c0 = start - 8
    known[max(r0, 0) : r0 + 17, max(c0, 0) : c0 + 17] = world.occupancy[
        max(r0, 0) : r0 + 17, max(c0, 0) : c0 + 17
    ]
    state = SimState(
        positions=positions,
        headings=np.array([0.0, math.pi / 2]),
        travelled_cells=np.zeros(2),
        known=known,
        steps=0,
        first_arrival=-1,
        cost_cells=math.nan,
        failed=False,
    )
    trails = [[tuple(p)] for p in positions]
    return world, state, trails


def pixel(frame, layout, row, col):
    x, y = layout.pixel(row, col)
    return tuple(int(v) for v in frame[int(y), int(x)])


def interior_cells(mask, markers, min_distance):
    """Cells whose 3 x 3 block lies in ``mask``, ``min_distance`` cells from every marker."""
    inner = cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8), borderValue=0) > 0
    cells = np.argwhere(inner)
    for marker in markers:
        cells = cells[np.hypot(*(cells - np.asarray(marker)).T) > min_distance]
    return cells


def test_robots_goal_known_unknown_and_frontier_drawn_where_expected():
    world, state, trails = make_scene()
    frame = render_frame(world, state, trails, None)
    layout = frame_layout(world.shape, 2, None)
    assert pixel(frame, layout, *world.goal_cell) == GOAL_RGB
    for i, (row, col) in enumerate(state.positions):
        assert pixel(frame, layout, row, col) == robot_rgb(i)
    markers = [world.goal_cell, *state.positions]
    unknown = state.known == UNKNOWN
    frontier = frontier_mask(state.known)
    hidden = interior_cells(unknown & ~frontier, markers, 6)
    seen = interior_cells(state.known == FREE, markers, 6)
    assert len(hidden) and len(seen) and frontier.any()
    for row, col in hidden[:: max(1, len(hidden) // 20)]:
        true_rgb = SEMANTIC_RGB[int(world.semantic[row, col])]
        assert pixel(frame, layout, row, col) == dimmed_rgb(true_rgb)
    for row, col in seen:
        assert pixel(frame, layout, row, col) == SEMANTIC_RGB[int(world.semantic[row, col])]
    for row, col in np.argwhere(frontier):
        if min(np.hypot(row - r, col - c) for r, c in markers) > 4:
            assert pixel(frame, layout, row, col) == FRONTIER_RGB


def test_frontier_mask_matches_a_brute_force_reference():
    rng = np.random.default_rng(0)
    for shape in [(1, 1), (3, 7), (20, 15), (64, 48)]:
        known = rng.choice(np.array([-1, 0, 1], dtype=np.int8), size=shape, p=[0.5, 0.3, 0.2])
        expected = np.zeros(shape, dtype=bool)
        rows, cols = shape
        for r in range(rows):
            for c in range(cols):
                if known[r, c] != UNKNOWN:
                    continue
                block = known[max(r - 1, 0) : r + 2, max(c - 1, 0) : c + 2]
                expected[r, c] = bool((block == FREE).any())
        assert np.array_equal(frontier_mask(known), expected)


def test_panoramas_are_framed_in_the_robots_colours():
    world, state, trails = make_scene()
    colours = [(10, 200, 30), (200, 10, 160)]
    panoramas = np.stack([np.full((16, 64, 3), c, dtype=np.uint8) for c in colours])
    frame = render_frame(world, state, trails, panoramas)
    layout = frame_layout(world.shape, 2, (16, 64))
    assert frame.shape == (layout.height, layout.width, 3)
    for i, (x, y, w, h) in enumerate(layout.panorama_boxes):
        assert tuple(frame[y + h // 2, x + w // 2]) == colours[i]
        assert tuple(frame[y + h // 2, x - 1]) == robot_rgb(i)
        assert tuple(frame[y + h, x + w // 2]) == robot_rgb(i)


def test_render_frame_rejects_bad_inputs():
    world, state, trails = make_scene()
    with pytest.raises(ValueError, match="one trail per robot"):
        render_frame(world, state, trails[:1], None)
    with pytest.raises(ValueError, match="panoramas"):
        render_frame(world, state, trails, np.zeros((2, 16, 64, 3), dtype=np.float32))
    with pytest.raises(ValueError, match="panoramas"):
        render_frame(world, state, trails, np.zeros((3, 16, 64, 3), dtype=np.uint8))


def test_human_mode_shows_frames_through_human_display(monkeypatch):
    shown = []
    env = small_env_fn("maze", render_mode="human", human_display=shown.append)()
    observations, _ = env.reset(seed=0)
    env.step(random_legal(observations, np.random.default_rng(0)))
    assert env.render() is None
    assert len(shown) == 3 and all(f.dtype == np.uint8 and f.ndim == 3 for f in shown)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="human_display"):
        small_env_fn("maze", render_mode="human")()


# ---- videos -------------------------------------------------------------------------------


def colour_frames(count, shape=(48, 64)):
    return [
        np.full((*shape, 3), (20 * i % 256, 255 - 20 * i % 256, 90), dtype=np.uint8)
        for i in range(count)
    ]


def read_mp4(path):
    capture = cv2.VideoCapture(str(path))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
    capture.release()
    return frames


def test_mp4_round_trip(tmp_path):
    frames = colour_frames(7)
    path = save_video(frames, tmp_path / "clip.mp4", fps=5)
    back = read_mp4(path)
    assert len(back) == 7 and back[0].shape == frames[0].shape
    for original, decoded in zip(frames, back, strict=True):  # lossy: close, not equal
        assert np.abs(original.astype(int) - decoded.astype(int)).mean() < 8
    assert [p.name for p in tmp_path.iterdir()] == ["clip.mp4"]


def test_mp4_of_odd_size_is_padded_not_cropped(tmp_path):
    path = save_video(colour_frames(3, shape=(45, 61)), tmp_path / "odd.mp4")
    assert read_mp4(path)[0].shape == (46, 62, 3)


def test_gif_round_trip(tmp_path):
    frames = colour_frames(5)
    path = save_video(iter(frames), tmp_path / "clip.gif", fps=4)
    with Image.open(path) as image:
        assert image.n_frames == 5 and image.size == (64, 48)
        assert image.info["duration"] == 250
        for i, frame in enumerate(frames):
            image.seek(i)
            assert np.array_equal(np.asarray(image.convert("RGB")), frame)


def test_video_errors_are_clear_and_leave_no_files(tmp_path):
    keep = tmp_path / "keep.mp4"
    save_video(colour_frames(2), keep)
    before = keep.read_bytes()
    with pytest.raises(ValueError, match="empty"):
        save_video([], keep)
    with pytest.raises(ValueError, match="same size"):
        save_video([*colour_frames(2), *colour_frames(1, shape=(40, 64))], keep)
    with pytest.raises(ValueError, match="uint8"):
        save_video([np.zeros((8, 8, 3), dtype=np.float32)], keep)
    with pytest.raises(ValueError, match=r"\.mp4"):
        save_video(colour_frames(2), tmp_path / "clip.avi")
    with pytest.raises(ValueError, match="fps"):
        save_video(colour_frames(2), keep, fps=0)
    assert keep.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["keep.mp4"]


def test_record_episode_saves_every_step_and_summarises(tmp_path):
    summary = record_episode(small_env_fn("office"), tmp_path / "episode.mp4", seed=3, max_steps=6)
    assert summary["steps"] == 6 and summary["frames"] == 7
    assert len(read_mp4(tmp_path / "episode.mp4")) == 7
    assert set(summary["infos"]) == {"robot_0", "robot_1"}
    assert summary["infos"]["robot_0"]["steps"] == 6 and not summary["episode_over"]
    again = record_episode(small_env_fn("office"), tmp_path / "again.gif", seed=3, max_steps=6)
    assert again["returns"] == summary["returns"] and again["infos"] == summary["infos"]


def test_record_episode_with_a_policy_and_an_env(tmp_path):
    env = small_env_fn("maze", render_mode="rgb_array", max_cycles=4)()
    calls = []

    def stay(observations, env):
        calls.append(sorted(observations))
        return {a: env.action_space(a).n - 1 for a in env.agents}

    summary = record_episode(env, tmp_path / "stay.mp4", policy=stay)
    assert summary["episode_over"] and summary["steps"] == 4 == len(calls)
    assert all(info["distance_m"] == 0 for info in summary["infos"].values())
    with pytest.raises(ValueError, match="rgb_array"):
        record_episode(small_env_fn("maze")(), tmp_path / "x.mp4")
    with pytest.raises(TypeError, match="ParallelEnv"):
        record_episode(42, tmp_path / "x.mp4")


def test_random_policy_video_example(tmp_path):
    out = tmp_path / "random.mp4"
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "random_policy_video.py"),
            "--world",
            "maze",
            "--robots",
            "2",
            "--max-steps",
            "5",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert "6 frames" in result.stdout
    assert len(read_mp4(out)) == 6
