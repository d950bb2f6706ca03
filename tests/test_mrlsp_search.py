"""Tests of the MR-LSP model, its exact evaluator and PO-UCT (agents.mrlsp_search)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from agents import lsp
from agents.lsp import SubgoalProps
from agents.mrlsp_search import exact_value, plan

INF = math.inf


def _random_instance(
    rng: np.random.Generator, m: int, n: int, unreachable: float = 0.0
) -> dict[str, object]:
    prob = rng.uniform(0, 1, m)
    prob[rng.uniform(size=m) < 0.1] = 0.0
    prob[rng.uniform(size=m) < 0.1] = 1.0
    points = rng.uniform(0, 60, size=(m, 2))
    between = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1)) + 2.0
    robots = rng.uniform(5, 60, size=(n, m))
    if unreachable:
        cut = np.triu(rng.uniform(size=(m, m)) < unreachable, 1)
        between[cut | cut.T] = INF
        robots[rng.uniform(size=(n, m)) < unreachable] = INF
    return {
        "robot_to_frontier": robots,
        "frontier_to_goal": rng.uniform(0, 40, m),
        "frontier_to_frontier": between,
        "props": SubgoalProps(prob, rng.uniform(0, 60, m), rng.uniform(0, 120, m)),
    }


def _value(result, action: tuple[int, ...]) -> float:
    return float(result.values[result.root_actions.index(action)])


def test_design_worked_example() -> None:
    # DESIGN.md: a1 (0.5, 40, 6), a2 (0.5, 10, 30), d(a1, a2) = 20, robot 10 and 15 away:
    # 10 + 0.5*40 + 0.5*6 + 0.5*(20 + 0.5*10 + 0.5*10) = 48 for a1 first.
    props = SubgoalProps([0.5, 0.5], [40.0, 10.0], [6.0, 30.0])
    between = [[0.0, 20.0], [20.0, 0.0]]
    result = exact_value([[10.0, 15.0]], [0.0, 0.0], between, props)
    assert _value(result, (0,)) == pytest.approx(48.0)
    assert _value(result, (1,)) == pytest.approx(46.5)
    assert result.cost == pytest.approx(46.5)
    decision = plan([[10.0, 15.0]], [0.0, 0.0], between, props)
    assert decision.action == (1,)
    assert decision.values[1] == pytest.approx(46.5, rel=0.01)


def test_hand_two_robot_example() -> None:
    # Subgoals a = 0 (P 0.5, R_S 20, R_E 10 -> R_E' 10) and b = 1 (0.5, 40, 30 -> R_E' 30),
    # d_goal 0, d(a, b) = 20. Robot 0 is 10 from a and 30 from b; robot 1 30 and 25.
    # Action (a, b): reveal times 10 + 10 = 20 and 25 + 30 = 55, so robot 0 reveals a at 20;
    # robot 1 is part way, 5 from b.
    #   Success: a leads to the goal, robot 0 has progress 10 on a and arrives after
    #   20 - 10 = 10, before robot 1 reveals b (5 + 30 = 35): V_S = 10.
    #   Failure: robot 0 is back at a (20 from b); only b is open, so both take it; robot 1
    #   reveals it after 35 (robot 0 would need 50). Success: robot 1 arrives after
    #   40 - 30 = 10 (robot 0, 15 beyond b, after 25); failure: every subgoal failed, 0.
    #   V_F = 35 + 0.5*10 = 40.  Q(a, b) = 20 + 0.5*10 + 0.5*40 = 45.
    # Action (b, a): reveal times 30 + 30 = 60 and 30 + 10 = 40, so robot 1 reveals a at 40;
    # robot 0 is 10 beyond b.
    #   Success: robot 1 arrives after 10 < 30 - 10 = 20: V_S = 10.
    #   Failure: robot 1 is at a; both take b; robot 0 reveals it after 20 (robot 1: 50);
    #   success: robot 0 arrives after 10. V_F = 20 + 0.5*10 = 25.
    #   Q(b, a) = 40 + 0.5*10 + 0.5*25 = 57.5.
    props = SubgoalProps([0.5, 0.5], [20.0, 40.0], [10.0, 30.0])
    between = [[0.0, 20.0], [20.0, 0.0]]
    robots = [[10.0, 30.0], [30.0, 25.0]]
    result = exact_value(robots, [0.0, 0.0], between, props)
    assert result.root_actions == ((0, 1), (1, 0))
    assert result.values.tolist() == pytest.approx([45.0, 57.5])
    assert result.cost == pytest.approx(45.0)
    assert plan(robots, [0.0, 0.0], between, props).action == (0, 1)


def test_hand_two_robot_example_with_goal_distance() -> None:
    # One subgoal a (P 1, R_S 5, R_E 50, d_goal 5 -> R_E' = min(10, 50) = 10), two robots
    # 3 and 8 away: both must take a (fewer subgoals than robots). Robot 0 reveals a after
    # 3 + 10 = 13; it succeeds for sure and arrives 10 - 10 = 0 later: Q = 13.
    props = SubgoalProps([1.0], [5.0], [50.0])
    result = exact_value([[3.0], [8.0]], [5.0], [[0.0]], props)
    assert result.root_actions == ((0, 0),)
    assert result.cost == pytest.approx(13.0)


@pytest.mark.parametrize("m", [1, 2, 3, 4, 5, 6])
def test_one_robot_equals_lsp(m: int) -> None:
    rng = np.random.default_rng(100 + m)
    for _ in range(8):
        inst = _random_instance(rng, m, 1, unreachable=0.2)
        result = exact_value(**inst)
        reference = lsp.lsp_costs(**inst, prob_cutoff=0.0)
        reachable = np.flatnonzero(np.isfinite(inst["robot_to_frontier"][0]))
        assert sorted(a[0] for a in result.root_actions) == reachable.tolist()
        for action, value in zip(result.root_actions, result.values, strict=True):
            assert value == pytest.approx(reference.cost[0, action[0]], rel=1e-9, abs=1e-9)
        if reachable.size:
            best = reference.orderings[0]
            first = inst["robot_to_frontier"][0, best[0]]
            cost = lsp.ordering_cost(
                best,
                first,
                inst["props"],
                inst["frontier_to_goal"],
                inst["frontier_to_frontier"],
            )
            assert result.cost == pytest.approx(cost, rel=1e-9)


@pytest.mark.parametrize(("m", "n"), [(2, 2), (3, 2), (4, 2), (2, 3), (3, 3), (4, 3)])
def test_po_uct_converges_to_exact(m: int, n: int) -> None:
    rng = np.random.default_rng(10 * m + n)
    checked = 0
    for _ in range(6):
        inst = _random_instance(rng, m, n)
        exact = exact_value(**inst)
        decision = plan(**inst, samples=40_000, exploration=100.0, seed=1)
        assert decision.root_actions == exact.root_actions
        best = int(np.argmax(decision.visits))
        # The most visited action's mean converges to its exact value.
        assert decision.values[best] == pytest.approx(exact.values[best], rel=0.02)
        chosen = _value(exact, decision.action)
        assert chosen <= exact.cost * 1.01 + 1e-9
        # Symmetric actions can tie exactly: the decision must be one of the best ones
        # whenever the next best is clearly worse.
        best_set = exact.values <= exact.cost * (1 + 1e-9) + 1e-9
        others = exact.values[~best_set]
        if others.size == 0 or others.min() > 1.03 * exact.cost:
            optimal = {a for a, b in zip(exact.root_actions, best_set, strict=True) if b}
            assert decision.action in optimal
            checked += 1
    assert checked >= 1


def test_po_uct_with_default_exploration_finds_the_best_action() -> None:
    rng = np.random.default_rng(5)
    for _ in range(4):
        inst = _random_instance(rng, 3, 2)
        exact = exact_value(**inst)
        decision = plan(**inst)
        assert _value(exact, decision.action) <= exact.cost * 1.02 + 1e-9


@pytest.mark.parametrize(("m", "n"), [(3, 2), (4, 3), (7, 3), (7, 7)])
def test_no_two_robots_share_a_subgoal_while_there_are_enough(m: int, n: int) -> None:
    inst = _random_instance(np.random.default_rng(m * n), m, n)
    decision = plan(**inst, samples=3000)
    assert len(decision.root_actions) == math.perm(m, n)
    for action in (*decision.root_actions, decision.action):
        assert len(set(action)) == n


def test_fewer_subgoals_than_robots_spreads_the_robots() -> None:
    inst = _random_instance(np.random.default_rng(3), 2, 3)
    result = exact_value(**inst)
    # Every subgoal used, none more than ceil(3 / 2) = 2 times: 2^3 - 2 assignments.
    assert len(result.root_actions) == 6
    for action in result.root_actions:
        counts = np.bincount(action, minlength=2)
        assert (counts >= 1).all() and (counts <= 2).all()


def test_same_seed_same_decision() -> None:
    inst = _random_instance(np.random.default_rng(9), 7, 3)
    first = plan(**inst, samples=5000, seed=42)
    second = plan(**inst, samples=5000, seed=42)
    assert first.action == second.action
    assert first.visits.tolist() == second.visits.tolist()
    assert first.values.tolist() == second.values.tolist()
    assert first.visits.sum() == 5000


def _assert_clean(decision, exact) -> None:
    assert not np.isnan(decision.values).any()
    assert not np.isnan(exact.values).any()
    assert not math.isnan(exact.cost)


def test_no_subgoals() -> None:
    props = SubgoalProps([], [], [])
    decision = plan(np.zeros((2, 0)), [], np.zeros((0, 0)), props)
    assert decision.action == (-1, -1)
    assert decision.root_actions == ()
    exact = exact_value(np.zeros((2, 0)), [], np.zeros((0, 0)), props)
    assert exact.cost == 0.0 and exact.root_actions == ()


def test_one_subgoal_three_robots() -> None:
    props = SubgoalProps([0.3], [10.0], [20.0])
    args = ([[1.0], [2.0], [3.0]], [4.0], [[0.0]], props)
    decision = plan(*args)
    exact = exact_value(*args)
    assert decision.action == (0, 0, 0)
    # Robot 0 reveals after 1 + min(14, 20) = 15; success: arrives 14 - 14 = 0 later.
    assert exact.cost == pytest.approx(15.0)
    assert decision.values[0] == pytest.approx(15.0)


@pytest.mark.parametrize("prob", [0.0, 1.0])
def test_zero_distances_and_certain_outcomes(prob: float) -> None:
    m, n = 3, 2
    props = SubgoalProps(np.full(m, prob), np.zeros(m), np.zeros(m))
    args = (np.zeros((n, m)), np.zeros(m), np.zeros((m, m)), props)
    decision = plan(*args, samples=2000)
    exact = exact_value(*args)
    _assert_clean(decision, exact)
    assert exact.cost == 0.0
    assert decision.values.tolist() == pytest.approx([0.0] * len(decision.values))


def test_mixed_certain_outcomes_match_lsp() -> None:
    props = SubgoalProps([0.0, 1.0, 0.5], [10.0, 30.0, 5.0], [8.0, 40.0, 2.0])
    between = np.array([[0.0, 7.0, 9.0], [7.0, 0.0, 4.0], [9.0, 4.0, 0.0]])
    robots = np.array([[3.0, 12.0, 6.0]])
    exact = exact_value(robots, [1.0, 2.0, 3.0], between, props)
    reference = lsp.lsp_costs(robots, [1.0, 2.0, 3.0], between, props)
    assert exact.values.tolist() == pytest.approx(reference.cost[0].tolist())


def test_unreachable_subgoals() -> None:
    props = SubgoalProps([0.5, 0.4, 0.3], [10.0, 20.0, 30.0], [5.0, 5.0, 5.0])
    between = np.array([[0.0, INF, 5.0], [INF, 0.0, INF], [5.0, INF, 0.0]])
    # Robot 0 reaches only subgoal 0, robot 1 only 0 and 2, robot 2 nothing.
    robots = np.array([[4.0, INF, INF], [6.0, INF, 3.0], [INF, INF, INF]])
    decision = plan(robots, [1.0, 1.0, 1.0], between, props, samples=3000)
    exact = exact_value(robots, [1.0, 1.0, 1.0], between, props)
    _assert_clean(decision, exact)
    assert exact.root_actions == ((0, 2, -1),)
    assert decision.action == (0, 2, -1)
    assert math.isfinite(exact.cost)
    # Two robots that can only reach subgoal 0 both take it (no distinct assignment).
    both = np.array([[4.0, INF, INF], [6.0, INF, INF]])
    exact = exact_value(both, [1.0, 1.0, 1.0], between, props)
    assert exact.root_actions == ((0, 0),)
    # A robot that reaches nothing: nothing to do, nothing added.
    nothing = exact_value(np.full((1, 3), INF), [1.0, 1.0, 1.0], between, props)
    assert nothing.cost == 0.0 and nothing.root_actions == ()


def test_random_degenerate_instances_never_give_nan() -> None:
    rng = np.random.default_rng(77)
    for m, n in itertools.product([1, 2, 3], [1, 2, 3]):
        inst = _random_instance(rng, m, n, unreachable=0.4)
        decision = plan(**inst, samples=500)
        exact = exact_value(**inst)
        _assert_clean(decision, exact)
        assert len(decision.action) == n


def test_bad_arguments_name_the_argument() -> None:
    inst = _random_instance(np.random.default_rng(0), 3, 2)
    with pytest.raises(ValueError, match="robot_to_frontier"):
        plan(**{**inst, "robot_to_frontier": np.zeros((2, 4))})
    with pytest.raises(ValueError, match="robot_to_frontier"):
        plan(**{**inst, "robot_to_frontier": np.zeros((9, 3))})
    with pytest.raises(ValueError, match="robot_to_frontier"):
        plan(**{**inst, "robot_to_frontier": np.full((2, 3), np.nan)})
    with pytest.raises(ValueError, match="frontier_to_frontier"):
        plan(**{**inst, "frontier_to_frontier": -np.ones((3, 3))})
    with pytest.raises(ValueError, match="frontier_to_goal"):
        plan(**{**inst, "frontier_to_goal": [1.0, 2.0]})
    with pytest.raises(TypeError, match="props"):
        plan(**{**inst, "props": None})
    with pytest.raises(ValueError, match="samples"):
        plan(**inst, samples=0)
    with pytest.raises(TypeError, match="samples"):
        plan(**inst, samples=1.5)
    with pytest.raises(ValueError, match="exploration"):
        plan(**inst, exploration=-1.0)
    with pytest.raises(TypeError, match="exploration"):
        plan(**inst, exploration="big")
    with pytest.raises(ValueError, match="seed"):
        plan(**inst, seed=-1)
    big = _random_instance(np.random.default_rng(0), 13, 1)
    with pytest.raises(ValueError, match="at most 12"):
        plan(**big)
