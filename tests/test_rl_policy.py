"""The RL baseline's policy files and RLAgent (the rest is in test_rl.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")


from agents.protocol import TaskInfo  # noqa: E402
from agents.registry import make_agent  # noqa: E402
from agents.rl.agent import WEIGHTS_DIR, RLAgent  # noqa: E402
from agents.rl.observations import RobotView  # noqa: E402
from agents.rl.policy import (  # noqa: E402
    PolicySettings,
    build_policy,
    load_policy,
    masked_greedy,
    save_policy,
)
from agents.weights_file import CheckpointError  # noqa: E402
from tests.test_rl import NO_PANO, small_env  # noqa: E402


def test_policy_file_round_trip_and_tampering(tmp_path):
    view = RobotView(NO_PANO, 0.3, 17, None)
    settings = PolicySettings(features_dim=32, net_arch=(16,))
    policy = build_policy(view.observation_space, 17, settings)
    path = save_policy(tmp_path / "p.pt", policy, NO_PANO, settings, 17, "maze", {"note": 1})
    loaded = load_policy(path)
    assert loaded.observation == NO_PANO and loaded.settings == settings
    assert loaded.world == "maze" and loaded.metadata == {"note": 1}
    rng = np.random.default_rng(0)
    batch = {
        k: np.stack([space.sample() for _ in range(4)])
        for k, space in view.observation_space.spaces.items()
    }
    masks = rng.random((4, 17)) < 0.5
    np.testing.assert_array_equal(
        masked_greedy(policy, batch, masks), masked_greedy(loaded.policy, batch, masks)
    )
    assert all(
        masks[i, a] or not masks[i].any() for i, a in enumerate(masked_greedy(policy, batch, masks))
    )
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    (tmp_path / "bad.pt").write_bytes(bytes(data))
    with pytest.raises(CheckpointError):
        load_policy(tmp_path / "bad.pt")
    with pytest.raises(FileNotFoundError):
        load_policy(tmp_path / "missing.pt")


def test_policy_of_another_world_version_is_refused(tmp_path, monkeypatch):
    import torch

    from mrlsp_env import maps

    view = RobotView(NO_PANO, 0.5, 17, None)
    settings = PolicySettings(features_dim=32, net_arch=(16,))
    policy = build_policy(view.observation_space, 17, settings)
    path = save_policy(tmp_path / "p.pt", policy, NO_PANO, settings, 17, "office", {})
    assert torch.load(path, weights_only=True)["world_version"] == maps.generator_version("office")
    load_policy(path)
    monkeypatch.setitem(maps.GENERATOR_VERSIONS, "office", 99)
    with pytest.raises(CheckpointError, match="office worlds of generator version .* retrain"):
        load_policy(path)


def test_resuming_a_run_of_other_worlds_is_refused(tmp_path, monkeypatch):
    from agents.rl.train import WORLDS_FILE, check_run_worlds
    from mrlsp_env import maps

    check_run_worlds(tmp_path, "office", resume=False)
    stored = json.loads((tmp_path / WORLDS_FILE).read_text())
    assert stored == {"world": "office", "world_version": maps.generator_version("office")}
    check_run_worlds(tmp_path, "office", resume=True)
    with pytest.raises(ValueError, match="maze worlds"):
        check_run_worlds(tmp_path, "maze", resume=True)
    monkeypatch.setitem(maps.GENERATOR_VERSIONS, "office", 99)
    with pytest.raises(ValueError, match="generator version .* another --out"):
        check_run_worlds(tmp_path, "office", resume=True)
    # A run folder from before the record holds generator-1 worlds.
    (tmp_path / WORLDS_FILE).unlink()
    monkeypatch.setitem(maps.GENERATOR_VERSIONS, "office", 1)
    check_run_worlds(tmp_path, "office", resume=True)


@pytest.mark.parametrize("world", ["office", "maze"])
def test_shipped_policy_loads_and_acts_legally(world):
    assert (WEIGHTS_DIR / f"{world}.pt").exists()
    agent = make_agent("rl")
    assert isinstance(agent, RLAgent) and agent.needs_camera
    env = small_env(world, num_robots=2, camera=True)
    obs, _ = env.reset(seed=1004)
    agent.reset(TaskInfo.from_env(env), seed=1004)
    for _ in range(10):
        actions = agent.act(obs)
        for a, x in actions.items():
            assert obs[a]["action_mask"][x] == 1
        obs, *_ = env.step(actions)
        if not env.agents:
            break
    # Same seed, same decisions.
    again = make_agent("rl")
    obs, _ = env.reset(seed=1004)
    again.reset(TaskInfo.from_env(env), seed=1004)
    agent.reset(TaskInfo.from_env(env), seed=1004)
    assert again.act(obs) == agent.act(obs)


@pytest.mark.parametrize("step_cells", [1.5, 2.5])
def test_rl_agent_sees_what_the_env_view_sees_at_another_step_length(step_cells):
    # The agent's features (goal progress per move) must use the env's step length, as
    # RobotView.from_env does; a default 1.8 would be silently wrong here.
    env = small_env("office", num_robots=1, camera=True, step_cells=step_cells)
    obs, _ = env.reset(seed=1004)
    agent = make_agent("rl")
    agent.reset(TaskInfo.from_env(env), seed=1004)
    agent.act(obs)
    reference = RobotView.from_env(env, agent._file.observation)
    assert agent._view.step_cells == reference.step_cells == step_cells
    ours, theirs = agent._view.process(obs), reference.process(obs)
    for key in theirs["robot_0"]:
        np.testing.assert_array_equal(ours["robot_0"][key], theirs["robot_0"][key])


def test_rl_agent_names_missing_policies_clearly(tmp_path):
    env = small_env("maze")
    task = TaskInfo.from_env(env)
    with pytest.raises(ValueError, match="no shipped RL policy"):
        RLAgent().reset(TaskInfo(**{**task.__dict__, "world_kind": "castle"}))
    with pytest.raises(FileNotFoundError):
        RLAgent(policy=tmp_path / "none.pt").reset(task)
    with pytest.raises(RuntimeError, match="reset"):
        RLAgent().act({"robot_0": {}})
