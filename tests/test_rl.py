"""The RL baseline: observations, the VecEnv adapter, policy files, training, RLAgent."""

from __future__ import annotations

import dataclasses
import functools
import pickle

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

from sb3_contrib import MaskablePPO  # noqa: E402
from sb3_contrib.common.maskable.utils import get_action_masks  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402

from agents.protocol import TaskInfo  # noqa: E402
from agents.registry import make_agent  # noqa: E402
from agents.rl.observations import MAP_CHANNELS, ObservationConfig, RobotView  # noqa: E402
from agents.rl.policy import (  # noqa: E402
    PolicySettings,
    build_policy,
    load_policy,
    masked_greedy,
)
from agents.rl.train import TrainArgs, evaluate, parse_args, train  # noqa: E402
from agents.rl.vec_env import MultiRobotVecEnv  # noqa: E402
from agents.rl.wrappers import RobotViewEnv, RobotViewParallelEnv  # noqa: E402
from mrlsp_env import maze_v0, office_v0  # noqa: E402
from mrlsp_env.maps import maze, small_config  # noqa: E402
from mrlsp_env.wrappers.single_robot import SingleRobotEnv  # noqa: E402
from tests.reference import dijkstra  # noqa: E402

NO_PANO = ObservationConfig(crop_cells=32, pool=2, panorama=False)
#: A straight corridor (one row of ten maze cells): the goal is at one end.
CORRIDOR = maze.MazeConfig(
    lattice_rows=1,
    lattice_cols=10,
    corridor_width_cells=4,
    wall_thickness_cells=2,
    border_cells=1,
    min_route_cells=10,
)


def small_env(world: str, num_robots: int = 1, camera: bool = False, **kwargs):
    """A picklable-by-cloudpickle factory output: one small env."""
    extra = {"goal_radius_steps": 1.0} if world == "maze" else {}
    module = maze_v0 if world == "maze" else office_v0
    return module.parallel_env(
        num_robots=num_robots,
        camera=camera,
        camera_threads=1,
        world_config=kwargs.pop("world_config", small_config(world)),
        **{**extra, **kwargs},
    )


def factory(world: str, num_robots: int = 1, **kwargs):
    return functools.partial(small_env, world, num_robots, **kwargs)


