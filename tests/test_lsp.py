"""LSP expected cost and exact ordering search against a slow brute force (agents.lsp)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from agents import lsp
from agents.lsp import SubgoalProps

INF = math.inf


# Slow, obvious reference -------------------------------------------------------------


def reference_cost(order, first_distance, props, goal, between, cutoff):
    """DESIGN.md section 6's sum, term by term."""
    p, rs, re = props.prob_feasible, props.success_cost, props.exploration_cost
    cost, remaining = 0.0, 1.0
    for j, s in enumerate(order):
        if remaining < cutoff:
            break
        step = first_distance if j == 0 else between[order[j - 1]][s]
        if math.isinf(step):
            return INF
        success = rs[s] + goal[s]
        cost += remaining * (step + p[s] * success + (1 - p[s]) * min(success, re[s]))
        remaining *= 1 - p[s]
    return cost


def is_maximal(order, props, between, cutoff):
    """An ordering ends only when it cannot go on (all visited, cut off, or stuck)."""
    if math.prod(1 - props.prob_feasible[s] for s in order) < cutoff:
        return True
    rest = set(range(props.num_subgoals)) - set(order)
    return not any(math.isfinite(between[order[-1]][t]) for t in rest)


def reference_tails(props, goal, between, cutoff):
    """Least cost, without the first leg, over every maximal ordering by first subgoal."""
    m = props.num_subgoals
    best = [INF] * m
    for length in range(1, m + 1):
        for order in itertools.permutations(range(m), length):
            if not is_maximal(order, props, between, cutoff):
                continue
            cost = reference_cost(order, 0.0, props, goal, between, cutoff)
            best[order[0]] = min(best[order[0]], cost)
    return best


def random_instance(rng, m, num_robots=2):
    p = rng.uniform(0, 1, m)
    p[rng.uniform(size=m) < 0.1] = 0.0
    p[rng.uniform(size=m) < 0.1] = 1.0
    props = SubgoalProps(p, rng.uniform(0, 100, m), rng.uniform(0, 100, m))
    goal = rng.uniform(0, 100, m)
    upper = np.triu(rng.uniform(0, 50, (m, m)), 1)
    upper[np.triu(rng.uniform(size=(m, m)) < 0.15, 1)] = INF
    between = upper + upper.T
    robots = rng.uniform(0, 80, (num_robots, m))
    robots[rng.uniform(size=robots.shape) < 0.1] = INF
    return props, goal, between, robots


def hand_example():
    """DESIGN.md: a1 (0.5, 40, 6), a2 (0.5, 10, 30), d(a1, a2) = 20, robot at 10 and 15."""
    props = SubgoalProps([0.5, 0.5], [40.0, 10.0], [6.0, 30.0])
    return props, np.zeros(2), np.array([[0.0, 20.0], [20.0, 0.0]]), np.array([[10.0, 15.0]])


# Hand example -------------------------------------------------------------------------


def test_hand_example_both_orderings():
    props, goal, between, robots = hand_example()
    # 10 + 0.5*40 + 0.5*6 + 0.5*(20 + 0.5*10 + 0.5*10) = 48.
    assert lsp.ordering_cost([0, 1], 10.0, props, goal, between) == pytest.approx(48.0)
    # 15 + 0.5*10 + 0.5*10 + 0.5*(20 + 0.5*40 + 0.5*6) = 46.5.
    assert lsp.ordering_cost([1, 0], 15.0, props, goal, between) == pytest.approx(46.5)
    result = lsp.lsp_costs(robots, goal, between, props)
    np.testing.assert_allclose(result.cost, [[48.0, 46.5]])
    np.testing.assert_allclose(result.tail, [38.0, 31.5])
    assert result.orderings == ((1, 0),)


def test_one_search_serves_every_robot():
    props, goal, between, _ = hand_example()
    result = lsp.lsp_costs(np.array([[10.0, 15.0], [1.0, 30.0], [INF, 2.0]]), goal, between, props)
    np.testing.assert_allclose(result.cost, [[48.0, 46.5], [39.0, 61.5], [INF, 33.5]])
    assert result.orderings == ((1, 0), (0, 1), (1, 0))


# Parity with the brute force ------------------------------------------------------------


