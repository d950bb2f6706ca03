"""The property oracle: learned planners fed subgoal properties from the true map."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from agents import make_agent
from agents.frontier_agent import AssignmentProblem
from agents.learning import labels
from agents.lsp import SubgoalProps
from agents.navigation import team_view
from agents.property_oracle import PropertyOracleAgent, TrueMapProperties, parse_oracle
from agents.protocol import TaskInfo
from mrlsp_env import office_v0, subgoals
from mrlsp_env.maps.office import OfficeConfig
from tests.test_learning import _hallway_world
from tests.test_lsa_lsp import ConstantEstimator

SQRT2 = math.sqrt(2.0)


def _hallway_problem() -> tuple[np.ndarray, AssignmentProblem, int, int]:
    """The dead-end room and the hallway of ``tests.test_learning._hallway_world``."""
    true, known = _hallway_world()
    robot, goal = (4, 1), (4, 18)
    frontiers = subgoals.extract_frontiers(known)
    dist = subgoals.subgoal_distances(known, [robot], frontiers, goal)
    view = SimpleNamespace(known=known, cells=np.array([robot]), goal_cell=goal)
    problem = AssignmentProblem(
        view=view,  # type: ignore[arg-type]
        observations={},
        frontiers=frontiers,
        to_frontier=np.asarray(dist.robot_to_frontier),
        to_goal=np.asarray(dist.frontier_to_goal),
    )
    door = next(k for k, f in enumerate(frontiers) if f.point == (3, 7))
    hall = next(k for k, f in enumerate(frontiers) if f.point == (4, 11))
    return true, problem, door, hall


def test_true_map_properties_replace_only_what_was_asked():
    true, problem, door, hall = _hallway_problem()
    net = SubgoalProps(np.array([0.6, 0.6]), np.array([9.0, 9.0]), np.array([30.0, 30.0]))
    # P_S only: the dead-end room 0, the hallway to the goal 1; the costs stay the network's.
    got = TrueMapProperties(true, parse_oracle("P_S"))(problem, net)
    assert got.prob_feasible[door] == 0 and got.prob_feasible[hall] == 1
    np.testing.assert_array_equal(got.success_cost, net.success_cost)
    np.testing.assert_array_equal(got.exploration_cost, net.exploration_cost)
    # All: R_E of the room is worked out by hand in tests.test_learning (2 * 2 sqrt2), R_S
    # of the hallway is 2 sqrt2 - 2 (the pillar); the room's R_S and the hallway's R_E,
    # which no ordering weighs once P_S is 0 or 1, stay the network's.
    got = TrueMapProperties(true, parse_oracle("all"))(problem, net)
    assert got.exploration_cost[door] == pytest.approx(4 * SQRT2, abs=1e-5)
    assert got.success_cost[hall] == pytest.approx(2 * SQRT2 - 2, abs=1e-5)
    assert got.success_cost[door] == 9.0 and got.exploration_cost[hall] == 30.0
    # The input is not changed in place.
    assert net.prob_feasible.tolist() == [0.6, 0.6]
    # Halfway to the truth: the mean of label and estimate where replaced.
    half = TrueMapProperties(true, parse_oracle("all"), weight=0.5)(problem, net)
    assert half.prob_feasible[door] == pytest.approx(0.3)
    assert half.prob_feasible[hall] == pytest.approx(0.8)
    assert half.exploration_cost[door] == pytest.approx((4 * SQRT2 + 30) / 2, abs=1e-5)
    assert half.success_cost[hall] == pytest.approx((2 * SQRT2 - 2 + 9) / 2, abs=1e-5)
    assert half.success_cost[door] == 9.0


def test_oracle_names_and_errors():
    assert parse_oracle("all") == {"P_S", "R_S", "R_E"}
    assert parse_oracle("P_S+R_E") == {"P_S", "R_E"}
    for bad in ("", "P", "P_S+", "p_s", 3):
        with pytest.raises(ValueError, match="oracle"):
            parse_oracle(bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="planner must be one of"):
        PropertyOracleAgent("optimistic")
    for weight in (0, 1.5, float("nan")):
        with pytest.raises(ValueError, match="oracle_weight"):
            PropertyOracleAgent("lsa_lsp", oracle_weight=weight)
    agent = make_agent("mrlsp_oracle", oracle="P_S", samples=100)
    assert agent.uses_true_world and agent.name == "mrlsp_oracle" and agent.samples == 100
    env = office_v0.parallel_env(num_robots=1, camera=True, world_config=OfficeConfig.small())
    env.reset(seed=1000)
    with pytest.raises(ValueError, match="needs the true world"):
        agent.reset(TaskInfo.from_env(env))


@pytest.mark.parametrize("seed", [1000, 1003])
def test_with_true_p_s_the_robot_only_heads_for_frontiers_that_lead_to_the_goal(seed):
    # P_S from the true map and P_S = 1, R_S = 0 from the "network": every frontier the
    # labels call a dead end has P_S = 0 and is dropped, so at every step the robot's
    # frontier is one the labels call feasible, and it reaches the goal.
    env = office_v0.parallel_env(
        num_robots=1, camera=True, world_config=OfficeConfig.small(), max_cycles=400
    )
    observations, _ = env.reset(seed=seed)
    task = TaskInfo.from_env(env)
    agent = PropertyOracleAgent("lsa_lsp", "P_S", estimator=ConstantEstimator())
    agent.reset(task, world=env.world, seed=seed)
    checked = 0
    infos: dict = {}
    while env.agents:
        actions = agent.act(observations)
        target = agent.last_assignment[task.agents[0]]
        view = team_view(observations, task)
        frontiers = list(agent._planner.previous_frontiers)  # the planner's, this step
        if target is not None:
            mine = [f for f in frontiers if int(f.id) == target]
            if mine:  # the tracker's frontier of this step
                dist = subgoals.subgoal_distances(view.known, view.cells, frontiers, view.goal_cell)
                got = labels.subgoal_labels(
                    env.world.occupancy, view.known, frontiers, view.cells[0], view.goal_cell,
                    dist.frontier_to_goal,
                )  # fmt: skip
                assert got.prob_feasible[frontiers.index(mine[0])] == 1
                checked += 1
        observations, _, _, _, infos = env.step(actions)
    assert infos[task.agents[0]]["success"]
    assert checked >= 5  # steps with a frontier target (the goal is seen late)


def test_diagnostics_are_built_and_swept_by_name_but_not_played_by_the_leaderboard():
    from agents.registry import DIAGNOSTICS, PLANNERS
    from benchmarks import run as bench
    from benchmarks.sweep import variants

    assert {"lsa_lsp_oracle", "mrlsp_oracle"} <= set(DIAGNOSTICS)
    assert not set(DIAGNOSTICS) & set(PLANNERS)
    specs = bench.episode_specs(bench.Settings(seeds="2000"), bench.registered_planners())
    assert specs and not any(s.planner in DIAGNOSTICS for s in specs)
    swept = variants("lsa_lsp_oracle", {"oracle_weight": (0.5, 1.0)}, {**PLANNERS, **DIAGNOSTICS})
    assert len(swept) == 2
    with pytest.raises(ValueError, match="diagnostics: .*lsa_lsp_oracle"):
        make_agent("lsa_lsp_oracel")