def random_actions(masks: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.array([rng.choice(np.flatnonzero(m)) for m in masks])


# ---- observations -----------------------------------------------------------------------


def test_view_of_a_hand_built_observation():
    """Crop channels, out-of-world cells, teammate/goal marks and the vector, by hand."""
    cfg = ObservationConfig(
        crop_cells=8, pool=2, panorama=False, teammates=2, goal_scale_m=10.0, goal_progress=False
    )
    view = RobotView(cfg, resolution_m=1.0, num_actions=5, camera_shape=None)
    known = np.full((6, 6), -1, np.int8)  # unknown
    known[2:4, 2:4] = 0  # free block around the robot
    known[2, 4] = 1  # one wall cell
    # The robot at cell (3, 3) (x = col + 0.5, y = row + 0.5); a teammate at (1, 2),
    # the goal at (5, 5).
    robots = np.array([[3.5, 3.5], [2.5, 1.5]], np.float32)
    obs = {
        "map": known,
        "pose": np.array([3.5, 3.5, np.pi / 2], np.float32),
        "robots": robots,
        "goal": np.array([5.5, 5.5], np.float32),
        "action_mask": np.array([1, 0, 1, 0, 1], np.int8),
    }
    out = view.process_one(obs, index=0)
    m = out["map"]
    assert m.shape == (len(MAP_CHANNELS), 4, 4) and m.dtype == np.uint8
    # Crop rows/cols -1..6 (top-left -1): pixel (0, 0) covers cells (-1..0, -1..0):
    # three outside the world (occupied) and (0, 0) unknown.
    assert (m[0, 0, 0], m[1, 0, 0], m[2, 0, 0]) == (0, 191, 64)
    # Pixel (1, 1) covers cells (1..2, 1..2): (2, 2) free, three unknown.
    assert (m[0, 1, 1], m[1, 1, 1], m[2, 1, 1]) == (64, 0, 191)
    # Pixel (1, 2) covers cells (1..2, 3..4): (2, 3) free, (2, 4) wall, two unknown.
    assert (m[0, 1, 2], m[1, 1, 2], m[2, 1, 2]) == (64, 64, 128)
    # Teammate at cell (1, 2) -> pixel (1, 1); goal cell (5, 5) -> pixel (3, 3).
    assert np.flatnonzero(m[3]).tolist() == [1 * 4 + 1]
    assert np.flatnonzero(m[4]).tolist() == [3 * 4 + 3]
    v = out["vector"]
    assert v.shape == (7 + 3 * 2 + 5,)
    np.testing.assert_allclose(v[:2], [0.2, 0.2], atol=1e-6)  # goal (2, 2) m / 10 m
    np.testing.assert_allclose(v[2:4], [np.sqrt(0.5)] * 2, atol=1e-6)
    np.testing.assert_allclose(v[4], np.log1p(np.hypot(2, 2)) / 5, atol=1e-6)
    np.testing.assert_allclose(v[5:7], [0.0, 1.0], atol=1e-6)  # heading pi/2
    np.testing.assert_allclose(v[7:10], [-0.1, -0.2, 1.0], atol=1e-6)  # the teammate
    np.testing.assert_allclose(v[10:13], [0.0, 0.0, 0.0])  # no second teammate
    np.testing.assert_allclose(v[13:], [1, 0, 1, 0, 1])
    assert view.observation_space.contains(out)


def test_goal_progress_by_hand():
    """Each move's change of the optimistic goal distance, on an open 9 x 9 room with one
    wall cell, against distances worked out by hand."""
    cfg = ObservationConfig(crop_cells=8, pool=2, panorama=False, teammates=0, progress="cells")
    view = RobotView(cfg, resolution_m=1.0, num_actions=5, camera_shape=None, step_cells=2.0)
    known = np.full((9, 9), -1, np.int8)  # all unknown: optimistic paths pass
    known[4, 6] = 1  # a wall cell two cells right of the robot
    obs = {
        "map": known,
        "pose": np.array([4.5, 4.5, 0.0], np.float32),  # cell (4, 4)
        "robots": np.array([[4.5, 4.5]], np.float32),
        "goal": np.array([8.5, 4.5], np.float32),  # cell (4, 8)
        "action_mask": np.ones(5, np.int8),
    }
    progress = view.process({"robot_0": obs})["robot_0"]["vector"][-5:]
    # A textbook Dijkstra gives the optimistic distances; moves of 2 cells along
    # headings 0, pi/2, pi, 3 pi/2 land on cells (4, 6) (the wall), (6, 4), (4, 2), (2, 4).
    d = dijkstra(known != 1, [(4, 8)])
    expected = [1.5] + [(d[c] - d[4, 4]) / 2.0 for c in ((6, 4), (4, 2), (2, 4))] + [0.0]
    np.testing.assert_allclose(progress, expected, atol=1e-6)
    assert expected[2] == pytest.approx(1.0)  # straight away from the goal: one step worse
    assert expected[1] == pytest.approx(expected[3])  # symmetric about the robot's row


def test_goal_progress_of_a_team_equals_the_whole_field():
    """One early-stopping search for the whole team reads the same distances as a
    textbook Dijkstra over the whole map, along a random 3-robot office episode."""
    env = small_env("office", num_robots=3)
    view = RobotView.from_env(env, dataclasses.replace(NO_PANO, progress="cells"))
    raw, _ = env.reset(seed=1004)
    rng = np.random.default_rng(1)
    for _ in range(6):
        got = view.process(raw)
        first = raw["robot_0"]
        goal_cell = view._cell(np.asarray(first["goal"], np.float64))
        field = dijkstra(first["map"] != 1, [goal_cell])
        rows, cols = field.shape
        for agent, obs in raw.items():
            me = np.asarray(obs["pose"], np.float64)[:2]
            cells = view._progress_cells(me)
            lookup = {c: field[c] for c in cells if 0 <= c[0] < rows and 0 <= c[1] < cols}
            expected = view._progress(lookup, me)
            np.testing.assert_allclose(got[agent]["vector"][-len(expected) :], expected, atol=1e-6)
        actions = {a: int(rng.choice(np.flatnonzero(raw[a]["action_mask"]))) for a in raw}
        raw, *_ = env.step(actions)


def test_teammates_at_the_same_cell_are_still_teammates():
    env = small_env("office", num_robots=3)
    view = RobotView.from_env(env, NO_PANO)
    obs, _ = env.reset(seed=1000)
    out = view.process(obs)
    for agent in env.possible_agents:
        assert out[agent]["vector"][7 + 2] == 1.0 and out[agent]["vector"][10 + 2] == 1.0
    assert out["robot_0"]["vector"].shape == (7 + 6 + 17 + 3 * 17,)


def test_panorama_is_block_averaged():
    env = small_env("office", camera=True)
    view = RobotView.from_env(env, ObservationConfig(panorama=True, panorama_pool=4))
    obs, _ = env.reset(seed=1001)
    pano = obs["robot_0"]["panorama"].astype(float)
    expected = pano.reshape(32, 4, 128, 4, 3).mean(axis=(1, 3)).transpose(2, 0, 1)
    got = view.process(obs)["robot_0"]["panorama"]
    assert got.shape == (3, 32, 128)
    assert np.abs(got - expected).max() <= 0.5


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"crop_cells": 33, "pool": 2}, "multiple of pool"),
        ({"crop_cells": 0}, "crop_cells"),
        ({"teammates": -1}, "teammates"),
        ({"goal_scale_m": 0}, "goal_scale_m"),
        ({"panorama": 1}, "panorama"),
    ],
)
def test_bad_observation_configs_raise(kwargs, message):
    with pytest.raises((TypeError, ValueError), match=message):
        ObservationConfig(**kwargs)


