"""``benchmarks.diagnostics``: reversals, cells visited and churn on hand-worked traces."""

from __future__ import annotations

import math

import pytest

from benchmarks.diagnostics import EpisodeTrace


def _walk(trace: EpisodeTrace, *steps: dict[str, tuple[float, float]]) -> None:
    for step in steps:
        trace.observe({a: {"pose": (x, y, 0.0)} for a, (x, y) in step.items()})


def test_straight_line_turns_and_reversals():
    trace = EpisodeTrace(1.0)
    # East, east, north (a 90 degree turn), south (back: 180), stay, north (back again).
    _walk(
        trace,
        {"r": (0, 0)},
        {"r": (1, 0)},
        {"r": (2, 0)},
        {"r": (2, 1)},
        {"r": (2, 0)},
        {"r": (2, 0)},
        {"r": (2, 1)},
    )
    assert trace.summary() == {"reversals": 2, "cells_visited": 4, "churn": None}


def test_a_sharp_turn_of_more_than_135_degrees_is_a_reversal():
    angle = math.radians(140)
    trace = EpisodeTrace(0.5)
    _walk(trace, {"r": (0, 0)}, {"r": (1, 0)}, {"r": (1 + math.cos(angle), math.sin(angle))})
    assert trace.summary()["reversals"] == 1
    gentle = EpisodeTrace(0.5)
    angle = math.radians(130)
    _walk(gentle, {"r": (0, 0)}, {"r": (1, 0)}, {"r": (1 + math.cos(angle), math.sin(angle))})
    assert gentle.summary()["reversals"] == 0


def test_robots_are_traced_apart_and_cells_use_the_resolution():
    trace = EpisodeTrace(0.5)
    # robot a walks east and back; robot b stands on a's first cell, then leaves.
    _walk(
        trace,
        {"a": (0.0, 0.0), "b": (0.0, 0.0)},
        {"a": (0.5, 0.0), "b": (0.0, 0.5)},
        {"a": (0.0, 0.0)},  # b is done and no longer observed
    )
    summary = trace.summary()
    assert summary["reversals"] == 1
    assert summary["cells_visited"] == 3  # (0, 0), (0, 1), (1, 0)


class _Planner:
    def __init__(self) -> None:
        self.last_assignment: dict[str, int | None] = {}


def test_churn_counts_changed_targets_per_decision():
    trace = EpisodeTrace(1.0)
    planner = _Planner()
    for targets in (
        {"r0": 1, "r1": 5},
        {"r0": 1, "r1": 5},
        {"r0": 2, "r1": 5},
        {"r0": None, "r1": None},
    ):
        planner.last_assignment = targets
        trace.decide(planner)
    # 3 later decisions per robot = 6; r0 changed twice (1->2, 2->None), r1 once (5->None).
    assert trace.summary()["churn"] == pytest.approx(3 / 6)
    trace.decide(object())  # a planner without targets changes nothing
    assert trace.summary()["churn"] == pytest.approx(3 / 6)


def test_bad_resolution():
    with pytest.raises(ValueError, match="resolution_m"):
        EpisodeTrace(0.0)


def test_runner_records_diagnostics():
    from benchmarks.episode import EpisodeSpec, run_episode

    spec = EpisodeSpec(world="office", planner="optimistic", robots=2, seed=1000, small=True)
    record = run_episode(spec)
    diag = record["diagnostics"]
    assert record["error"] is None and record["steps"] > 0
    assert 1 <= diag["cells_visited"] <= 2 * (record["steps"] + 1)
    assert diag["reversals"] >= 0 and 0.0 <= diag["churn"] <= 1.0
    known = run_episode(
        EpisodeSpec(world="office", planner="known_map", robots=1, seed=1000, small=True)
    )
    assert known["diagnostics"]["churn"] is None


def test_churn_follows_frontier_lineage_when_the_planner_reports_it():
    class Planner:
        last_parents: dict = {}

        def __init__(self):
            self.last_assignment = {}

    planner, trace = Planner(), EpisodeTrace(resolution_m=1.0)
    for target, parents in ((3, {}), (4, {4: (3,)}), (9, {9: (1,)}), (9, {})):
        planner.last_assignment, planner.last_parents = {"robot_0": target}, parents
        trace.decide(planner)
    # 3 -> 4 is 3's successor (no change), 4 -> 9 is a change, 9 -> 9 is not.
    assert trace.summary()["churn"] == pytest.approx(1 / 3)
