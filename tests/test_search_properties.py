"""Property tests of the planners' searches (tracker issue 18).

(a) LSP's exact ordering search (:func:`agents.lsp.lsp_costs`) against the brute force
over every ordering of ``tests.test_lsp`` (reused by import), on small hypothesis-drawn
instances with ties, zero distances, unreachable subgoals, certain outcomes and several
cutoffs; and one-robot MR-LSP (:func:`agents.mrlsp_search.exact_value`) against LSP.

(b) MR-LSP's PO-UCT estimate (:func:`agents.mrlsp_search.plan`) against its exact
evaluator, with a sampling bound derived in :func:`test_po_uct_value_is_within_the_sampling_bound`.

The default tier runs a few seconds; ``-m slow`` runs more and larger instances.
Everything is derandomized and uses no example database, so it cannot flake.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from agents import lsp
from agents.lsp import SubgoalProps
from agents.mrlsp_search import exact_value, plan
from tests.test_lsp import is_maximal, reference_cost, reference_tails

INF = math.inf

settings.register_profile(
    "search-properties-fast",
    max_examples=60,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "search-properties-long",
    parent=settings.get_profile("search-properties-fast"),
    max_examples=400,
)
FAST = settings.get_profile("search-properties-fast")
LONG = settings.get_profile("search-properties-long")

# Drawn values: small integers make ties (equal distances, equal costs), floats the rest.
DISTANCE = st.one_of(st.integers(0, 30).map(float), st.floats(0.0, 100.0))
PROB = st.one_of(st.sampled_from([0.0, 1.0, 0.5]), st.floats(0.0, 1.0))


@st.composite
def lsp_instances(draw, max_subgoals: int, max_robots: int = 3, unreachable: bool = True):
    """``(props, goal, between, robots, cutoff)`` of an LSP/MR-LSP problem.

    ``between`` may be asymmetric (``[a, b]`` is from ``a`` to ``b``) and hold ``inf``;
    ``robots`` may hold ``inf``; the diagonal of ``between`` is 0.
    """
    m = draw(st.integers(1, max_subgoals))
    n = draw(st.integers(1, max_robots))
    maybe_inf = st.one_of(DISTANCE, st.just(INF)) if unreachable else DISTANCE
    prob = draw(st.lists(PROB, min_size=m, max_size=m))
    success = draw(st.lists(DISTANCE, min_size=m, max_size=m))
    explore = draw(st.lists(DISTANCE, min_size=m, max_size=m))
    goal = np.array(draw(st.lists(DISTANCE, min_size=m, max_size=m)))
    between = np.zeros((m, m))
    symmetric = draw(st.booleans())
    for a, b in itertools.permutations(range(m), 2):
        if symmetric and a > b:
            between[a, b] = between[b, a]
        else:
            between[a, b] = draw(maybe_inf)
    robots = np.array(
        draw(
            st.lists(st.lists(maybe_inf, min_size=m, max_size=m), min_size=n, max_size=n),
        )
    )
    cutoff = draw(st.one_of(st.sampled_from([lsp.DEFAULT_PROB_CUTOFF, 0.0, 0.3]), PROB))
    return SubgoalProps(prob, success, explore), goal, between, robots, cutoff


def _clear_of_the_cutoff(props: SubgoalProps, cutoff: float) -> bool:
    """No subset's remaining probability is within rounding of the cutoff.

    The search and the reference multiply ``1 - P_S`` in different orders; where a product
    lies within a few ulps of the cutoff they may round to opposite sides of it, and both
    answers are right. Such draws are left out.
    """
    fail = 1.0 - props.prob_feasible
    for size in range(1, props.num_subgoals + 1):
        for subset in itertools.combinations(range(props.num_subgoals), size):
            remaining = math.prod(fail[list(subset)])
            if abs(remaining - cutoff) <= 1e-9 * cutoff:
                return False
    return True


def check_lsp_against_brute_force(instance) -> None:
    props, goal, between, robots, cutoff = instance
    assume(_clear_of_the_cutoff(props, cutoff))
    result = lsp.lsp_costs(robots, goal, between, props, prob_cutoff=cutoff)
    # The brute force: the least cost over every maximal ordering, by first subgoal.
    tails = np.array(reference_tails(props, goal, between, cutoff))
    np.testing.assert_allclose(result.tail, tails, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(result.cost, robots + tails, rtol=1e-9, atol=1e-9)
    # One search serves every robot: a robot alone gets the same tails.
    alone = lsp.lsp_costs(robots[:1], goal, between, props, prob_cutoff=cutoff)
    np.testing.assert_array_equal(alone.tail, result.tail)
    for i, order in enumerate(result.orderings):
        if not np.isfinite(robots[i]).any():
            assert order == ()
            continue
        best = result.cost[i].min()
        # The best ordering starts at the cheapest first subgoal, ties to the lowest index.
        assert order[0] == int(np.flatnonzero(result.cost[i] == best)[0])
        assert len(set(order)) == len(order)
        assert is_maximal(order, props, between, cutoff)
        first = robots[i, order[0]]
        want = reference_cost(order, first, props, goal, between, cutoff)
        assert want == pytest.approx(best, rel=1e-9, abs=1e-9)
        got = lsp.ordering_cost(order, first, props, goal, between, cutoff)
        assert got == pytest.approx(best, rel=1e-9, abs=1e-9)
    # Relabelling the subgoals relabels the answer.
    perm = np.arange(props.num_subgoals)[::-1]
    relabelled = lsp.lsp_costs(
        robots[:, perm],
        goal[perm],
        between[np.ix_(perm, perm)],
        props.subset(perm),
        prob_cutoff=cutoff,
    )
    np.testing.assert_allclose(relabelled.tail, result.tail[perm], rtol=1e-9, atol=1e-9)


@FAST
@given(lsp_instances(max_subgoals=5))
def test_lsp_search_equals_brute_force(instance):
    check_lsp_against_brute_force(instance)


@pytest.mark.slow
@LONG
@given(lsp_instances(max_subgoals=6))
def test_lsp_search_equals_brute_force_long(instance):
    check_lsp_against_brute_force(instance)


def check_one_robot_mrlsp_is_lsp(instance) -> None:
    props, goal, between, robots, _ = instance
    robot = robots[:1]
    exact = exact_value(robot, goal, between, props)
    reference = lsp.lsp_costs(robot, goal, between, props, prob_cutoff=0.0)
    reachable = np.flatnonzero(np.isfinite(robot[0])).tolist()
    assert sorted(a[0] for a in exact.root_actions) == reachable
    for action, value in zip(exact.root_actions, exact.values, strict=True):
        assert value == pytest.approx(reference.cost[0, action[0]], rel=1e-9, abs=1e-9)
    want = reference.cost[0].min() if reachable else 0.0
    assert exact.cost == pytest.approx(want, rel=1e-9, abs=1e-9)


@FAST
@given(lsp_instances(max_subgoals=4, max_robots=1))
def test_one_robot_mrlsp_equals_lsp(instance):
    check_one_robot_mrlsp_is_lsp(instance)


@pytest.mark.slow
@LONG
@given(lsp_instances(max_subgoals=6, max_robots=1))
def test_one_robot_mrlsp_equals_lsp_long(instance):
    check_one_robot_mrlsp_is_lsp(instance)


# ---- (b) PO-UCT against the exact evaluator --------------------------------------------

#: Team and subgoal counts whose trees have a choice only at the root (see the bound).
FORCED = [(1, 1), (1, 2), (2, 1), (2, 2), (3, 1)]

#: Probability, per instance, that the sampling bound may fail (Hoeffding, union bound).
DELTA = 1e-6


@st.composite
def tiny_instances(draw):
    """A finite MR-LSP instance whose only decision is the root's (``FORCED`` sizes)."""
    n, m = draw(st.sampled_from(FORCED))
    prob = draw(st.lists(PROB, min_size=m, max_size=m))
    small = st.one_of(st.integers(0, 20).map(float), st.floats(0.0, 60.0))
    success = draw(st.lists(small, min_size=m, max_size=m))
    explore = draw(st.lists(small, min_size=m, max_size=m))
    goal = np.array(draw(st.lists(small, min_size=m, max_size=m)))
    between = np.zeros((m, m))
    for a, b in itertools.permutations(range(m), 2):
        between[a, b] = draw(small)
    robots = np.array(
        draw(st.lists(st.lists(small, min_size=m, max_size=m), min_size=n, max_size=n))
    )
    seed = draw(st.integers(0, 2**64 - 1))
    return SubgoalProps(prob, success, explore), goal, between, robots, seed