def test_panorama_view_needs_the_camera():
    with pytest.raises(ValueError, match="camera"):
        RobotView.from_env(small_env("maze"), ObservationConfig(panorama=True))


def test_observation_config_json_round_trip():
    cfg = ObservationConfig(crop_cells=64, pool=4, teammates=3)
    assert ObservationConfig.from_json(cfg.to_json()) == cfg
    with pytest.raises(ValueError, match="allowed keys"):
        ObservationConfig.from_json('{"crop": 3}')


# ---- wrappers and SB3's checks -----------------------------------------------------------


@pytest.mark.parametrize("world", ["office", "maze"])
def test_single_robot_view_passes_sb3_check_env(world):
    extra = {"goal_radius_steps": 1.0} if world == "maze" else {}
    base = SingleRobotEnv(world, world_config=small_config(world), camera=True, **extra)
    env = RobotViewEnv(base, ObservationConfig())
    check_env(env, warn=False)
    obs, _ = env.reset(seed=1000)
    assert env.observation_space.contains(obs)
    assert env.action_masks().dtype == bool


def test_parallel_wrapper_matches_the_view():
    env = small_env("maze", num_robots=2)
    wrapped = RobotViewParallelEnv(small_env("maze", num_robots=2), NO_PANO)
    view = RobotView.from_env(env, NO_PANO)
    raw, _ = env.reset(seed=1003)
    got, _ = wrapped.reset(seed=1003)
    rng = np.random.default_rng(0)
    for _ in range(5):
        for agent in env.possible_agents:
            for key in got[agent]:
                np.testing.assert_array_equal(got[agent][key], view.process(raw)[agent][key])
        actions = {a: int(rng.choice(np.flatnonzero(raw[a]["action_mask"]))) for a in raw}
        assert all(wrapped.action_mask(a)[x] for a, x in actions.items())
        raw, *_ = env.step(actions)
        got, *_ = wrapped.step(actions)
    assert wrapped.observation_space("robot_1") == view.observation_space


# ---- the VecEnv adapter ----------------------------------------------------------------


