"""The kept goal field (``subgoals.GoalField``) and its benchmark's parts."""

from __future__ import annotations

import numpy as np
import pytest

from agents.protocol import TaskInfo
from agents.registry import make_agent
from benchmarks import bench_goal_field
from mrlsp_env import subgoals
from mrlsp_env.sensing import Laser
from tests.test_agents import small_env
from tests.test_subgoals import revealed_office


def test_the_stand_in_gives_the_kept_fields_distances_and_every_case_holds_a_field():
    known = np.full((5, 9), -1, dtype=np.int8)
    known[2, 1:8] = 0  # a corridor with unknown space above and below
    frontiers = subgoals.extract_frontiers(known)
    kept = subgoals.GoalField().frontier_to_goal(known, frontiers, (2, 7))
    fresh = bench_goal_field.OneOffField().frontier_to_goal(known, frontiers, (2, 7))
    assert kept.tobytes() == fresh.tobytes() and np.isfinite(kept).all()
    env = small_env("office", 1)
    env.reset(seed=1000)
    for _, planner, _ in bench_goal_field.CASES:
        agent = make_agent(planner)
        agent.reset(TaskInfo.from_env(env), seed=1000)
        inner = bench_goal_field._frontier_agent(agent)
        assert isinstance(inner._goal_field, subgoals.GoalField)
    with pytest.raises(TypeError, match="holds no goal field"):
        bench_goal_field._frontier_agent(object())


def test_the_test_maps_are_refused(capsys):
    with pytest.raises(SystemExit):
        bench_goal_field.main(["--seeds", "2000-2002"])
    assert "test maps" in capsys.readouterr().err


def test_goal_field_kept_over_an_exploration_equals_the_one_off_search():
    # An office revealed scan by scan (as a team reveals it): every step the kept field
    # gives subgoal_distances' frontier_to_goal bit for bit, forgetting only part.
    world, known = revealed_office(1007)
    laser = Laser(num_beams=256, range_cells=10.0)
    rng = np.random.default_rng(3)
    field = subgoals.GoalField()
    assert field.last_update is None and field.last_forgotten == 0
    goal = world.goal_cell
    updates = []
    for step in range(12):
        frontiers = subgoals.extract_frontiers(known)
        once = subgoals.subgoal_distances(known, [], frontiers, goal, robots_to_goal=False)
        kept = field.frontier_to_goal(known, frontiers, goal)
        assert kept.dtype == np.float64 and kept.shape == (len(frontiers),)
        assert kept.tobytes() == once.frontier_to_goal.tobytes(), step
        updates.append(field.last_update)
        if field.last_update == "partial":
            assert 0 < field.last_forgotten < known.size
        free = np.argwhere(known == 0)
        known = laser.scan(world.occupancy, known, [tuple(free[rng.integers(len(free))])])
    # (A scan from inside known space may reveal nothing: "unchanged".)
    assert updates[0] == "full" and "full" not in updates[1:], updates
    assert updates.count("partial") >= 6, updates
    # The same map again changes nothing; a new goal searches everything.
    field.frontier_to_goal(known, frontiers, goal)
    field.frontier_to_goal(known, frontiers, goal)
    assert field.last_update == "unchanged"
    other = tuple(int(v) for v in np.argwhere(known == -1)[0])
    field.frontier_to_goal(known, frontiers, other)
    assert field.last_update == "full"
    # Bad input is refused with the one-off function's errors, and the field is kept.
    with pytest.raises(IndexError, match="goal_cell"):
        field.frontier_to_goal(known, frontiers, (known.shape[0], 0))
    with pytest.raises(TypeError, match="frontiers\\[0\\] must be a Frontier"):
        field.frontier_to_goal(known, ["nope"], goal)
    with pytest.raises(ValueError):
        field.frontier_to_goal(known.astype(np.int8) * 3, frontiers, goal)
    field.frontier_to_goal(known, frontiers, other)
    assert field.last_update == "unchanged"
