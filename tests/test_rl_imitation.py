"""Behaviour cloning of the navigation layer's move (the flat policy's warm start)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

from agents.navigation import Navigator, Target, team_view  # noqa: E402
from agents.protocol import TaskInfo  # noqa: E402
from agents.rl.imitation import clone, collect, teacher_moves  # noqa: E402
from agents.rl.observations import ObservationConfig  # noqa: E402
from agents.rl.policy import PolicySettings, build_policy, masked_greedy  # noqa: E402
from agents.rl.train import TrainArgs  # noqa: E402
from agents.rl.vec_env import MultiRobotVecEnv  # noqa: E402
from mrlsp_env import make  # noqa: E402

VIEW = ObservationConfig(crop_cells=32, pool=2, panorama=False)


def test_teacher_is_the_last_one_hot():
    vectors = np.zeros((2, 10), np.float32)
    vectors[0, -5 + 3] = 1.0
    vectors[1, -5 + 0] = 1.0
    vectors[:, :5] = 9.0  # earlier entries do not count
    np.testing.assert_array_equal(teacher_moves(vectors, 5), [3, 0])


def test_collected_labels_are_the_navigation_layers_moves():
    """Without exploration, the recorded labels are the moves the planners' navigation
    layer makes toward the goal through unknown space (checked independently through
    ``team_view`` and ``Navigator`` on a twin env replaying the same moves)."""
    vec = MultiRobotVecEnv([functools.partial(make, "maze", small=True, camera=False)], VIEW)
    vec.seed(1000)
    data = collect(vec, 40, vec.action_space.n, explore=0.0)
    vec.close()
    twin = make("maze", small=True, camera=False)
    obs, _ = twin.reset(seed=1000)
    task = TaskInfo.from_env(twin)
    navigator = Navigator(task)
    for label in data["actions"][:40]:
        if not twin.agents:
            break
        view = team_view(obs, task)
        expected = navigator.drive(view, [Target.goal(view.goal_cell, through_unknown=True)])
        assert label == expected["robot_0"]
        obs, *_ = twin.step({"robot_0": int(label)})
    assert data["obs/map"].shape[0] == data["masks"].shape[0] == len(data["actions"]) >= 40


def test_cloning_learns_the_teacher():
    vec = MultiRobotVecEnv(
        [functools.partial(make, "office", small=True, num_robots=2, camera=False)], VIEW
    )
    vec.seed(1001)
    data = collect(vec, 600, vec.action_space.n, explore=0.2, seed=1)
    policy = build_policy(vec.observation_space, vec.action_space.n, PolicySettings())
    vec.close()
    before = np.mean(masked_greedy(policy, _obs(data), data["masks"]) == data["actions"])
    history = clone(policy, data, epochs=8, batch_size=64, seed=1)
    after = np.mean(masked_greedy(policy, _obs(data), data["masks"]) == data["actions"])
    assert history[-1]["loss"] < history[0]["loss"]
    assert after > max(0.8, before + 0.3), (before, after)


def _obs(data):
    return {k[4:]: v for k, v in data.items() if k.startswith("obs/")}


def test_bc_needs_the_navigator_teacher():
    with pytest.raises(ValueError, match="bc_steps needs"):
        TrainArgs(bc_steps=10, progress_rule="cells")
    with pytest.raises(ValueError, match="bc_steps needs"):
        TrainArgs(bc_steps=10, level="subgoal")
