"""The goal-field benchmark's parts: its stand-in searches afresh, its planners hold a field."""

from __future__ import annotations

import numpy as np
import pytest

from agents.protocol import TaskInfo
from agents.registry import make_agent
from benchmarks import bench_goal_field
from mrlsp_env import subgoals
from tests.test_agents import small_env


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