@pytest.mark.parametrize(
    ("m", "instances"), [(1, 10), (2, 10), (3, 10), (4, 10), (5, 8), (6, 5), (7, 2), (8, 1)]
)
def test_search_matches_brute_force(m, instances):
    rng = np.random.default_rng(1000 + m)
    for _ in range(instances):
        props, goal, between, robots = random_instance(rng, m)
        cutoff = float(rng.choice([lsp.DEFAULT_PROB_CUTOFF, 0.0, 0.3]))
        result = lsp.lsp_costs(robots, goal, between, props, prob_cutoff=cutoff)
        expected = reference_tails(props, goal, between, cutoff)
        np.testing.assert_allclose(result.tail, expected, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(result.cost, robots + np.array(expected), rtol=1e-9, atol=1e-9)
        for i, order in enumerate(result.orderings):
            if not np.isfinite(robots[i]).any():
                assert order == ()
                continue
            best = result.cost[i].min()
            assert result.cost[i, order[0]] == best
            assert is_maximal(order, props, between, cutoff)
            cost = lsp.ordering_cost(order, robots[i, order[0]], props, goal, between, cutoff)
            assert cost == pytest.approx(best, rel=1e-9)


def test_ordering_cost_matches_reference_on_any_sequence():
    rng = np.random.default_rng(7)
    for m in range(1, 9):
        props, goal, between, _ = random_instance(rng, m)
        for _ in range(20):
            order = tuple(int(s) for s in rng.permutation(m)[: rng.integers(0, m + 1)])
            first = float(rng.choice([0.0, 12.5, INF]))
            cutoff = float(rng.choice([lsp.DEFAULT_PROB_CUTOFF, 0.0, 0.5]))
            got = lsp.ordering_cost(order, first, props, goal, between, cutoff)
            want = reference_cost(order, first, props, goal, between, cutoff)
            assert got == pytest.approx(want, rel=1e-9, abs=1e-12)


# Cutoff and unreachable steps ----------------------------------------------------------


def test_cutoff_ends_orderings():
    props = SubgoalProps([1.0, 0.3, 0.2], [5.0, 1.0, 1.0], [7.0, 2.0, 2.0])
    goal = np.ones(3)
    between = np.array([[0.0, 3.0, 4.0], [3.0, 0.0, 5.0], [4.0, 5.0, 0.0]])
    robots = np.array([[2.0, 9.0, 9.0]])
    # A sure subgoal: nothing after it counts.
    assert lsp.ordering_cost([0, 1, 2], 2.0, props, goal, between) == 8.0
    assert lsp.lsp_costs(robots, goal, between, props).orderings == ((0,),)
    # Remaining probability 0.7 after subgoal 1: a cutoff above it stops every ordering there.
    t1 = 0.3 * 2.0 + 0.7 * 2.0
    assert lsp.ordering_cost([1, 2, 0], 0.0, props, goal, between, 0.75) == pytest.approx(t1)
    assert lsp.lsp_costs(robots, goal, between, props, 0.75).tail[1] == pytest.approx(t1)
    assert lsp.ordering_cost([1, 2, 0], 0.0, props, goal, between, 0.5) > t1


def test_unreachable_steps():
    props, goal, _, robots = hand_example()
    between = np.array([[0.0, INF], [INF, 0.0]])
    assert lsp.ordering_cost([0, 1], 10.0, props, goal, between) == INF
    assert lsp.ordering_cost([0], INF, props, goal, between) == INF
    assert lsp.ordering_cost([], 3.0, props, goal, between) == 0.0
    result = lsp.lsp_costs(robots, goal, between, props)
    np.testing.assert_allclose(result.tail, [23.0, 10.0])
    assert result.orderings == ((1,),)


def test_no_subgoals():
    props = SubgoalProps([], [], [])
    result = lsp.lsp_costs(np.zeros((2, 0)), [], np.zeros((0, 0)), props)
    assert result.cost.shape == (2, 0) and result.tail.shape == (0,)
    assert result.orderings == ((), ())


# Subgoal selection ----------------------------------------------------------------------


def test_select_keeps_cheapest_then_most_likely():
    prob = [0.0, 0.9, 0.1, 0.5, 0.2, 0.6]
    first = [0.0, 50.0, 1.0, 40.0, 2.0, 30.0]
    goal = [0.0, 0.0, 0.0, 0.0, 0.0, 5.0]
    # Subgoal 0 is cheapest but P_S = 0; 2 and 4 are the cheapest others; then 1 (0.9).
    got = lsp.select_subgoals(prob, first, goal, max_subgoals=3)
    assert got.dtype == np.int64 and got.tolist() == [1, 2, 4]
    assert lsp.select_subgoals(prob, first, goal, max_subgoals=4).tolist() == [1, 2, 4, 5]
    assert lsp.select_subgoals(prob, first, goal, max_subgoals=2, num_cheapest=0).tolist() == [1, 5]
    assert lsp.select_subgoals(prob, first, goal).tolist() == [1, 2, 3, 4, 5]


def test_select_breaks_ties_by_index():
    prob = [0.5, 0.5, 0.5, 0.5]
    first = [3.0, 1.0, 1.0, 1.0]
    goal = [0.0, 0.0, 0.0, 0.0]
    assert lsp.select_subgoals(prob, first, goal, max_subgoals=1, num_cheapest=1).tolist() == [1]
    assert lsp.select_subgoals(prob, first, goal, max_subgoals=3, num_cheapest=1).tolist() == [
        0,
        1,
        2,
    ]


def test_select_puts_unreachable_last():
    got = lsp.select_subgoals([0.1, 0.2, 0.3], [INF, 5.0, 9.0], [1.0, 1.0, 1.0], 2, 2)
    assert got.tolist() == [1, 2]
    assert lsp.select_subgoals([0.0, 0.0], [1.0, 1.0], [1.0, 1.0]).size == 0


def test_select_bad_arguments():
    with pytest.raises(ValueError, match="first_distance"):
        lsp.select_subgoals([0.5, 0.5], [1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="frontier_to_goal"):
        lsp.select_subgoals([0.5], [1.0], [math.nan])
    with pytest.raises(ValueError, match="prob_feasible"):
        lsp.select_subgoals([1.5], [1.0], [1.0])
    with pytest.raises(ValueError, match="num_cheapest"):
        lsp.select_subgoals([0.5], [1.0], [1.0], max_subgoals=2, num_cheapest=3)
    with pytest.raises(ValueError, match="max_subgoals"):
        lsp.select_subgoals([0.5], [1.0], [1.0], max_subgoals=0)
    with pytest.raises(TypeError, match="max_subgoals"):
        lsp.select_subgoals([0.5], [1.0], [1.0], max_subgoals=True)
    with pytest.raises(ValueError, match="prob_feasible"):
        lsp.select_subgoals([[0.5]], [1.0], [1.0])


# Argument errors ------------------------------------------------------------------------


def test_props_errors():
    with pytest.raises(ValueError, match="prob_feasible"):
        SubgoalProps([0.5, 1.2], [1.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="prob_feasible"):
        SubgoalProps([0.5, math.nan], [1.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="success_cost"):
        SubgoalProps([0.5], [-1.0], [1.0])
    with pytest.raises(ValueError, match="exploration_cost"):
        SubgoalProps([0.5], [1.0], [INF])
    with pytest.raises(ValueError, match="exploration_cost"):
        SubgoalProps([0.5, 0.5], [1.0, 1.0], [1.0])
    with pytest.raises(TypeError, match="success_cost"):
        SubgoalProps([0.5], ["a"], [1.0])
    with pytest.raises(ValueError, match="prob_feasible"):
        SubgoalProps([[0.5]], [[1.0]], [[1.0]])
    props = SubgoalProps([0.5], [1.0], [2.0])
    with pytest.raises(ValueError, match="read-only"):
        props.prob_feasible[0] = 0.1


def test_search_errors():
    props, goal, between, robots = hand_example()
    with pytest.raises(ValueError, match="robot_to_frontier"):
        lsp.lsp_costs(robots[:, :1], goal, between, props)
    with pytest.raises(ValueError, match="robot_to_frontier"):
        lsp.lsp_costs(robots[0], goal, between, props)
    with pytest.raises(ValueError, match="robot_to_frontier"):
        lsp.lsp_costs(np.array([[math.nan, 1.0]]), goal, between, props)
    with pytest.raises(ValueError, match="robot_to_frontier"):
        lsp.lsp_costs(np.array([[-1.0, 1.0]]), goal, between, props)
    with pytest.raises(ValueError, match="frontier_to_frontier"):
        lsp.lsp_costs(robots, goal, between[:1], props)
    with pytest.raises(ValueError, match="frontier_to_frontier"):
        lsp.lsp_costs(robots, goal, np.array([[0.0, math.nan], [1.0, 0.0]]), props)
    with pytest.raises(ValueError, match="frontier_to_goal"):
        lsp.lsp_costs(robots, goal[:1], between, props)
    with pytest.raises(ValueError, match="frontier_to_goal"):
        lsp.lsp_costs(robots, [0.0, INF], between, props)
    with pytest.raises(ValueError, match="prob_cutoff"):
        lsp.lsp_costs(robots, goal, between, props, prob_cutoff=-0.1)
    with pytest.raises(TypeError, match="props"):
        lsp.lsp_costs(robots, goal, between, (0.5, 40.0, 6.0))
    with pytest.raises(TypeError, match="robot_to_frontier"):
        lsp.lsp_costs(np.array([["a", "b"]]), goal, between, props)
    m = lsp.MAX_SUBGOALS + 1
    big = SubgoalProps(np.full(m, 0.5), np.ones(m), np.ones(m))
    with pytest.raises(ValueError, match="at most 16"):
        lsp.lsp_costs(np.ones((1, m)), np.ones(m), np.ones((m, m)), big)


def test_ordering_cost_errors():
    props, goal, between, _ = hand_example()
    with pytest.raises(ValueError, match="twice"):
        lsp.ordering_cost([0, 0], 1.0, props, goal, between)
    with pytest.raises(IndexError, match="order"):
        lsp.ordering_cost([0, 2], 1.0, props, goal, between)
    with pytest.raises(IndexError, match="order"):
        lsp.ordering_cost([-1], 1.0, props, goal, between)
    with pytest.raises(TypeError, match="order"):
        lsp.ordering_cost([0.5], 1.0, props, goal, between)
    with pytest.raises(ValueError, match="first_distance"):
        lsp.ordering_cost([0], -1.0, props, goal, between)
    with pytest.raises(ValueError, match="first_distance"):
        lsp.ordering_cost([0], math.nan, props, goal, between)


# Size ---------------------------------------------------------------------------------
# Search time is measured by ``python -m benchmarks.bench_learning`` (not asserted here: a
# wall-clock bound flakes on a busy machine).


def test_twelve_subgoals_search_is_repeatable():
    rng = np.random.default_rng(12)
    props, goal, between, robots = random_instance(rng, 12, num_robots=3)
    first = lsp.lsp_costs(robots, goal, between, props)
    again = lsp.lsp_costs(robots, goal, between, props)
    np.testing.assert_array_equal(first.cost, again.cost)
    assert first.orderings == again.orderings
    assert all(len(order) >= 1 for order in first.orderings)


def test_sixteen_subgoals_work():
    rng = np.random.default_rng(16)
    props, goal, between, robots = random_instance(rng, lsp.MAX_SUBGOALS, num_robots=1)
    robots[:] = rng.uniform(0, 80, robots.shape)
    result = lsp.lsp_costs(robots, goal, between, props)
    order = result.orderings[0]
    cost = lsp.ordering_cost(order, robots[0, order[0]], props, goal, between)
    assert cost == pytest.approx(result.cost[0].min(), rel=1e-9)


def test_low_probability_correction_scales_p_s_to_sum_to_one():
    props = SubgoalProps([0.1, 0.3], [5.0, 6.0], [7.0, 8.0])
    corrected = props.low_probability_corrected()
    np.testing.assert_allclose(corrected.prob_feasible, [0.25, 0.75])
    np.testing.assert_array_equal(corrected.success_cost, props.success_cost)
    np.testing.assert_array_equal(corrected.exploration_cost, props.exploration_cost)
    # Sums of 1 or more, and all-zero P_S, are left alone.
    for probs in ([0.6, 0.4], [0.9, 0.8], [0.0, 0.0]):
        same = SubgoalProps(probs, [1.0, 1.0], [1.0, 1.0])
        assert same.low_probability_corrected() is same
