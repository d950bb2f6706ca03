"""MRLSPAgent: interleaved selection, distinct subgoals, determinism, one-robot LSP choice."""

from __future__ import annotations

import numpy as np
import pytest

from agents.lsp import lsp_costs
from agents.mrlsp import MRLSPAgent, interleave_top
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


def test_one_robot_heads_for_lsps_best_first_subgoal():
    # With one robot MR-LSP's expected cost is LSP's (paper footnote 2): the subgoal it
    # heads for has the least LSP cost over the subgoals it planned with. PO-UCT with the
    # reference exploration constant (500 cells) spreads 15,000 samples almost evenly over
    # actions whose costs differ by a few cells, and a small one can lock onto a good
    # second best; this test uses 100 cells and 50,000 samples.
    compared, ratios = 0, []
    for seed in range(1000, 1012):
        env = _env(1)
        observations, _ = env.reset(seed=seed)
        agent = MRLSPAgent(
            estimator=ConstantEstimator(prob=0.3, success=5.0, exploration=15.0),
            exploration=100.0,
            samples=50_000,
        )
        agent.reset(TaskInfo.from_env(env), seed=0)
        while env.agents:
            actions = agent.act(observations)
            chosen = agent.last_assignment["robot_0"]
            if agent.last_decision is not None and chosen is not None and agent.last_costs.size:
                step, picked = agent.last_step, agent.last_picked
                exact = lsp_costs(
                    step.to_frontier[:, picked],
                    step.to_goal[picked],
                    step.between[np.ix_(picked, picked)],
                    step.props.subset(picked),
                ).cost[0]
                column = [agent.last_kept_ids[k] for k in picked].index(chosen)
                ratios.append(exact[column] / exact.min())
                compared += 1
                agent.last_decision = None
            observations, *_ = env.step(actions)
    assert compared > 10
    ratios = np.array(ratios)
    print(f"best in {np.mean(ratios < 1.01):.0%} of {len(ratios)} steps, worst {ratios.max():.3f}")
    # Mostly LSP's choice; otherwise a near tie (PO-UCT's leaf bound biases close calls).
    assert np.mean(ratios < 1.01) >= 0.8
    assert ratios.max() < 1.10


def test_bad_settings():
    with pytest.raises(ValueError, match="samples"):
        MRLSPAgent(samples=0)
    with pytest.raises(ValueError, match="max_planning_subgoals"):
        MRLSPAgent(max_planning_subgoals=0)
