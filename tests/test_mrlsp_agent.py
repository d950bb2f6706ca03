"""MRLSPAgent: interleaved selection, distinct subgoals, determinism, one robot = LSP."""

from __future__ import annotations

import numpy as np
import pytest

from agents.lsa_lsp import LSALSPAgent
from agents.mrlsp import MRLSPAgent, interleave_top
from agents.mrlsp_search import plan
from agents.protocol import TaskInfo
from mrlsp_env import office_v0
from mrlsp_env.maps.office import OfficeConfig


class ConstantEstimator:
    """Every subgoal gets the same properties."""

    def __init__(self, prob=0.5, success=10.0, exploration=20.0):
        self.values = (prob, success, exploration)

    def estimate(self, images, positions):
        return tuple(np.full(len(images), v, dtype=np.float64) for v in self.values)


def _env(robots):
    return office_v0.parallel_env(
        num_robots=robots, camera=True, world_config=OfficeConfig.small(), max_cycles=200
    )


def test_interleave_top_by_rank_without_repeats():
    cost = np.array(
        [
            [5.0, 1.0, 3.0, np.inf],  # robot 0: 1, 2, 0
            [2.0, 4.0, 9.0, 1.0],  # robot 1: 3, 0, 1, 2
        ]
    )
    assert interleave_top(cost, 7).tolist() == [1, 3, 2, 0]
    assert interleave_top(cost, 2).tolist() == [1, 3]
    assert interleave_top(np.full((2, 3), np.inf), 7).tolist() == []


def _episode(robots, seed, samples=2000, steps=40):
    env = _env(robots)
    observations, _ = env.reset(seed=seed)
    agent = MRLSPAgent(estimator=ConstantEstimator(), samples=samples)
    agent.reset(TaskInfo.from_env(env), seed=seed)
    actions, assignments = [], []
    while env.agents and len(actions) < steps:
        a = agent.act(observations)
        actions.append(a)
        assignments.append((agent.last_assignment, len(agent._planner.last_candidates)))
        observations, *_ = env.step(a)
    return actions, assignments


def test_same_seed_same_decisions():
    assert _episode(2, 1004)[0] == _episode(2, 1004)[0]


@pytest.mark.parametrize("robots", [2, 3])
def test_no_two_robots_share_a_subgoal_while_there_are_enough(robots):
    checked = 0
    for seed in range(1000, 1012):
        _, assignments = _episode(robots, seed)
        for assignment, candidates in assignments:
            ids = [f for f in assignment.values() if f is not None]
            if candidates >= robots and len(ids) == robots:
                assert len(set(ids)) == robots, (seed, assignment)
                checked += 1
    assert checked > 10


def _decisions(agent, seed):
    env = _env(1)
    observations, _ = env.reset(seed=seed)
    agent.reset(TaskInfo.from_env(env), seed=seed)
    out = []
    while env.agents:
        actions = agent.act(observations)
        out.append((actions["robot_0"], agent.last_assignment["robot_0"]))
        observations, *_ = env.step(actions)
    return out


def test_one_robot_makes_exactly_lsps_decisions():
    # With one robot MR-LSP is LSP (paper footnote 2): the same subgoal and move as
    # LSA-LSP (which is LSP with one robot) at every step, with no sampling involved.
    estimator = ConstantEstimator(prob=0.3, success=5.0, exploration=15.0)
    steps = 0
    for seed in range(1000, 1008):
        mrlsp = _decisions(MRLSPAgent(estimator=estimator, samples=100), seed)
        lsp = _decisions(LSALSPAgent(estimator=estimator), seed)
        assert mrlsp == lsp, seed
        steps += len(lsp)
    assert steps > 50


def test_planned_subgoals_get_the_low_probability_correction(monkeypatch):
    import agents.mrlsp as module

    seen = []

    def spy(*args, **kwargs):
        seen.append(np.array(args[3].prob_feasible))
        return plan(*args, **kwargs)

    monkeypatch.setattr(module, "plan", spy)
    # Two subgoals of P_S 0.3 sum to less than 1: the search sees them scaled to sum 1.
    for correct in (True, False):
        seen.clear()
        env = _env(2)
        observations, _ = env.reset(seed=1004)
        agent = MRLSPAgent(
            estimator=ConstantEstimator(prob=0.3), samples=200, correct_low_prob=correct
        )
        agent.reset(TaskInfo.from_env(env), seed=0)
        while env.agents:
            observations, *_ = env.step(agent.act(observations))
        assert seen
        for probs in seen:
            if correct:
                assert probs.sum() == pytest.approx(1.0) or probs.sum() > 1.0
            else:
                np.testing.assert_allclose(probs, 0.3)


def test_bad_settings():
    with pytest.raises(ValueError, match="samples"):
        MRLSPAgent(samples=0)
    with pytest.raises(ValueError, match="max_planning_subgoals"):
        MRLSPAgent(max_planning_subgoals=0)
