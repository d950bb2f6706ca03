"""Holding a course: lineage, near-tie rules, commitment, co-located robots, watchdog.

Hand-built situations modelled on issue 15's traces; the references are hand-worked
answers or a brute force.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
import pytest

from agents.assignment import assign_distinct
from agents.commitment import (
    Commitments,
    LimitCycleWatchdog,
    choose_root_action,
    frontier_parents,
    lsp_choice,
)
from agents.frontier_agent import AssignmentProblem
from agents.learned import SubgoalPropertyCache
from agents.lsa_lsp import LSALSPAgent
from agents.mrlsp import MRLSPAgent
from agents.protocol import TaskInfo
from mrlsp_env import office_v0
from mrlsp_env.maps.office import OfficeConfig


@dataclass(frozen=True, eq=False)
class F:
    """A frontier: an id and its cells."""

    id: int
    cells: np.ndarray


def row(fid, r, c0, c1):
    return F(fid, np.array([(r, c) for c in range(c0, c1 + 1)], dtype=np.int64))


# ---- lineage -----------------------------------------------------------------------


def test_merge_names_both_parents_and_split_children_name_the_old_one():
    room, hall, far = row(0, 10, 0, 3), row(1, 10, 6, 9), row(2, 40, 0, 3)
    merged = row(3, 10, 0, 9)
    assert frontier_parents([room, hall, far], [merged, far], 4.0) == {3: ((0, 0.0), (1, 0.0))}
    whole = row(5, 20, 0, 12)
    left, right = row(6, 20, 0, 3), row(7, 21, 9, 12)
    parents = frontier_parents([whole], [left, right], 4.0)
    assert parents == {6: ((5, 0.0),), 7: ((5, 1.0),)}
    # Farther than max_dist: no parent; an unchanged frontier is not new.
    assert frontier_parents([whole], [row(8, 30, 0, 3), far], 4.0) == {8: (), 2: ()}
    assert frontier_parents([far], [far], 4.0) == {}


def test_commitment_follows_lineage_and_never_doubles_up():
    commitments = Commitments({"a": 5, "b": 9, "c": 4})
    parents = {6: ((5, 0.0),), 7: ((5, 1.0), (9, 2.0))}
    # a: 5 is gone, 6 names it nearest; b: 9 is gone, only 7 names it (not nearest);
    # c: 4 is still a candidate.
    cols = commitments.resolve(["a", "b", "c"], [7, 4, 6], parents)
    assert cols.tolist() == [2, 0, 1]
    # Two robots committed to one lineage: the later one loses its commitment.
    both = Commitments({"a": 5, "b": 5}).resolve(["a", "b"], [6], parents)
    assert both.tolist() == [0, -1]
    commitments.update(["a", "b"], [3, None])
    assert commitments.targets == {"a": 3}


# ---- property inheritance ------------------------------------------------------------


class ScriptedEstimator:
    """Returns the next scripted P_S for each call (R_S 10, R_E 0)."""

    def __init__(self, probs):
        self.probs = list(probs)

    def estimate(self, images, positions):
        p = np.array([self.probs.pop(0) for _ in range(len(images))])
        return p, np.full(len(p), 10.0), np.zeros(len(p))


def _problem(frontiers):
    """A one-robot problem over hand-built frontiers, panorama and pose included."""
    from agents.navigation import TeamView

    known = np.zeros((50, 50), dtype=np.int8)
    view = TeamView(
        known,
        ("robot_0",),
        np.array([[25.0, 25.0]]),
        np.array([[25, 25]]),
        np.ones((1, 9), dtype=np.int8),
        (45, 45),
    )
    obs = {"robot_0": {"panorama": np.zeros((64, 256, 3), dtype=np.uint8)}}
    for f in frontiers:
        object.__setattr__(f, "point", tuple(int(v) for v in f.cells[len(f.cells) // 2]))
    m = len(frontiers)
    return AssignmentProblem(view, obs, frontiers, np.full((1, m), 10.0), np.full(m, 5.0))


def test_a_merge_keeps_the_best_parent_a_continuation_takes_the_new_estimate():
    # Office seed 2016 (2 robots): a room frontier (P 0.00) and a hallway frontier
    # (P 1.00) merged into one the network rated 0.34; the team then wandered.
    cache = SubgoalPropertyCache(ScriptedEstimator([0.0, 1.0, 0.34, 0.11]))
    room, hall = row(0, 10, 0, 3), row(1, 10, 6, 9)
    cache.props(_problem([room, hall]))
    merged = row(2, 10, 0, 9)
    props = cache.props(_problem([merged]), frontier_parents([room, hall], [merged], 4.0))
    assert props.prob_feasible.tolist() == [1.0] and cache.inherited == 1
    # One parent (it grew): the network's new estimate stands.
    grown = row(3, 10, 0, 11)
    props = cache.props(_problem([grown]), frontier_parents([merged], [grown], 4.0))
    assert props.prob_feasible.tolist() == [0.11]


def test_view_weight_averages_a_continuation_with_the_estimate_it_continues():
    # Validation seed 1565 (LSA-LSP, 2 robots): the hallway frontier towards the goal
    # went P 0.99 -> 0.16 in one step as it moved ahead of the robot, and the team left.
    ests = [0.99, 0.16, 0.5, 0.0, 0.2, 0.7]
    cache = SubgoalPropertyCache(ScriptedEstimator(ests), view_weight=0.5)
    hall = row(0, 10, 0, 5)
    cache.props(_problem([hall]))
    ahead = row(1, 10, 1, 6)  # one parent: a continuation
    got = cache.props(_problem([ahead]), frontier_parents([hall], [ahead], 4.0))
    np.testing.assert_allclose(got.prob_feasible, [0.5 * 0.16 + 0.5 * 0.99])
    np.testing.assert_allclose(got.success_cost, [10.0])  # both views said 10
    further = row(2, 10, 2, 7)  # the mean carries the earlier views along the lineage
    got = cache.props(_problem([further]), frontier_parents([ahead], [further], 4.0))
    np.testing.assert_allclose(got.prob_feasible, [0.5 * 0.5 + 0.5 * 0.575])
    # A merge still takes its best parent; a frontier with no parent its own estimate.
    side = row(3, 10, 8, 9)
    cache.props(_problem([further, side]), {})
    merged = row(4, 10, 2, 9)
    got = cache.props(_problem([merged]), frontier_parents([further, side], [merged], 4.0))
    np.testing.assert_allclose(got.prob_feasible, [0.5375])
    alone = row(5, 30, 0, 3)
    assert cache.props(_problem([alone]), {}).prob_feasible.tolist() == [0.7]
    # The default (1) is the reference: the new estimate alone.
    ref = SubgoalPropertyCache(ScriptedEstimator([0.99, 0.16]))
    ref.props(_problem([hall]))
    got = ref.props(_problem([ahead]), frontier_parents([hall], [ahead], 4.0))
    assert got.prob_feasible.tolist() == [0.16]


def test_a_frontier_is_evaluated_again_from_a_nearer_view_only_when_asked():
    import dataclasses

    hall = row(0, 10, 0, 9)
    far = _problem([hall])  # the robot is 10 cells away
    near = dataclasses.replace(far, to_frontier=np.full((1, 1), 4.0))
    # Once (the reference): the first estimate stays however near the robot comes.
    once = SubgoalPropertyCache(ScriptedEstimator([0.05]))
    assert [once.props(p).prob_feasible.tolist() for p in (far, near)] == [[0.05], [0.05]]
    # Ratio 0.5: 4 < 0.5 * 10, so the nearer view replaces the estimate; not again at 4.
    again = SubgoalPropertyCache(ScriptedEstimator([0.05, 0.9]), reestimate_ratio=0.5)
    got = [again.props(p).prob_feasible.tolist() for p in (far, near, near)]
    assert got == [[0.05], [0.9], [0.9]]
    assert (again.evaluated, again.reestimated) == (2, 1)


def test_logit_bias_shifts_p_s_on_the_logit_scale():
    hall, room = row(0, 10, 0, 3), row(1, 10, 6, 9)
    cache = SubgoalPropertyCache(ScriptedEstimator([0.8, 0.5]), p_logit_bias=-math.log(4.0))
    got = cache.props(_problem([hall, room])).prob_feasible
    # odds 4 -> 1 and 1 -> 1/4: P 0.8 -> 0.5 and 0.5 -> 0.2.
    np.testing.assert_allclose(got, [0.5, 0.2])


# ---- decision rules ------------------------------------------------------------------


def test_lsp_choice_commits_by_margin_and_breaks_ties_by_distance():
    cost = np.array([100.0, 104.0, 100.5, np.inf])
    dist = np.array([30.0, 5.0, 10.0, 1.0])
    # Committed to 1 (4 cells worse): kept with margin 5, left with margin 3.
    assert lsp_choice(cost, dist, 1, 1.0, 5.0) == (1, True)
    assert lsp_choice(cost, dist, 1, 1.0, 3.0) == (2, False)
    # 0 and 2 tie within 1 cell; 2 is nearer. Without tolerance the first least wins.
    assert lsp_choice(cost, dist, -1, 1.0, 5.0) == (2, False)
    assert lsp_choice(cost, dist, -1, None, None) == (0, False)
    assert lsp_choice(np.full(2, np.inf), dist[:2], 0, 1.0, 5.0) == (-1, False)


def test_root_action_rule_on_hand_made_statistics():
    actions = [(0, 1), (1, 0), (0, 2), (2, 1)]
    values = np.array([50.0, 50.4, 57.0, 40.0])
    visits = np.array([4000, 3900, 2000, 10])  # the 40.0 was tried 10 times: noise
    dist = np.array([[1.0, 8.0, 3.0], [5.0, 1.0, 2.0]])
    # Ties 0 and 1 (within 1 cell); travel 2 vs 13: action 0.
    assert choose_root_action(actions, values, visits, dist, [-1, -1], 1.0, 10.0) == (0, False)
    # Committed to robot 0 -> 0, robot 1 -> 2 (action 2, 7 worse): kept within 10.
    assert choose_root_action(actions, values, visits, dist, [0, 2], 1.0, 10.0) == (2, True)
    assert choose_root_action(actions, values, visits, dist, [0, 2], 1.0, 5.0) == (0, False)
    # Reference rule: the most visited.
    assert choose_root_action(actions, values, visits, dist, [0, 2], None, None) == (0, False)


def _reversals(margin, tolerance):
    """A robot between two subgoals whose estimated costs swap by 3 cells every step.

    The reference LSP then flips target every step (the 2-cycle of office seed 2028);
    committed, it goes to one end.
    """
    x, target, reversals, heading = 50.0, -1, 0, 0
    for step in range(40):
        noise = 3.0 if step % 2 else -3.0
        cost = np.array([x + 100.0 + noise, (100.0 - x) + 100.0 - noise])
        dist = np.array([x, 100.0 - x])
        target, _ = lsp_choice(cost, dist, target, tolerance, margin)
        move = -1 if target == 0 else 1
        reversals += heading not in (0, move)
        heading = move
        x = float(np.clip(x + 2.0 * move, 0.0, 100.0))
    return reversals


def test_commitment_stops_the_two_cycle():
    assert _reversals(None, None) >= 20
    assert _reversals(10.0, 1.0) == 0


def test_colocated_robots_get_columns_by_a_fixed_rule():
    rng = np.random.default_rng(3)
    for _ in range(200):
        base = rng.integers(0, 5, size=4).astype(float)
        other = rng.integers(0, 5, size=4).astype(float)
        cost = np.array([base, other, base])  # robots 0 and 2 stand on one cell
        cols = assign_distinct(cost)
        best = min(
            sum(cost[i, p[i]] for i in range(3)) for p in itertools.permutations(range(4), 3)
        )
        assert sum(cost[i, cols[i]] for i in range(3)) == best
        assert (cost[0, cols[0]], cols[0]) <= (cost[2, cols[2]], cols[2])
        assert len(set(cols.tolist())) == 3


# ---- watchdog ------------------------------------------------------------------------


def test_watchdog_fires_on_a_return_over_an_unchanged_map_and_resets_on_change():
    dog = LimitCycleWatchdog(window=3)
    known = np.zeros((5, 5), dtype=np.int8)
    path = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 2), (0, 1)]
    fired = [dog.observe(known, ["a"], np.array([cell])) for cell in path]
    # Returns at steps 4 and 5; the map has been unchanged for 3 steps by step 3.
    assert fired == [False, False, False, False, True, True]
    dog.freeze({"a": 7})
    assert dog.triggers == 1 and not dog.observe(known, ["a"], np.array([(0, 2)]))
    known[4, 4] = 1
    assert not dog.observe(known, ["a"], np.array([(0, 3)])) and dog.frozen is None
    with pytest.raises(ValueError, match="window"):
        LimitCycleWatchdog(window=1)


# ---- agents --------------------------------------------------------------------------


class ConstantEstimator:
    def __init__(self, prob=0.4, success=10.0, exploration=0.0):
        self.values = (prob, success, exploration)

    def estimate(self, images, positions):
        return tuple(np.full(len(images), v, dtype=np.float64) for v in self.values)


def _run(agent, robots, seed, steps=400):
    env = office_v0.parallel_env(
        num_robots=robots, camera=True, world_config=OfficeConfig.small(), max_cycles=steps
    )
    observations, _ = env.reset(seed=seed)
    agent.reset(TaskInfo.from_env(env), seed=seed)
    actions, props = [], []
    while env.agents:
        a = agent.act(observations)
        actions.append(a)
        props.extend(v[2] for v in agent.last_props.values())
        observations, *_ = env.step(a)
    return actions, props, dict(agent.stats)


def test_exploration_cost_floor_is_two_moves_by_default():
    _, props, _ = _run(LSALSPAgent(estimator=ConstantEstimator()), 1, 1000, steps=30)
    assert props and min(props) == pytest.approx(2 * 1.8)
    _, props, _ = _run(
        LSALSPAgent(estimator=ConstantEstimator(), min_exploration_cost=0.0), 1, 1000, steps=30
    )
    assert min(props) == 0.0


@pytest.mark.parametrize("robots", [2, 3])
def test_mrlsp_with_commitment_is_deterministic_and_reports_its_counts(robots):
    def make():
        return MRLSPAgent(estimator=ConstantEstimator(), samples=500)

    first, _, stats = _run(make(), robots, 1003, steps=120)
    again, _, _ = _run(make(), robots, 1003, steps=120)
    assert first == again
    assert stats["decisions"] > 0
    assert {"commitment_keeps", "watchdog_triggers", "subgoals_inherited"} <= set(stats)


def test_bad_commitment_settings():
    with pytest.raises(ValueError, match="commit_margin"):
        LSALSPAgent(commit_margin=-1.0)
    with pytest.raises(ValueError, match="tie_tolerance"):
        MRLSPAgent(tie_tolerance=float("nan"))
    with pytest.raises(TypeError, match="lineage"):
        LSALSPAgent(lineage=1)
    with pytest.raises(ValueError, match="window"):
        LSALSPAgent(watchdog_window=0)
    for bad in (0, 1.0, True, float("nan")):
        with pytest.raises(ValueError, match="reestimate_ratio"):
            MRLSPAgent(reestimate_ratio=bad)
    with pytest.raises(ValueError, match="p_logit_bias"):
        LSALSPAgent(p_logit_bias=float("inf"))
    for bad in (0, -0.5, 1.5, float("nan")):
        with pytest.raises(ValueError, match="view_weight"):
            MRLSPAgent(view_weight=bad)


def test_lsa_commitment_keeps_the_team_within_the_margin_and_leaves_beyond_it():
    from agents.learned import LSPStep
    from agents.lsp import SubgoalProps

    # Robot 0 committed to 1, robot 1 to 2. Best assignment: 0->0, 1->2 (total 30).
    cost = np.array([[10.0, 14.0, 50.0], [40.0, 30.0, 20.0]])
    props = SubgoalProps(np.full(3, 0.5), np.zeros(3), np.zeros(3))
    step = LSPStep(np.arange(3), props, cost, np.zeros(3), np.zeros((3, 3)), cost)
    agent = LSALSPAgent(estimator=ConstantEstimator())
    committed = np.array([1, 2])
    # Keeping costs 34: kept with a margin of 5, left with 3; no margin: the best.
    assert agent.lsp_choose(step, committed, 5.0).tolist() == [1, 2]
    assert agent.lsp_choose(step, committed, 3.0).tolist() == [0, 2]
    assert agent.lsp_choose(step, committed, None).tolist() == [0, 2]
    # One robot committed, the other assigned among the remaining columns.
    assert agent.lsp_choose(step, np.array([1, -1]), 5.0).tolist() == [1, 2]


def test_one_robot_mrlsp_ignores_its_joint_margin_and_decides_as_lsa_lsp():
    # With few subgoals kept, a committed subgoal forced into the kept set would change
    # the search; MR-LSP's margin is for joint decisions only, so nothing is forced in.
    estimator = ConstantEstimator(prob=0.3, success=5.0, exploration=15.0)
    for seed in range(1000, 1010):
        mrlsp, _, _ = _run(
            MRLSPAgent(estimator=estimator, samples=100, commit_margin=40.0, max_subgoals=2),
            1,
            seed,
        )
        lsa, _, _ = _run(LSALSPAgent(estimator=estimator, max_subgoals=2), 1, seed)
        assert mrlsp == lsa, seed
