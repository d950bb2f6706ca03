"""The RL view's goal-progress inputs by the navigation layer's rule (``progress="navigator"``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.navigation import Navigator, Target, team_view
from agents.protocol import TaskInfo
from agents.rl.observations import ObservationConfig, RobotView
from mrlsp_env import make

CFG = ObservationConfig(crop_cells=8, pool=2, panorama=False, teammates=0)


def octile(a: tuple[int, int], b: tuple[int, int]) -> float:
    """The 8-connected grid distance between two cells of an open grid."""
    dr, dc = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dr, dc) + (math.sqrt(2) - 1) * min(dr, dc)


def test_navigator_progress_by_hand():
    """An open 11 x 11 grid, all unknown: the cost-to-go is the octile distance, so each
    move's change is worked out by hand, and the navigation layer's move is the one
    straight at the goal."""
    view = RobotView(CFG, resolution_m=1.0, num_actions=5, camera_shape=None, step_cells=2.0)
    obs = {
        "map": np.full((11, 11), -1, np.int8),
        "pose": np.array([5.0, 5.0, 0.0], np.float32),  # cell (5, 5)
        "robots": np.array([[5.0, 5.0]], np.float32),
        "goal": np.array([9.0, 5.0], np.float32),  # cell (5, 9)
        "action_mask": np.ones(5, np.int8),
    }
    vector = view.process({"robot_0": obs})["robot_0"]["vector"]
    assert vector.shape == (7 + 5 + 3 * 5,)
    inflated, raw, hint = vector[-15:-10], vector[-10:-5], vector[-5:]
    here = octile((5, 5), (5, 9))
    # Headings 0, pi/2, pi, 3 pi/2 move 2 cells to (5, 7), (7, 5), (5, 3), (3, 5).
    ends = [(5, 7), (7, 5), (5, 3), (3, 5)]
    expected = [(octile(e, (5, 9)) - here) / 2.0 for e in ends] + [0.0]
    np.testing.assert_allclose(inflated, expected, atol=1e-6)
    np.testing.assert_allclose(raw, expected, atol=1e-6)  # no known walls: fields agree
    assert expected[0] == pytest.approx(-1.0) and expected[2] == pytest.approx(1.0)
    np.testing.assert_array_equal(hint, [1, 0, 0, 0, 0])


def test_forbidden_moves_score_worst_and_a_walled_in_robot_stays():
    view = RobotView(CFG, resolution_m=1.0, num_actions=5, camera_shape=None, step_cells=2.0)
    obs = {
        "map": np.full((11, 11), -1, np.int8),
        "pose": np.array([5.0, 5.0, 0.0], np.float32),
        "robots": np.array([[5.0, 5.0]], np.float32),
        "goal": np.array([9.0, 5.0], np.float32),
        "action_mask": np.array([0, 0, 0, 0, 1], np.int8),  # only "stay"
    }
    vector = view.process({"robot_0": obs})["robot_0"]["vector"]
    np.testing.assert_allclose(vector[-15:-10], [1.5, 1.5, 1.5, 1.5, 0.0])
    np.testing.assert_array_equal(vector[-5:], [0, 0, 0, 0, 1])


@pytest.mark.parametrize("world", ["office", "maze"])
def test_hint_is_the_optimistic_navigation_move_along_an_episode(world):
    """The one-hot is the move the planners' navigation layer takes to the goal through
    unknown space (read through :func:`agents.navigation.team_view`, the planners' own
    reading of observations), for every robot of a random 3-robot episode."""
    env = make(world, small=True, num_robots=3, camera=False)
    view = RobotView.from_env(env, ObservationConfig(panorama=False))
    task = TaskInfo.from_env(env)
    navigator = Navigator(task)
    obs, _ = env.reset(seed=1003)
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(25):
        if not env.agents:
            break
        got = view.process(obs)
        tv = team_view(obs, task)
        expected = navigator.drive(tv, [Target.goal(tv.goal_cell, through_unknown=True)] * 3)
        for agent in obs:
            hint = got[agent]["vector"][-view.num_actions :]
            assert hint.sum() == 1.0 and int(np.argmax(hint)) == expected[agent]
            checked += 1
        actions = {a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"]))) for a in obs}
        obs, *_ = env.step(actions)
    assert checked >= 30


@pytest.mark.parametrize("world", ["office", "maze"])
def test_following_the_hint_reaches_the_goal(world):
    """Greedy descent of the navigation layer's scores is the optimistic drive to the goal,
    which always arrives on these small worlds (the "cells" rule's local minima do not
    trap it)."""
    env = make(world, small=True, num_robots=1, camera=False, max_cycles=400)
    view = RobotView.from_env(env, ObservationConfig(panorama=False))
    for seed in (1000, 1001, 1002):
        obs, _ = env.reset(seed=seed)
        infos: dict = {}
        while env.agents:
            vector = view.process(obs)["robot_0"]["vector"]
            obs, _, _, _, infos = env.step({"robot_0": int(np.argmax(vector[-view.num_actions :]))})
        assert infos["robot_0"]["success"], (world, seed)


def test_progress_rule_is_checked_and_old_configs_read_as_cells():
    with pytest.raises(ValueError, match="progress must be one of"):
        ObservationConfig(progress="euclid")
    old = '{"crop_cells": 96, "goal_progress": true, "goal_scale_m": 50.0, "panorama": true, '
    old += '"panorama_pool": 4, "pool": 2, "teammates": 2}'
    assert ObservationConfig.from_json(old).progress == "cells"
    new = ObservationConfig()
    assert new.progress == "navigator" and ObservationConfig.from_json(new.to_json()) == new
