"""Behaviour of the navigation environments: dynamics, mapping, cost, rewards, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

import mrlsp_env
from mrlsp_env import grid, maze_v0, office_v0, sensing
from mrlsp_env.envs.config import NavConfig
from mrlsp_env.envs.model import Simulator
from mrlsp_env.maps import maze, office
from mrlsp_env.maps.world import FREE, OCCUPIED, Pose, Semantic, World

SMALL = {"office": office.OfficeConfig.small(), "maze": maze.MazeConfig.small()}
MODULES = {"office": office_v0, "maze": maze_v0}


def small_env(kind: str = "maze", **kwargs):
    kwargs.setdefault("camera", False)
    return MODULES[kind].parallel_env(world_config=SMALL[kind], **kwargs)


def corridor_world() -> World:
    """A 7 x 12 room: free inside a one-cell wall, and a wall stub at column 8."""
    semantic = np.full((7, 12), Semantic.HALLWAY_WALL, dtype=np.uint8)
    semantic[1:-1, 1:-1] = Semantic.HALLWAY
    semantic[1:4, 8] = Semantic.HALLWAY_WALL
    occupancy = np.where(semantic == Semantic.HALLWAY, FREE, OCCUPIED)
    res = 0.5
    return World(
        kind="hand",
        seed=0,
        occupancy=occupancy,
        semantic=semantic,
        resolution_m=res,
        start=Pose.from_cell(2, 4, res),
        goal=Pose.from_cell(2, 10, res),
        generator_start=Pose.from_cell(2, 4, res),
        params=None,
    )


def greedy_actions(env, dist_to_goal: np.ndarray) -> dict[str, int]:
    """Oracle policy: each robot takes the move that most reduces its true distance to go."""
    cfg = env.cfg
    actions = {}
    for agent in env.agents:
        i = int(agent.split("_")[1])
        pos = env.sim_state.positions[i]
        best, best_d = cfg.stay_action, math.inf
        for a in range(cfg.num_headings):
            theta = 2 * math.pi * a / cfg.num_headings
            r, c = pos + cfg.step_cells * np.array([math.sin(theta), math.cos(theta)])
            rr, cc = int(math.floor(r + 0.5)), int(math.floor(c + 0.5))
            inside = 0 <= rr < dist_to_goal.shape[0] and 0 <= cc < dist_to_goal.shape[1]
            if (
                inside
                and sensing.segment_clear(env.world.occupancy, pos, (r, c))
                and dist_to_goal[rr, cc] < best_d
            ):
                best, best_d = a, dist_to_goal[rr, cc]
        actions[agent] = best
    return actions


# ---- the pure model on a hand-built world ------------------------------------------


def test_blocked_moves_do_not_move_and_cost_nothing():
    world = corridor_world()
    sim = Simulator(NavConfig(num_robots=2, camera=False), world.resolution_m)
    state = sim.initial_state(world)
    # East (action 0) from (2, 4) reaches column 5.8: free. Two steps east hit the stub.
    state = sim.step(world, state, np.array([0, 16]))
    np.testing.assert_allclose(state.positions, [[2, 5.8], [2, 4]])
    np.testing.assert_allclose(state.travelled_cells, [1.8, 0.0])
    blocked = sim.step(world, state, np.array([0, 4]))  # robot 0 into the stub; robot 1 south
    np.testing.assert_allclose(blocked.positions[0], [2, 5.8])
    assert blocked.travelled_cells[0] == pytest.approx(1.8)
    np.testing.assert_allclose(blocked.positions[1], [3.8, 4.0])
    assert blocked.travelled_cells[1] == pytest.approx(1.8)


def test_team_map_is_the_union_of_what_each_robot_saw():
    world = office.generate(1000, SMALL["office"])
    cfg = NavConfig(num_robots=3, camera=False)
    sim = Simulator(cfg, world.resolution_m)
    state = sim.initial_state(world)
    rng = np.random.default_rng(0)
    seen = [state.cells.copy()]
    for _ in range(25):
        masks = sim.action_masks(state)
        actions = np.array([rng.choice(np.flatnonzero(m)) for m in masks])
        state = sim.step(world, state, actions)
        seen.append(state.cells.copy())
    union = np.full(world.shape, -1, dtype=np.int8)
    for cells in seen:
        for row, col in cells:
            union = np.maximum(union, sim.laser.observe(world.occupancy, (int(row), int(col))))
    np.testing.assert_array_equal(state.known, union)
    known = state.known != -1
    np.testing.assert_array_equal(state.known[known], world.occupancy[known])


# ---- the environment ---------------------------------------------------------------


@pytest.mark.parametrize("kind", ["office", "maze"])
@pytest.mark.parametrize("num_robots", [1, 3])
def test_cost_is_first_arrival_distance_and_rewards_sum_to_minus_cost(kind, num_robots):
    env = small_env(kind, num_robots=num_robots)
    env.reset(seed=1003)
    dist = grid.distance_field(env.world.occupancy == FREE, [env.world.goal_cell])
    total = 0.0
    while env.agents:
        _, rewards, terms, truncs, infos = env.step(greedy_actions(env, dist))
        total += rewards["robot_0"]
        assert len(set(rewards.values())) == 1  # one team reward
    info = infos["robot_0"]
    assert terms["robot_0"] and not truncs["robot_0"] and info["success"]
    first = [a for a, i in infos.items() if i["first_arrival"]]
    assert len(first) == 1
    assert info["cost_m"] == pytest.approx(infos[first[0]]["distance_m"])
    assert total == pytest.approx(-info["cost_m"])
    assert info["team_distance_m"] == pytest.approx(sum(i["distance_m"] for i in infos.values()))
    assert env.agents == []


def test_truncates_at_max_cycles_and_agents_never_return():
    env = small_env("office", num_robots=2, max_cycles=5)
    env.reset(seed=1)
    for _ in range(5):
        assert env.agents == ["robot_0", "robot_1"]
        _, rewards, terms, truncs, infos = env.step({a: 16 for a in env.agents})
        assert rewards["robot_0"] == pytest.approx(-1.8 * 0.5)
    assert all(truncs.values()) and not any(terms.values())
    assert infos["robot_0"]["cost_m"] == math.inf and not infos["robot_0"]["success"]
    assert env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_observations_follow_the_conventions():
    env = small_env("maze", num_robots=2, camera=True, camera_height_px=8, camera_width_px=32)
    obs, infos = env.reset(seed=5)
    world = env.world
    o = obs["robot_1"]
    assert list(o) == sorted(o)
    assert env.observation_space("robot_1").contains(o)
    row, col = env.sim_state.positions[1]
    np.testing.assert_allclose(o["pose"][:2], [col * world.resolution_m, row * world.resolution_m])
    np.testing.assert_allclose(o["goal"], [world.goal.x, world.goal.y])
    assert o["map"] is obs["robot_0"]["map"] and not o["map"].flags.writeable
    assert o["panorama"].shape == (8, 32, 3)
    assert o["action_mask"][16] == 1
    assert infos["robot_0"]["steps"] == 0 and infos["robot_0"]["world_seed"] == 5


def test_seeds_choose_worlds():
    env = small_env("maze")
    env.reset(seed=7)
    assert env.world == maze.generate(7, SMALL["maze"])
    env.reset(options={"world_seed": 9})
    assert env.world.seed == 9
    listed = small_env("maze", world_seeds=[1000, 1001])
    for seed in range(6):
        listed.reset(seed=seed)
        assert listed.world.seed in (1000, 1001)


def test_module_is_callable_and_registered():
    import gymnasium
    import pettingzoo

    env = mrlsp_env.office_v0(world_config=SMALL["office"], camera=False)
    assert isinstance(env, pettingzoo.ParallelEnv)
    aec = maze_v0.env(world_config=SMALL["maze"], camera=False)
    aec.reset(seed=1)
    assert aec.agent_selection == "robot_0"
    par = pettingzoo.make("parallel", "mrlsp/maze-v0", world_config=SMALL["maze"], camera=False)
    assert par.possible_agents == ["robot_0"]
    single = gymnasium.make("mrlsp/maze-single-v0", world_config=SMALL["maze"], camera=False)
    obs, _ = single.reset(seed=3)
    assert single.observation_space.contains(obs)


@pytest.mark.parametrize("kind", ["office", "maze"])
def test_single_robot_view_passes_gymnasium_check_env(kind):
    from gymnasium.utils.env_checker import check_env

    from mrlsp_env.wrappers import SingleRobotEnv

    env = SingleRobotEnv(kind, world_config=SMALL[kind], camera_height_px=8, camera_width_px=32)
    check_env(env, skip_render_check=False)
    obs, _ = env.reset(seed=4)
    np.testing.assert_array_equal(env.action_masks(), obs["action_mask"].astype(bool))
    with pytest.raises(ValueError, match="num_robots"):
        SingleRobotEnv(kind, num_robots=2)


def test_start_is_outside_the_goal_radius_on_small_worlds():
    for kind in ("office", "maze"):
        env = small_env(kind)
        for seed in range(40):
            _, infos = env.reset(seed=seed)
            assert not infos["robot_0"]["success"], (kind, seed)


# ---- bad input -----------------------------------------------------------------------


def test_bad_settings_name_the_setting():
    with pytest.raises(TypeError, match="num_robot"):
        office_v0.parallel_env(num_robot=2)
    with pytest.raises(ValueError, match="num_robots"):
        office_v0.parallel_env(num_robots=0)
    with pytest.raises(ValueError, match="num_robots"):
        office_v0.parallel_env(num_robots=9)
    with pytest.raises(TypeError, match="max_cycles"):
        office_v0.parallel_env(max_cycles=2.5)
    with pytest.raises(ValueError, match="laser_range_m"):
        office_v0.parallel_env(laser_range_m=float("nan"))
    with pytest.raises(TypeError, match="camera"):
        office_v0.parallel_env(camera="yes")
    with pytest.raises(ValueError, match="render_mode"):
        office_v0.parallel_env(render_mode="ansi")
    with pytest.raises(TypeError, match="world_config"):
        office_v0.parallel_env(world_config=SMALL["maze"])
    with pytest.raises(RuntimeError, match="display"):
        office_v0.parallel_env(render_mode="human")
    env = small_env()
    with pytest.raises(TypeError, match="seed"):
        env.reset(seed=1.5)


def test_bad_actions_are_rejected_and_nothing_changes():
    env = small_env("maze", num_robots=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"robot_0": 0, "robot_1": 0})
    env.reset(seed=2)
    before = env.sim_state
    bad = [
        ({"robot_0": 0}, ValueError, "robot_1"),
        ({"robot_0": 0, "robot_1": 0, "robot_7": 0}, ValueError, "robot_7"),
        ({"robot_0": 17, "robot_1": 0}, ValueError, r"robot_0.*\[0, 17\)"),
        ({"robot_0": -1, "robot_1": 0}, ValueError, "robot_0"),
        ({"robot_0": 1.0, "robot_1": 0}, TypeError, "robot_0.*integer"),
        ({"robot_0": "1", "robot_1": 0}, TypeError, "robot_0"),
        ({"robot_0": True, "robot_1": 0}, TypeError, "robot_0"),
        ([0, 0], TypeError, "dict"),
    ]
    for actions, error, match in bad:
        with pytest.raises(error, match=match):
            env.step(actions)
        assert env.sim_state is before and env.agents == ["robot_0", "robot_1"]
    env.step({"robot_0": np.int64(3), "robot_1": np.array(16)})
    assert env.sim_state.steps == 1
    with pytest.raises(ValueError, match="robot_5"):
        env.action_space("robot_5")


@pytest.mark.parametrize("kind", ["office", "maze"])
def test_every_info_value_is_numeric_from_reset_on(kind):
    # Spec-building wrappers (TorchRL's PettingZooWrapper) infer dtypes from the infos
    # at reset; None there breaks them.
    env = small_env(kind, num_robots=2, max_cycles=3)
    _, infos = env.reset(seed=3)
    seen = [infos]
    while env.agents:
        *_, infos = env.step({a: 16 for a in env.agents})
        seen.append(infos)
    for step in seen:
        for info in step.values():
            for key, value in info.items():
                assert isinstance(value, bool | int | float), (key, value)
    assert seen[0]["robot_0"]["cost_m"] == math.inf


@pytest.mark.parametrize("world", ["office", "maze"])
def test_state_is_the_documented_global_state(world):
    from agents.navigation import team_view
    from agents.protocol import TaskInfo
    from mrlsp_env.envs.navigation import STATE_CHANNELS

    env = mrlsp_env.make(world, small=True, num_robots=3, camera=False)
    with pytest.raises(RuntimeError, match="reset"):
        env.state()
    observations, _ = env.reset(seed=2003)
    task = TaskInfo.from_env(env)
    rng = np.random.default_rng(0)
    for step in range(12):
        state = env.state()
        assert state.dtype == np.int8 and env.state_space.contains(state)
        assert STATE_CHANNELS == ("known", "occupancy", "robots", "goal")
        view = team_view(observations, task)
        np.testing.assert_array_equal(state[0], observations["robot_0"]["map"])
        np.testing.assert_array_equal(state[1], env.world.occupancy)
        counts = np.zeros_like(state[2])
        for r, c in view.cells:
            counts[r, c] += 1
        np.testing.assert_array_equal(state[2], counts)
        if step == 0:  # the team starts together: one cell holds all three
            assert state[2].max() == 3
        assert state[3].sum() == 1 and state[3][view.goal_cell] == 1
        if not env.agents:
            break
        actions = {a: int(rng.integers(env.action_space(a).n)) for a in env.agents}
        observations, *_ = env.step(actions)


def test_render_without_a_render_mode_warns_and_returns_none():
    env = mrlsp_env.make("maze", small=True, camera=False)
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


def test_simulators_of_one_setting_share_their_laser_and_scan_alike():
    # One laser per (beams, range): building one precomputes its beams. A shared laser
    # must scan as a freshly built one does.
    a, b = Simulator(NavConfig(), 0.5), Simulator(NavConfig(), 0.5)
    assert a.laser is b.laser
    other = Simulator(NavConfig(laser_range_m=6.0), 0.5)
    assert other.laser is not a.laser and other.laser.range_cells == 12.0
    world = office.generate(3, office.OfficeConfig.small())
    fresh = sensing.Laser(a.laser.num_beams, a.laser.range_cells)
    free = np.argwhere(world.occupancy == FREE)[::37]
    for row, col in free:
        np.testing.assert_array_equal(
            a.laser.observe(world.occupancy, (row, col)), fresh.observe(world.occupancy, (row, col))
        )