def test_vec_env_round_trip_against_stepping_the_envs_by_hand():
    """Slots, rewards, dones, terminal observations and resets equal a hand-run of the
    same env copies with the same seeds and actions."""
    fns = [factory("maze", 1, max_cycles=12), factory("maze", 2, max_cycles=12)]
    venv = MultiRobotVecEnv(fns, NO_PANO)
    refs = [fn() for fn in fns]
    view = RobotView.from_env(refs[0], NO_PANO)
    assert venv.num_envs == 3 and venv.copy_slots == [1, 2]
    venv.seed(1000)
    obs = venv.reset()
    raw = [refs[0].reset(seed=1000)[0], refs[1].reset(seed=1001)[0]]

    def expected(raws):
        slots = [
            view.process(r)[a]
            for r, ref in zip(raws, refs, strict=True)
            for a in ref.possible_agents
        ]
        return {k: np.stack([s[k] for s in slots]) for k in slots[0]}

    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(30):
        for key, value in expected(raw).items():
            np.testing.assert_array_equal(obs[key], value)
        masks = get_action_masks(venv)
        np.testing.assert_array_equal(
            masks,
            np.stack([r[a]["action_mask"].astype(bool) for r in raw for a in sorted(r)]),
        )
        actions = random_actions(masks, rng)
        obs, rewards, dones, infos = venv.step(actions)
        slot = 0
        for c, ref in enumerate(refs):
            agents = ref.possible_agents
            step_actions = {a: int(actions[slot + i]) for i, a in enumerate(agents)}
            r_obs, r_rew, r_term, r_trunc, _ = ref.step(step_actions)
            done = not ref.agents
            for i, a in enumerate(agents):
                assert rewards[slot + i] == pytest.approx(r_rew[a])
                assert dones[slot + i] == done
                if done:
                    ends += 1
                    term_obs = view.process(r_obs)[a]
                    for key in term_obs:
                        np.testing.assert_array_equal(
                            infos[slot + i]["terminal_observation"][key], term_obs[key]
                        )
                    assert infos[slot + i]["TimeLimit.truncated"] == (r_trunc[a] and not r_term[a])
                else:
                    assert "terminal_observation" not in infos[slot + i]
            if done:
                r_obs, _ = ref.reset()
            raw[c] = r_obs
            slot += len(agents)
    assert ends >= 3  # both copies ended (12-step limit) and were reset
    venv.close()


def test_truncation_and_success_flags():
    # Staying put until the step limit: truncated, not terminated.
    venv = MultiRobotVecEnv([factory("maze", 2, max_cycles=4)], NO_PANO)
    venv.seed(1000)
    venv.reset()
    stay = np.full(2, 16)
    for step in range(4):
        _, _, dones, infos = venv.step(stay)
        assert dones.all() == (step == 3)
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert all(info["success"] is False for info in infos)
    # Reaching the goal: done and not truncated. Drive with the known-map oracle.
    env = small_env("maze")
    oracle = make_agent("known_map")
    obs, _ = env.reset(seed=1002)
    oracle.reset(TaskInfo.from_env(env), world=env.world)
    venv = MultiRobotVecEnv([factory("maze", 1)], NO_PANO)
    venv.seed(1002)
    venv.reset()
    while True:
        action = oracle.act(obs)
        obs, *_ = env.step(action)
        _, _, dones, infos = venv.step(np.array([action["robot_0"]]))
        if dones[0]:
            break
    assert infos[0]["success"] is True and infos[0]["TimeLimit.truncated"] is False


def test_workers_give_the_same_results_as_in_process():
    fns = [factory("office", 1, max_cycles=10), factory("maze", 1, max_cycles=10)]
    local, remote = MultiRobotVecEnv(fns, NO_PANO), MultiRobotVecEnv(fns, NO_PANO, workers=2)
    try:
        for venv in (local, remote):
            venv.seed(7)
        a, b = local.reset(), remote.reset()
        rng = np.random.default_rng(3)
        for _ in range(15):
            for key in a:
                np.testing.assert_array_equal(a[key], b[key])
            masks = local.env_method("action_masks")
            np.testing.assert_array_equal(
                np.stack(masks), np.stack(remote.env_method("action_masks"))
            )
            actions = random_actions(np.stack(masks), rng)
            a, ra, da, _ = local.step(actions)
            b, rb, db, _ = remote.step(actions)
            np.testing.assert_array_equal(ra, rb)
            np.testing.assert_array_equal(da, db)
        assert remote.get_attr("world_kind") == ["office", "maze"]
        remote.set_attr("render_mode", None, indices=[1])
        spaces = remote.env_method("observation_space", "robot_0", indices=[0, 1])
        assert [s["map"].shape for s in spaces] == [
            local.get_attr("observation_space")[i]("robot_0")["map"].shape for i in (0, 1)
        ]
        assert remote.has_attr("action_masks") and remote.env_is_wrapped(object) == [False, False]
    finally:
        local.close()
        remote.close()
        remote.close()  # idempotent


