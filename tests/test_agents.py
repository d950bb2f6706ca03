"""Planner agents: protocol, registry, navigation layer, oracle slack, assignments, success."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from agents import (
    PLANNERS,
    Agent,
    KnownMapAgent,
    Navigator,
    NearestFrontierAgent,
    OptimisticAgent,
    Target,
    TaskInfo,
    make_agent,
    register_planner,
)
from agents.assignment import assign_distinct
from agents.known_map import COST_SLACK_CELLS, COST_SLACK_HIGH, COST_SLACK_LOW
from agents.navigation import INFLATION_RADIUS_CELLS
from agents.nearest_frontier import claim_nearest
from mrlsp_env import grid, maze_v0, office_v0, sensing
from mrlsp_env.maps import maze, office

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"office": office.OfficeConfig.small(), "maze": maze.MazeConfig.small()}
MODULES = {"office": office_v0, "maze": maze_v0}
# The tiny maze's goal sits a few cells from the start: a 1-step goal radius makes the
# planners actually travel.
EXTRA = {"office": {}, "maze": {"goal_radius_steps": 1.0}}
TRAINING_SEEDS = range(1000, 1011)
FRONTIER_PLANNERS = ("optimistic", "nearest_frontier")


def small_env(kind: str, num_robots: int, **kwargs):
    return MODULES[kind].parallel_env(
        world_config=SMALL[kind], camera=False, num_robots=num_robots, **EXTRA[kind], **kwargs
    )


def play(env, agent, seed: int, on_step=None):
    """Play one episode; return (last info of robot_0, actions taken)."""
    observations, infos = env.reset(seed=seed)
    world = env.world if agent.uses_true_world else None
    agent.reset(TaskInfo.from_env(env), world=world, seed=seed)
    history = []
    while env.agents:
        actions = agent.act(observations)
        assert set(actions) == set(observations)
        for agent_name, action in actions.items():
            assert observations[agent_name]["action_mask"][action] == 1
        history.append(actions)
        if on_step is not None:
            on_step(agent, observations, actions)
        observations, _, _, _, infos = env.step(actions)
    return next(iter(infos.values())), history


# ---- protocol and registry -----------------------------------------------------------


def test_task_info_from_env():
    env = small_env("office", 3)
    task = TaskInfo.from_env(env)
    assert task.agents == ("robot_0", "robot_1", "robot_2")
    assert task.num_robots == 3 and task.num_headings == 16 and task.stay_action == 16
    assert task.step_cells == 1.8 and task.resolution_m == SMALL["office"].resolution_m
    assert task.map_shape == (SMALL["office"].rows, SMALL["office"].cols)
    assert task.goal_radius_cells == pytest.approx(1.8 * 3)
    with pytest.raises(ValueError, match="num_robots"):
        TaskInfo(("robot_0",), 16, 1.8, 0.5, (4, 4), 2, 5.4)


def test_registry_builds_every_planner_and_they_follow_the_protocol():
    assert {"known_map", "optimistic", "nearest_frontier"} <= set(PLANNERS)
    for name in ("known_map", "optimistic", "nearest_frontier"):
        agent = make_agent(name)
        assert isinstance(agent, Agent)
        assert agent.name == name
        assert agent.uses_true_world == (name == "known_map")
    assert isinstance(make_agent("optimistic", inflation_radius_cells=0.0), OptimisticAgent)


def test_registry_errors_name_the_planner_and_the_choices():
    with pytest.raises(ValueError, match=r"unknown planner 'mr_lsp_v9'.*known_map.*optimistic"):
        make_agent("mr_lsp_v9")
    with pytest.raises(ValueError, match="already registered"):
        register_planner("optimistic", OptimisticAgent)
    with pytest.raises(TypeError, match="callable"):
        register_planner("broken", 3)
    with pytest.raises(ValueError, match="non-empty"):
        register_planner("", OptimisticAgent)


def test_register_planner_adds_a_factory(monkeypatch):
    monkeypatch.setattr("agents.registry.PLANNERS", dict(PLANNERS))
    from agents import registry

    register_planner("nearest_again", NearestFrontierAgent)
    assert isinstance(registry.make_agent("nearest_again"), NearestFrontierAgent)
    register_planner("nearest_again", OptimisticAgent, replace=True)
    assert isinstance(registry.make_agent("nearest_again"), OptimisticAgent)
    assert "nearest_again" not in PLANNERS  # the real registry is untouched


def test_reset_rules_about_the_true_world():
    env = small_env("office", 1)
    env.reset(seed=1000)
    task = TaskInfo.from_env(env)
    with pytest.raises(ValueError, match="true world"):
        KnownMapAgent().reset(task)
    for name in FRONTIER_PLANNERS:
        with pytest.raises(ValueError, match="only observations"):
            make_agent(name).reset(task, world=env.world)
        with pytest.raises(RuntimeError, match="reset"):
            make_agent(name).act({})


# ---- navigation layer ------------------------------------------------------------------


def room_task(shape, num_robots=1) -> TaskInfo:
    agents = tuple(f"robot_{i}" for i in range(num_robots))
    return TaskInfo(agents, 16, 1.8, 0.5, shape, num_robots, 5.4)


def test_navigator_descends_strictly_and_stops_at_the_target():
    known = np.ones((12, 20), dtype=np.int8)
    known[1:-1, 1:-1] = 0
    known[1:8, 9] = 1  # a wall stub to go around
    task = room_task(known.shape)
    nav = Navigator(task)
    target = Target(np.array([[2, 16]], dtype=np.int64))
    inflated, raw = nav.fields(known, target)
    assert inflated[2, 16] == 0 and math.isinf(inflated[1, 1]) and raw[1, 1] < math.inf
    position = np.array([2.0, 3.0])
    scores = [nav.point_costs(inflated, position[None])[0]]
    for _ in range(60):
        mask = sensing.action_masks(known, position[None])[0]
        action = nav.action(known, position, mask, target)
        if action == task.stay_action:
            break
        position, _ = sensing.move(known, position[None], [action])
        position = position[0]
        scores.append(nav.point_costs(inflated, position[None])[0])
    else:
        pytest.fail("the robot never settled at its target")
    assert np.all(np.diff(scores) < 0), "every move must reduce the cost-to-go"
    assert np.hypot(*(position - (2, 16))) < 1.8
    # Fields are cached per map and target.
    assert nav.fields(known, target)[0] is inflated


def test_navigator_falls_back_to_the_raw_map_inside_the_inflation():
    known = np.ones((3, 12), dtype=np.int8)
    known[1, 1:-1] = 0  # a one-cell corridor: all of it lies inside the inflation
    task = room_task(known.shape)
    nav = Navigator(task)
    target = Target(np.array([[1, 10]], dtype=np.int64))
    position = np.array([1.0, 1.0])
    mask = sensing.action_masks(known, position[None])[0]
    assert nav.action(known, position, mask, target) == 0  # east, along the corridor


def _corner_room():
    """The traced office-2087 corner (hand-built): a room whose top-right corner cell is
    diagonal, between two walls, to an unknown cell of the hallway's frontier; the room's
    door into the hallway is four rows down."""
    known = np.full((16, 22), -1, dtype=np.int8)
    known[7:, :] = 1
    known[8:15, 1:11] = 0  # the room
    known[8:15, 12:18] = 0  # the hallway, unknown above row 7
    known[7, 11:18] = -1
    known[12:14, 11] = 0  # the door
    return known


def test_a_frontier_cell_behind_a_wall_corner_goes_dead_and_the_robot_drives_around():
    from agents.frontier_agent import FrontierPlanner

    known = _corner_room()
    task = room_task(known.shape)
    chosen = []

    def rule(problem):
        chosen.append([int(f.id) for f in problem.frontiers])
        return np.array([0 if problem.frontiers else -1])

    planner = FrontierPlanner(task, rule, INFLATION_RADIUS_CELLS)
    position = np.array([8.0, 10.0])  # the room's top-right corner cell

    def observe(position):
        mask = sensing.action_masks(known, position[None])[0]
        pose = np.array([position[1] * 0.5, position[0] * 0.5, 0.0])
        goal = np.array([14 * 0.5, 2 * 0.5])  # (row 2, col 14): unknown, above the hallway
        return {"robot_0": {"pose": pose, "map": known, "goal": goal, "action_mask": mask}}

    # The 8-connected field reaches (7, 11) diagonally, so the robot is "there" and stays.
    corner = Target(np.array([[7, 11]], dtype=np.int64))
    nav = Navigator(task)
    mask = observe(position)["robot_0"]["action_mask"]
    assert nav.action(known, position, mask, corner) == task.stay_action
    action = planner.act(observe(position))["robot_0"]
    assert (7, 11) in planner.dead and (7, 12) not in planner.dead
    assert planner.blocked == set(), "one unrevealable cell must not block the hallway frontier"
    assert action != task.stay_action
    assert len(chosen) == 2 and chosen[0] == chosen[1]  # assigned again, the same frontier
    # Driven on this map, the robot leaves through the door and reaches the live cells.
    for _ in range(40):
        if action == task.stay_action:
            break
        position = sensing.move(known, position[None], [action])[0][0]
        action = planner.act(observe(position))["robot_0"]
    assert position[1] > 11.5 and position[0] < 9.5, position  # in the hallway, at its top


# ---- the known-map oracle ----------------------------------------------------------------


@pytest.mark.parametrize("kind", ["office", "maze"])
def test_known_map_cost_matches_the_true_shortest_path(kind):
    for seed in TRAINING_SEEDS:
        costs = []
        for num_robots in (1, 2, 3):
            env = small_env(kind, num_robots)
            info, _ = play(env, KnownMapAgent(), seed)
            world = env.world
            assert info["success"], (kind, seed, num_robots)
            d = grid.distance_field(world.occupancy == 0, [world.start_cell])[world.goal_cell]
            cost = info["cost_m"] / world.resolution_m
            radius = env.cfg.goal_radius_steps * env.cfg.step_cells
            assert COST_SLACK_LOW * d - radius - COST_SLACK_CELLS <= cost, (kind, seed)
            assert cost <= COST_SLACK_HIGH * d + COST_SLACK_CELLS, (kind, seed)
            costs.append(cost)
        assert costs[0] == costs[1] == costs[2], "the oracle's cost must not depend on n"


# ---- assignments -----------------------------------------------------------------------


def test_assign_distinct_and_claim_nearest_by_hand():
    same = np.array([[3.0, 1.0, 2.0]] * 3)
    assert sorted(assign_distinct(same).tolist()) == [0, 1, 2]
    assert sorted(claim_nearest(same).tolist()) == [0, 1, 2]
    assert claim_nearest(same).tolist() == [1, 2, 0]
    few = np.array([[1.0, 5.0], [2.0, 1.0], [1.5, 9.0], [4.0, 4.0]])
    columns = assign_distinct(few)
    assert set(columns.tolist()) == {0, 1} and (columns >= 0).all()
    assert sorted(columns[:2].tolist() + columns[2:].tolist()).count(0) >= 1
    blocked = np.array([[np.inf, np.inf], [1.0, np.inf]])
    assert assign_distinct(blocked).tolist() == [-1, 0]
    assert claim_nearest(blocked).tolist() == [-1, 0]
    assert assign_distinct(np.zeros((2, 0))).tolist() == [-1, -1]


def corridor_map(gaps_cols=(6, 14, 22), open_ends=True) -> np.ndarray:
    """A free corridor (rows 9-11) in unknown space; walls above and below with gaps."""
    known = np.full((20, 30), -1, dtype=np.int8)
    known[8:13, 1:29] = 1
    known[9:12, 2:28] = 0
    for c in gaps_cols:
        known[8, c] = known[12, c] = -1
    if open_ends:
        known[9:12, 1] = known[9:12, 28] = -1
    return known


def hand_observations(known, cells, goal_cell, res=0.5):
    positions = np.array(cells, dtype=np.float64)
    masks = sensing.action_masks(known, positions)
    robots = (positions[:, ::-1] * res).astype(np.float32)
    goal = np.array([goal_cell[1] * res, goal_cell[0] * res], dtype=np.float32)
    return {
        f"robot_{i}": {
            "action_mask": masks[i],
            "goal": goal,
            "map": known,
            "pose": np.array([*robots[i], 0.0], dtype=np.float32),
            "robots": robots,
        }
        for i in range(len(cells))
    }


@pytest.mark.parametrize("name", FRONTIER_PLANNERS)
def test_frontier_planners_spread_over_hand_built_frontiers(name):
    known = corridor_map()
    cells = [(10, 14), (10, 14), (10, 15)]
    # The gaps are one cell wide: DESIGN.md's plain frontiers (the default frontiers
    # drop them, test_inflated_frontiers_ignore_one_cell_laser_gaps_in_walls).
    agent = make_agent(name, inflated_frontiers=False)
    agent.reset(room_task(known.shape, 3))
    actions = agent.act(hand_observations(known, cells, goal_cell=(2, 15)))
    assert len(agent.last_candidates) == 8
    chosen = list(agent.last_assignment.values())
    assert None not in chosen and len(set(chosen)) == 3
    assert all(0 <= a <= 16 for a in actions.values())
    # One frontier for three robots: all share it.
    one = corridor_map(gaps_cols=(), open_ends=False)
    one[12, 14] = -1
    agent.reset(room_task(known.shape, 3))
    agent.act(hand_observations(one, cells, goal_cell=(18, 15)))
    assert len(set(agent.last_assignment.values())) == 1
    assert None not in agent.last_assignment.values()


@pytest.mark.parametrize("name", ["optimistic", "nearest_frontier"])
def test_inflated_frontiers_ignore_one_cell_laser_gaps_in_walls(name):
    # A one-cell gap in each wall beside the robot, the goal below: the plain frontiers
    # send the robot into a gap (the nearest frontiers; optimistic: the one towards the
    # goal); the reference's frontiers have only the corridor's ends, grouped or not.
    known = corridor_map(gaps_cols=(14,), open_ends=True)
    observations = hand_observations(known, [(10, 14)], goal_cell=(18, 14))
    plain = make_agent(name, inflated_frontiers=False)
    plain.reset(room_task(known.shape))
    plain.act(observations)
    gaps = {f.id: f for f in plain._planner.previous_frontiers}
    assert len(plain.last_candidates) == 4
    assert gaps[plain.last_assignment["robot_0"]].cells.tolist() in ([[12, 14]], [[8, 14]])
    inflated = make_agent(name, inflated_frontiers=True)
    inflated.reset(room_task(known.shape))
    inflated.act(observations)
    ends = {f.id: f.cells.tolist() for f in inflated._planner.previous_frontiers}
    assert sorted(ends.values()) == [[[10, 1]], [[10, 28]]]
    assert inflated.last_assignment["robot_0"] in ends
    ungrouped = make_agent(name, inflated_frontiers=True, frontier_grouping=False)
    ungrouped.reset(room_task(known.shape))
    ungrouped.act(observations)
    cells = sorted(f.cells.tolist() for f in ungrouped._planner.previous_frontiers)
    assert cells == [[[10, 1]], [[10, 28]]]
    with pytest.raises(TypeError, match="inflated_frontiers"):
        make_agent(name, inflated_frontiers=1)
    with pytest.raises(TypeError, match="frontier_grouping"):
        make_agent(name, frontier_grouping="no")


@pytest.mark.parametrize("kind", ["office", "maze"])
def test_optimistic_never_shares_a_frontier_when_there_are_enough(kind):
    checked = []

    def check(agent, observations, actions):
        chosen = list(agent.last_assignment.values())
        if agent.last_candidates and len(agent.last_candidates) >= len(chosen):
            assert None not in chosen
            assert len(set(chosen)) == len(chosen), chosen
            checked.append(chosen)

    for seed in range(1000, 1004):
        info, _ = play(small_env(kind, 3), OptimisticAgent(), seed, on_step=check)
        assert info["success"]
    assert checked, "no step had as many frontiers as robots"


# ---- every planner reaches the goal; determinism -------------------------------------------


@pytest.mark.parametrize("name", ["known_map", *FRONTIER_PLANNERS])
@pytest.mark.parametrize("kind", ["office", "maze"])
def test_every_planner_reaches_the_goal_on_small_worlds(name, kind):
    for num_robots in (1, 2, 3):
        for seed in TRAINING_SEEDS:
            info, _ = play(small_env(kind, num_robots, max_cycles=400), make_agent(name), seed)
            assert info["success"], (name, kind, num_robots, seed)


@pytest.mark.parametrize("name", FRONTIER_PLANNERS)
def test_same_seed_same_actions(name):
    first = play(small_env("office", 3), make_agent(name), 1003)[1]
    again = play(small_env("office", 3), make_agent(name), 1003)[1]
    assert first == again


def test_run_planner_example(tmp_path):
    out = tmp_path / "episode.gif"
    result = subprocess.run(
        [
            sys.executable,
            str(ROOT / "examples" / "run_planner.py"),
            "--planner",
            "optimistic",
            "--world",
            "maze",
            "--robots",
            "2",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert "cost" in result.stdout and "steps" in result.stdout
    assert out.stat().st_size > 0


def test_task_info_comes_from_the_env_public_task_spec():
    env = office_v0.parallel_env(
        world_config=office.OfficeConfig.small(), camera=False, num_robots=2, step_cells=1.5
    )
    spec = env.task_spec
    task = TaskInfo.from_env(env)
    assert spec["camera"] is False and spec["world_kind"] == "office"
    assert task.agents == spec["agents"] == ("robot_0", "robot_1")
    assert task.step_cells == 1.5 and task.goal_radius_cells == 3.0 * 1.5
    assert task.map_shape == env.observation_space("robot_0")["map"].shape
    assert task.resolution_m == office.OfficeConfig.small().resolution_m
    # Every registered planner offers the whole protocol, the runner's reads included.
    for name in PLANNERS:
        agent = make_agent(name)
        assert isinstance(agent, Agent)
        assert isinstance(agent.needs_camera, bool) and isinstance(agent.stats, dict)