def return_bound(props: SubgoalProps, goal, between, robots) -> float:
    """``U``: an upper bound on every return PO-UCT can sample on a ``FORCED`` instance."""
    success = props.success_cost + goal
    explore = np.minimum(success, props.exploration_cost)
    off_diagonal = between[~np.eye(len(goal), dtype=bool)]
    longest = float(off_diagonal.max()) if off_diagonal.size else 0.0
    return float(robots.max() + 2 * explore.max() + longest + success.max())


def check_po_uct_within_bound(instance, samples: int) -> None:
    props, goal, between, robots, seed = instance
    exact = exact_value(robots, goal, between, props)
    k = len(exact.root_actions)
    u = return_bound(props, goal, between, robots)
    alpha = u * math.sqrt(math.log(2 * k * samples / DELTA) / 2)
    beta = alpha + 2 * u
    exploration = beta / math.sqrt(math.log(samples / k - 1))
    decision = plan(
        robots, goal, between, props, samples=samples, exploration=exploration, seed=seed
    )
    assert decision.root_actions == exact.root_actions
    assert int(decision.visits.sum()) == samples
    # Every tried root action: its mean within tau(visits) of its exact value.
    for visits, value, q in zip(decision.visits, decision.values, exact.values, strict=True):
        if visits:
            assert abs(value - q) <= beta / math.sqrt(visits) + 1e-9, (value, q, visits)
    j = decision.root_actions.index(decision.action)
    n_j = int(decision.visits[j])
    assert n_j >= samples / k - 1  # the most visited, or within one visit of it
    value = float(decision.values[j])
    lower = exact.cost - beta / math.sqrt(n_j)
    upper = exact.cost + exploration * math.sqrt(math.log(samples + 1) / (n_j - 1)) + u / n_j
    assert lower - 1e-9 <= value <= upper + 1e-9, (value, exact.cost, lower, upper)
    # The chosen action is near-optimal by the same argument.
    gap = (beta + exploration * math.sqrt(math.log(samples + 1))) / math.sqrt(n_j - 1)
    assert exact.values[j] <= exact.cost + gap + 1e-9