@pytest.mark.slow  # pickles and rebuilds worker processes; the worker-results test stays
def test_pickling_the_vectorised_env():
    fns = [factory("maze", 2, max_cycles=30)]
    venv = MultiRobotVecEnv(fns, NO_PANO)
    venv.seed(5)
    venv.reset()
    venv.step(np.array([0, 16]))
    clone = pickle.loads(pickle.dumps(venv))
    rng = np.random.default_rng(0)
    for _ in range(5):
        actions = random_actions(venv.action_masks(), rng)
        a, ra, _, _ = venv.step(actions)
        b, rb, _, _ = clone.step(actions)
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
        np.testing.assert_array_equal(ra, rb)
    # Worker mode pickles how to rebuild itself: a fresh, working VecEnv.
    remote = MultiRobotVecEnv(fns, NO_PANO, workers=1)
    rebuilt = pickle.loads(pickle.dumps(remote))
    try:
        rebuilt.seed(5)
        assert rebuilt.reset()["map"].shape == (2, 5, 16, 16)
    finally:
        remote.close()
        rebuilt.close()


class _DroppingEnv:
    """Wraps a 2-robot env but lets robot_1 leave after the first step."""

    def __init__(self):
        self.env = small_env("maze", 2)
        self.possible_agents = self.env.possible_agents
        self.agents: list[str] = []
        self.render_mode = None
        for name in ("cfg", "world_config", "action_space", "close"):
            setattr(self, name, getattr(self.env, name))

    def reset(self, seed=None, options=None):
        out = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        return out

    def step(self, actions):
        out = self.env.step(actions)
        self.agents = ["robot_0"]
        return out


def test_bad_inputs_raise_clearly():
    with pytest.raises(ValueError, match="at least one"):
        MultiRobotVecEnv([])
    with pytest.raises(TypeError, match="callable"):
        MultiRobotVecEnv([small_env("maze")])
    with pytest.raises(ValueError, match="workers"):
        MultiRobotVecEnv([factory("maze")], NO_PANO, workers=-1)
    with pytest.raises(ValueError, match="same observation and action spaces"):
        MultiRobotVecEnv([factory("maze"), factory("maze", num_headings=8)], NO_PANO)
    venv = MultiRobotVecEnv([factory("maze", 2)], NO_PANO)
    venv.reset()
    with pytest.raises(ValueError, match="2 actions"):
        venv.step(np.zeros(3, int))
    with pytest.raises(IndexError, match="slot index"):
        venv.get_attr("cfg", indices=[5])
    dropping = MultiRobotVecEnv([_DroppingEnv], NO_PANO)
    dropping.reset()
    with pytest.raises(RuntimeError, match="left the episode early"):
        dropping.step(np.array([16, 16]))


# ---- learning ----------------------------------------------------------------------------


def _corridor_env(num_robots: int = 1, max_cycles: int = 60):
    # World 1000 of the corridor config: start mid-corridor, the goal 8.1 m to its right.
    return maze_v0.parallel_env(
        num_robots=num_robots,
        camera=False,
        world_config=CORRIDOR,
        goal_radius_steps=1.0,
        max_cycles=max_cycles,
        shaping_coef=1.0,
        world_seeds=[1000],
    )


