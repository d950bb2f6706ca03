"""The subgoal-level RL planner: candidate rows, the subgoal env, policy files, the agent."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("sb3_contrib")

from agents.frontier_agent import AssignmentProblem, FrontierAgent  # noqa: E402
from agents.navigation import TeamView  # noqa: E402
from agents.optimistic import OptimisticAgent  # noqa: E402
from agents.protocol import TaskInfo  # noqa: E402
from agents.rl.subgoal import (  # noqa: E402
    FEATURES,
    SubgoalAgent,
    SubgoalConfig,
    SubgoalParallelEnv,
    SubgoalRule,
    build_subgoal_policy,
    load_subgoal_policy,
    save_subgoal_policy,
)
from agents.rl.train import TrainArgs, train  # noqa: E402
from agents.rl.vec_env import MultiRobotVecEnv  # noqa: E402
from agents.weights_file import CheckpointError  # noqa: E402
from mrlsp_env import make  # noqa: E402
from mrlsp_env.subgoals import Frontier  # noqa: E402

NO_PANO = SubgoalConfig(top_k=4, panorama=False)
COL = {name: i for i, name in enumerate(FEATURES)}


def frontier(fid: int, cells: list[tuple[int, int]]) -> Frontier:
    arr = np.array(cells, dtype=np.int64)
    centroid = tuple(float(v) for v in arr.mean(axis=0))
    return Frontier(fid, arr, centroid, tuple(int(v) for v in arr[0]))


def problem(to_frontier, to_goal, ids, sizes=None) -> AssignmentProblem:
    to_frontier = np.asarray(to_frontier, dtype=np.float64)
    n, m = to_frontier.shape
    sizes = sizes or [1] * m
    frontiers = [frontier(ids[s], [(s, c) for c in range(sizes[s])]) for s in range(m)]
    agents = tuple(f"robot_{i}" for i in range(n))
    view = TeamView(
        np.zeros((5, 5), np.int8),
        agents,
        np.zeros((n, 2)),
        np.zeros((n, 2), np.int64),
        np.ones((n, 17), np.int8),
        (4, 4),
    )
    return AssignmentProblem(view, {}, frontiers, to_frontier, np.asarray(to_goal, float))


def test_rows_rank_by_optimistic_cost_by_hand():
    """Two robots, three frontiers: costs d + d_goal worked out by hand give the order;
    the unreachable frontier is left out and the spare row is masked."""
    rule = SubgoalRule(NO_PANO)
    p = problem(
        to_frontier=[[10.0, 30.0, np.inf], [50.0, 20.0, 5.0]],
        to_goal=[40.0, 10.0, 100.0],
        ids=[7, 8, 9],
        sizes=[3, 1, 2],
    )
    rows, masks = rule.observe(p)
    assert rows.shape == (2, 4, len(FEATURES))
    # Robot 0: frontier 8 costs 40, frontier 7 costs 50, frontier 9 is unreachable.
    np.testing.assert_array_equal(masks[0], [1, 1, 0, 0])
    np.testing.assert_allclose(rows[0, :2, COL["total"]], [0.4, 0.5])
    np.testing.assert_allclose(rows[0, :2, COL["excess"]], [0.0, 0.1])
    np.testing.assert_allclose(rows[0, :2, COL["to_frontier"]], [0.3, 0.1])
    np.testing.assert_allclose(rows[0, :2, COL["size"]], np.log1p([1, 3]) / 5)
    # The teammate is 10 cells closer to frontier 8 (20 against 30).
    np.testing.assert_allclose(rows[0, 0, COL["teammate_closer"]], 0.1)
    # Robot 1: 8 (30), 7 (90), 9 (105).
    np.testing.assert_array_equal(masks[1], [1, 1, 1, 0])
    np.testing.assert_allclose(rows[1, :3, COL["total"]], [0.3, 0.9, 1.05])
    np.testing.assert_allclose(rows[:, 0, COL["robot_index"]], [0.0, 1 / 3])
    assert not rows[:, 3].any()  # the spare row is zeros
    # Choices are rows: robot 0 takes its second (frontier 7, column 0), robot 1 its first.
    np.testing.assert_array_equal(rule.columns(p, [1, 0]), [0, 1])
    rows, _ = rule.observe(p)
    assert rows[0, 1, COL["mine"]] == 1.0 and rows[0, 0, COL["mine"]] == 0.0
    assert rows[0, 0, COL["teammates_on_it"]] == 1.0  # robot 1 targets frontier 8


def test_equal_costs_rank_by_frontier_id():
    rule = SubgoalRule(NO_PANO)
    p = problem([[5.0, 5.0]], [10.0, 10.0], ids=[12, 3])
    rule.observe(p)
    np.testing.assert_array_equal(rule.columns(p, [0]), [1])  # frontier 3 first


def test_always_taking_the_first_row_is_the_one_robot_optimistic_planner():
    """Row 0 is the least d + d_goal, which is the optimistic rule for one robot: the
    subgoal env played that way makes the optimistic planner's moves."""
    env = SubgoalParallelEnv(make("office", small=True, camera=False), NO_PANO)
    reference = make("office", small=True, camera=False)
    for seed in (1000, 1001, 1002):  # 1001: the goal is seen from the start, no choice
        obs, infos = env.reset(seed=seed)
        planner = OptimisticAgent()
        ref_obs, _ = reference.reset(seed=seed)
        planner.reset(TaskInfo.from_env(reference))
        moves = []
        while reference.agents:
            action = planner.act(ref_obs)
            moves.append(action["robot_0"])
            ref_obs, *_ = reference.step(action)
        while env.agents:
            obs, *_, infos = env.step({"robot_0": 0})
        assert infos["robot_0"]["success"]
        assert infos["robot_0"]["steps"] == len(moves)


