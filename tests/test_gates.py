"""The acceptance gates of a leaderboard, on hand-built records whose outcome is worked out."""

from __future__ import annotations

import json

import pytest
from scipy import stats

from benchmarks import gates
from tests.test_leaderboard import _record as leaderboard_record


def _record(world, planner, robots, seed, cost=None, elapsed=None):
    return leaderboard_record(planner, seed, cost, elapsed, robots, world)


KNOWN = [10.0, 20.0, 30.0, 40.0]


def _office(mrlsp, optimistic, lsa, robots=2):
    rows = []
    for seed, known in enumerate(KNOWN):
        rows.append(_record("office", "known_map", robots, seed, known))
        rows.append(_record("office", "mrlsp", robots, seed, mrlsp[seed]))
        rows.append(_record("office", "optimistic", robots, seed, optimistic[seed]))
        rows.append(_record("office", "lsa_lsp", robots, seed, lsa[seed]))
    return rows


def _find(found, name, where):
    (gate,) = [g for g in found if g.name.startswith(name) and g.where.startswith(where)]
    return gate


def test_office_lead_is_measured_against_the_better_baseline_with_paired_tests():
    # Means: MR-LSP 25.5, optimistic 31.0, LSA-LSP 29.75; the lead over LSA-LSP is
    # 1 - 25.5 / 29.75 = 14.3%, and both paired differences are negative on every seed.
    mrlsp = [11.0, 21.0, 31.0, 39.0]
    optimistic = [14.0, 26.0, 37.0, 47.0]
    lsa = [13.0, 24.5, 35.5, 46.0]
    found = gates.evaluate(_office(mrlsp, optimistic, lsa), None)
    lead = _find(found, "MR-LSP >=", "office, 2")
    assert "lead 14.3% over lsa_lsp" in lead.measured
    p_lsa = stats.ttest_rel(mrlsp, lsa)[1]
    assert f"vs lsa_lsp -4.2 m, p {p_lsa:.3g}" in lead.measured
    p_opt = stats.ttest_rel(mrlsp, optimistic)[1]
    assert max(p_lsa, p_opt) < gates.ALPHA and lead.holds is True
    assert _find(found, "LSA-LSP no worse", "office, 2").holds
    # 3 robots were not played: the gate says so instead of holding.
    assert _find(found, "MR-LSP >=", "office, 3").holds is None


def test_a_small_lead_misses_and_lsa_worse_than_optimistic_is_caught():
    mrlsp = [11.0, 21.0, 31.0, 41.0]  # 26.0 against 27.0: a 3.7% lead
    optimistic = [12.0, 22.0, 32.0, 42.0]
    lsa = [13.0, 23.0, 33.0, 43.0]
    found = gates.evaluate(_office(mrlsp, optimistic, lsa), None)
    assert not _find(found, "MR-LSP >=", "office, 2").holds
    assert "lead 3.7% over optimistic" in _find(found, "MR-LSP >=", "office, 2").measured
    worse = _find(found, "LSA-LSP no worse", "office, 2")
    assert not worse.holds and worse.measured == "28.0 vs 27.0 m"


def test_failures_count_at_their_elapsed_cost_in_success_and_tail_gates():
    rows = _office([11.0, 21.0, 31.0, 41.0], [12.0] * 4, [13.0] * 4)
    # Seed 0 of LSA-LSP fails after 45 m: 4.5x its known-map cost of 10 m.
    rows = [r for r in rows if not (r["planner"] == "lsa_lsp" and r["seed"] == 0)]
    rows.append(_record("office", "lsa_lsp", 2, 0, elapsed=45.0))
    found = gates.evaluate(rows, None)
    success = _find(found, "lsa_lsp reaches", "office")
    assert not success.holds and success.measured == "2: 3/4"
    tail = _find(found, "no lsa_lsp episode", "office, 2")
    assert not tail.holds and tail.measured.startswith("1 above 4x (0); worst 4.50x (seed 0)")
    assert _find(found, "no mrlsp episode", "office, 2").holds