@pytest.mark.slow  # PPO training
def test_tiny_ppo_learns_the_corridor():
    """Identity-task check: one straight corridor, the goal 15 steps away at one end.
    A random policy (legal moves) never gets there in 60 steps; a few thousand steps
    of MaskablePPO must learn to walk there."""
    import torch

    torch.set_num_threads(1)
    fns = [functools.partial(_corridor_env, 1), functools.partial(_corridor_env, 2)]
    venv = MultiRobotVecEnv(fns, NO_PANO)
    settings = PolicySettings(features_dim=64, net_arch=(64,))
    model = MaskablePPO(
        "MultiInputPolicy",
        venv,
        n_steps=128,
        batch_size=128,
        n_epochs=4,
        learning_rate=1e-3,
        policy_kwargs=settings.policy_kwargs(),
        seed=0,
        device="cpu",
    )
    model.learn(3072)
    trained = evaluate_corridor(lambda b, m: masked_greedy(model.policy, b, m), episodes=1)
    rng = np.random.default_rng(0)
    random = evaluate_corridor(lambda b, m: random_actions(m, rng), episodes=10)
    assert random["success"] <= 0.2, random
    assert trained["success"] == 1.0, trained
    assert trained["steps"] <= 0.5 * random["steps"], (trained, random)


def evaluate_corridor(choose, episodes):
    env = _corridor_env(1, max_cycles=60)
    view = RobotView.from_env(env, NO_PANO)
    successes, steps = 0, 0
    for _ in range(episodes):
        obs, _ = env.reset(seed=0)
        while env.agents:
            batch = {k: v[None] for k, v in view.process(obs)["robot_0"].items()}
            mask = obs["robot_0"]["action_mask"].astype(bool)[None]
            obs, _, _, _, infos = env.step({"robot_0": int(choose(batch, mask)[0])})
        successes += infos["robot_0"]["success"]
        steps += infos["robot_0"]["steps"]
    return {"success": successes / episodes, "steps": steps / episodes}


def test_train_command_is_reproducible_and_writes_its_files(tmp_path):
    def run(out):
        args = TrainArgs(
            world="maze",
            small=True,
            total_timesteps=96,
            n_steps=32,
            batch_size=32,
            n_epochs=1,
            robots=(1, 2),
            workers=0,
            panorama=False,
            crop_cells=32,
            eval_seeds="1500",
            max_cycles=20,
            eval_max_cycles=20,
            out=out,
            progress=False,
        )
        return train(args)

    a, b = run(tmp_path / "a"), run(tmp_path / "b")
    assert a["timesteps"] == b["timesteps"] == 96
    pa, pb = load_policy(tmp_path / "a" / "policy.pt"), load_policy(tmp_path / "b" / "policy.pt")
    assert pa.sha256 == pb.sha256
    for name in ("model.zip", "progress.csv", "curves.png", "eval.json", "args.json"):
        assert (tmp_path / "a" / name).exists()
    assert set(a["eval"]["by_robots"]) == {"1", "2"}


def test_train_args_refuse_test_seeds_and_bad_values():
    with pytest.raises(ValueError, match="test maps"):
        TrainArgs(seeds="1990-2005")
    with pytest.raises(ValueError, match="test maps"):
        TrainArgs(eval_seeds="2050")
    with pytest.raises(ValueError, match="algo"):
        TrainArgs(algo="dqn")
    with pytest.raises(ValueError, match="robots"):
        TrainArgs(robots=(0,))
    with pytest.raises(SystemExit):
        parse_args(["--seeds", "2000-2010"])
    args = parse_args(["--world", "office", "--robots", "2", "3", "--no-panorama"])
    assert args.world == "office" and args.robots == (2, 3) and args.panorama is False


def test_evaluate_records(tmp_path):
    view = RobotView(NO_PANO, 0.3, 17, None)
    policy = build_policy(
        view.observation_space, 17, PolicySettings(features_dim=16, net_arch=(8,))
    )
    records = evaluate(policy, NO_PANO, "maze", [1500, 1501], [1, 2], max_cycles=15, small=True)
    assert [(r["robots"], r["seed"]) for r in records] == [
        (1, 1500),
        (1, 1501),
        (2, 1500),
        (2, 1501),
    ]
    for r in records:
        assert r["success"] == (r["cost_m"] is not None)
        if not r["success"]:
            assert r["elapsed_m"] == pytest.approx(r["steps"] * 1.8 * 0.3)