def test_the_subgoal_env_feeds_the_vec_env_adapter():
    fns = [
        lambda n=n: SubgoalParallelEnv(
            make("maze", small=True, num_robots=n, camera=False), NO_PANO, skip_choiceless=True
        )
        for n in (1, 2)
    ]
    venv = MultiRobotVecEnv(fns, NO_PANO)
    venv.seed(1000)
    obs = venv.reset()
    assert obs["frontiers"].shape == (3, 4, len(FEATURES))
    for _ in range(30):
        masks = np.stack(venv.env_method("action_masks"))
        actions = np.array([int(np.flatnonzero(m)[0]) if m.any() else 0 for m in masks])
        obs, rewards, dones, infos = venv.step(actions)
    venv.close()


def test_policy_file_round_trip_and_refusals(tmp_path):
    policy = build_subgoal_policy(NO_PANO)
    path = save_subgoal_policy(tmp_path / "p.pt", policy, NO_PANO, "maze", {"note": 1})
    loaded = load_subgoal_policy(path)
    assert loaded.config == NO_PANO and loaded.metadata == {"note": 1}
    rows = np.random.default_rng(0).normal(size=(3, 4, len(FEATURES))).astype(np.float32)
    import torch

    with torch.no_grad():
        a = policy.obs_to_tensor({"frontiers": rows})[0]
        np.testing.assert_allclose(
            policy.get_distribution(a).distribution.logits.numpy(),
            loaded.policy.get_distribution(a).distribution.logits.numpy(),
        )
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError):
        load_subgoal_policy(tmp_path / "bad.pt")
    with pytest.raises(ValueError, match="top_k"):
        SubgoalConfig(top_k=0)


@pytest.mark.parametrize("world", ["office", pytest.param("maze", marks=pytest.mark.slow)])
def test_train_then_play_as_a_planner(tmp_path, world):
    """A tiny training run writes a policy that rl_subgoal plays to the goal's end,
    deterministically, through the benchmark registry."""
    out = tmp_path / "run"
    args = TrainArgs(
        world=world,
        level="subgoal",
        top_k=4,
        small=True,
        panorama=False,
        total_timesteps=256,
        n_steps=64,
        batch_size=64,
        workers=0,
        robots=(1, 2),
        eval_seeds="1500",
        select_seeds="1501",
        eval_max_cycles=100,
        select_max_cycles=100,
        checkpoint_every=128,
        out=out,
        progress=False,
    )
    summary = train(args)
    assert (out / "best.pt").exists() and (out / "selection.json").exists()
    assert summary["selected_timesteps"] is not None
    agent = SubgoalAgent(policy=out / "policy.pt")
    assert isinstance(agent, FrontierAgent) and not agent.needs_camera
    runs = []
    for _ in range(2):
        env = make(world, small=True, num_robots=2, camera=False, max_cycles=150)
        obs, _ = env.reset(seed=1502)
        agent.reset(TaskInfo.from_env(env), seed=1502)
        actions = []
        while env.agents:
            act = agent.act(obs)
            actions.append(tuple(act.values()))
            obs, *_ = env.step(act)
        runs.append(actions)
    assert runs[0] == runs[1]


def test_shipped_policy_missing_is_a_clear_error(monkeypatch, tmp_path):
    import agents.rl.subgoal as subgoal

    monkeypatch.setattr(subgoal, "_WEIGHTS_DIR", tmp_path)
    env = make("maze", small=True, camera=False)
    with pytest.raises(ValueError, match="no shipped rl_subgoal policy"):
        SubgoalAgent().reset(TaskInfo.from_env(env))
