"""Every environment through the conformance battery of :mod:`mrlsp_env.test`."""

from __future__ import annotations

import functools
import pickle

import numpy as np
import pytest

from mrlsp_env import maze_v0, office_v0
from mrlsp_env.envs.navigation import NavigationEnv
from mrlsp_env.maps import small_config
from mrlsp_env.test import ConformanceError, check

MODULES = {"office": office_v0, "maze": maze_v0}
SMALL_CAMERA = {"camera_height_px": 16, "camera_width_px": 64}
# The 22 x 28 cell small maze is small next to the default goal radius (3 steps =
# 5.4 cells): random first steps often reach the goal, and PettingZoo's max_cycles_test
# needs episodes that last 4 steps. A radius of one step keeps them going.
SMALL_SETTINGS = {
    "office": SMALL_CAMERA,
    "maze": {**SMALL_CAMERA, "goal_radius_steps": 1.0},
}


def small_env_fn(kind, num_robots=2, **kwargs):
    """Build-function of a small world with a small camera; ``kwargs`` override."""
    return functools.partial(
        MODULES[kind].parallel_env,
        world_config=small_config(kind),
        num_robots=num_robots,
        **{**SMALL_SETTINGS[kind], **kwargs},
    )


@pytest.mark.parametrize("num_robots", [1, 2, 3])
@pytest.mark.parametrize("kind", ["office", "maze"])
def test_small_worlds_pass_the_battery(kind, num_robots):
    seconds = check(small_env_fn(kind, num_robots), num_cycles=60)
    assert set(seconds) >= {"parallel_api_test", "aec_api_test", "pickle_roundtrip"}


@pytest.mark.parametrize("kind", ["office", "maze"])
def test_camera_off_passes_the_battery(kind):
    check(small_env_fn(kind, 2, camera=False), num_cycles=40)


@pytest.mark.slow  # full-size worlds with the 128 x 512 camera
@pytest.mark.parametrize("kind", ["office", "maze"])
def test_full_size_smoke(kind):
    """A few steps of the full-size world with the default 128 x 512 camera."""
    env = MODULES[kind].parallel_env(num_robots=2, render_mode="rgb_array")
    observations, infos = env.reset(seed=1000)
    space = env.observation_space("robot_0")
    assert space["panorama"].shape == (128, 512, 3)
    rng = np.random.default_rng(0)
    shape = env.render().shape
    for _ in range(5):
        assert all(space.contains(obs) for obs in observations.values())
        actions = {
            a: int(rng.choice(np.flatnonzero(observations[a]["action_mask"]))) for a in env.agents
        }
        observations, rewards, terminations, truncations, infos = env.step(actions)
        assert env.render().shape == shape
    clone = pickle.loads(pickle.dumps(env))
    assert clone.sim_state.steps == env.sim_state.steps == 5


# ---- the battery catches faults ---------------------------------------------------------


class _Unpicklable(NavigationEnv):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._callback = lambda: None  # lambdas do not pickle


class _FrameSizeDrifts(NavigationEnv):
    def render(self):
        frame = super().render()
        if frame is None:
            return None
        return np.ascontiguousarray(frame[: frame.shape[0] - self.sim_state.steps % 2])


class _NoisyReward(NavigationEnv):
    def step(self, actions):
        observations, rewards, terminations, truncations, infos = super().step(actions)
        noise = float(np.random.default_rng().normal())
        return (
            observations,
            {a: r + noise for a, r in rewards.items()},
            terminations,
            truncations,
            infos,
        )


@pytest.mark.parametrize(
    ("env_type", "failing_check"),
    [
        (_Unpicklable, "pickle_roundtrip"),
        (_FrameSizeDrifts, "render_frames"),
        (_NoisyReward, "seed_test"),
    ],
)
def test_the_battery_catches_faults(env_type, failing_check):
    env_fn = functools.partial(
        env_type, "maze", world_config=small_config("maze"), num_robots=2, **SMALL_SETTINGS["maze"]
    )
    with pytest.raises(ConformanceError, match=failing_check):
        check(env_fn, num_cycles=20)


def test_check_rejects_a_bad_num_cycles():
    with pytest.raises(ValueError, match="num_cycles"):
        check(small_env_fn("maze", 1), num_cycles=0)