@FAST
@given(tiny_instances())
def test_po_uct_value_is_within_the_sampling_bound(instance):
    r"""PO-UCT's value of its chosen root action is within a sampling bound of the optimum.

    The bound. On the ``FORCED`` sizes (``n <= 2`` robots and ``m <= 2`` subgoals, or one
    subgoal) every decision node below the root has exactly one joint action (after the
    first reveal the revealing robot must keep a goal subgoal it has progress on and the
    other robot takes the last open one; with one open subgoal every robot takes it), and
    the tree has depth 2. So a sample through root action ``a`` is a deterministic
    function of at most two Bernoulli(``P_S``) draws, whose expectation is the exact
    ``Q(a)``, except for at most 2 samples per action that stop at a child's first visit
    and read the leaf heuristic instead.

    Range. With ``D`` the largest robot distance, ``E = max R_E'``, ``S = max (R_S +
    d_goal)`` and ``B`` the largest distance between subgoals, the first reveal takes at
    most ``D + E``; after a success the goal is reached within ``S`` more (the revealing
    robot's remaining arrival, which only shrinks as time passes); after a failure the
    second reveal takes at most ``B + E`` and the arrival after it at most ``S``. The leaf
    heuristic at a child is at most ``S`` (success child) or ``B + S + E`` (failure
    child). So every sampled return lies in ``[0, U]``, ``U = D + 2E + B + S``.

    Concentration. The exact-continuation returns of an action are i.i.d. in ``[0, U]``;
    by Hoeffding with a union bound over the ``K`` root actions and every visit count
    ``k <= N`` (``N`` samples), with probability ``1 - delta`` every action's mean after
    ``k`` visits is within ``alpha / sqrt(k)`` of ``Q``, ``alpha = U sqrt(ln(2 K N /
    delta) / 2)``; the two heuristic samples move the mean by at most ``2 U / k``. So
    ``|mean_a(k) - Q(a)| <= tau(k) = beta / sqrt(k)``, ``beta = alpha + 2U``.

    Choice. PO-UCT picks edges by ``mean - c sqrt(ln N_t / k)`` (``N_t`` the root's
    visits) and returns an action ``j`` with ``n_j >= N / K - 1`` visits. With ``c =
    beta / sqrt(ln(N / K - 1))`` the bonus ``c sqrt(ln N_t / k)`` is at least ``tau(k)``
    whenever ``N_t >= n_j``, so at ``j``'s last pull its score was at most the optimal
    action's, which is at most ``Q* - tau + tau = V*``. Hence ``mean_j(n_j - 1) <= V* +
    c sqrt(ln(N + 1) / (n_j - 1))``, and the last sample moves it by at most ``U / n_j``:

        ``V* - beta / sqrt(n_j) <= value_j <= V* + c sqrt(ln(N + 1) / (n_j - 1)) + U / n_j``

    and ``Q(j) - V* <= (beta + c sqrt(ln(N + 1))) / sqrt(n_j - 1)``. With ``N = 200,000``,
    ``K <= 2`` and ``delta = 1e-6`` both sides are about ``0.02 U`` (a few cells on values
    of 50-200 cells): loose, but a PO-UCT that backs up a wrong step, swaps the outcomes or
    drops the leaf value is off by far more. The test runs PO-UCT with that ``c``.
    """
    check_po_uct_within_bound(instance, samples=200_000)


@pytest.mark.slow
@LONG
@given(tiny_instances())
def test_po_uct_value_is_within_the_sampling_bound_long(instance):
    check_po_uct_within_bound(instance, samples=400_000)