def test_maze_ratio_and_one_robot_equality():
    rows = []
    for seed, known in enumerate(KNOWN):
        rows.append(_record("maze", "known_map", 2, seed, known))
        rows.append(_record("maze", "mrlsp", 2, seed, known * 1.06 if seed == 3 else known))
        rows.append(_record("maze", "known_map", 1, seed, known))
        rows.append(_record("maze", "lsa_lsp", 1, seed, known + 1))
        rows.append(_record("maze", "mrlsp", 1, seed, known + (2 if seed == 2 else 1)))
    found = gates.evaluate(rows, None)
    ratio = _find(found, "maze MR-LSP", "maze, 2")
    # (10 + 20 + 30 + 42.4) / 100 = 1.024.
    assert ratio.holds and ratio.measured == "1.0240"
    equal = _find(found, "one-robot", "maze, 1")
    assert not equal.holds and equal.measured == "3/4 seeds equal (differ: 2)"


def test_command_writes_the_table_and_refuses_a_folder_without_results(tmp_path, capsys):
    rows = _office([11.0, 21.0, 31.0, 39.0], [14.0, 26.0, 37.0, 47.0], [13.0, 24.5, 35.5, 46.0])
    (tmp_path / "results.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    out = tmp_path / "GATES.md"
    assert gates.main([str(tmp_path), "--out", str(out)]) == 0
    text = out.read_text()
    assert text == capsys.readouterr().out
    assert "| MR-LSP >= 13% cheaper than the better baseline | office, 2 robots |" in text
    with pytest.raises(SystemExit):
        gates.main([str(tmp_path / "missing")])
    assert "results.jsonl not found" in capsys.readouterr().err


def test_the_paper_column_applies_each_rule_to_the_papers_table():
    # The paper's office means [cells] (its table): 2 robots MR-LSP 145.28, optimistic
    # 167.56, LSA-LSP 161.96, so the lead over the better baseline (LSA-LSP) is
    # 1 - 145.28 / 161.96 = 10.30%; 3 robots: 149.10 against optimistic's 156.25, 4.58%.
    assert gates.paper_lead(2) == "lead 10.3% over lsa_lsp (145.28 vs 161.96 cells): misses"
    assert gates.paper_lead(3) == "lead 4.6% over optimistic (149.10 vs 156.25 cells): misses"
    assert gates.paper_lead(4) == ""  # no such column in the paper
    # With 3 robots the paper's LSA-LSP (158.23) costs more than optimistic (156.25).
    assert gates.paper_no_worse("office", 3, "lsa_lsp", "optimistic").endswith(": misses")
    assert gates.paper_no_worse("maze", 2, "lsa_lsp", "optimistic") == (
        "133.12 vs 144.88 cells: holds"
    )
    assert gates.paper_equal("office").endswith(": holds")  # 159.84 both
    rows = _office([11.0, 21.0, 31.0, 39.0], [14.0, 26.0, 37.0, 47.0], [13.0, 24.5, 35.5, 46.0])
    found = gates.evaluate(rows, None)
    assert _find(found, "MR-LSP >=", "office, 2").paper == gates.paper_lead(2)
    assert _find(found, "lsa_lsp reaches", "office").paper == ""
    text = gates.markdown(found, "here")
    assert "| holds | lead 10.3% over lsa_lsp (145.28 vs 161.96 cells): misses |" in text
    assert "| not reported |" in text
    # The table judges the lead (2 robots) and LSA-LSP against optimistic (2 robots): one miss.
    assert "the paper's table misses 1 of the 2 gates it can be judged on here." in text


def test_seeds_above_tail_counts_strictly_above_the_ratio():
    known = {1: 10.0, 2: 10.0, 3: 10.0, 5: 0.0}
    # Seed 2 is exactly 4x (not above), 4 has no known-map cost, 5's known cost is 0.
    mine = {3: 41.0, 1: 50.0, 2: 40.0, 4: 99.0, 5: 7.0}
    assert gates.seeds_above_tail(mine, known) == [1, 3]
    assert gates.seeds_above_tail({}, known) == []
