"""Leaderboard statistics that count every episode, against hand-worked numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from benchmarks import leaderboard
from benchmarks.report import terminal_table
from benchmarks.stats import (
    cell_stats,
    paired_diffs,
    paper_ratio,
    step_length_m,
    worst_episodes,
)


def _record(planner, seed, cost=None, elapsed=None, robots=2, world="office"):
    return dict(
        world=world,
        planner=planner,
        robots=robots,
        seed=seed,
        success=cost is not None,
        cost_m=cost,
        elapsed_m=cost if cost is not None else elapsed,
        steps=10,
        error=None,
    )


# Three seeds; planner "a" fails seed 2 after 50 m, planner "b" succeeds everywhere.
RECORDS = [
    _record("known_map", 0, 10.0),
    _record("known_map", 1, 20.0),
    _record("known_map", 2, 30.0),
    _record("a", 0, 12.0),
    _record("a", 1, 22.0),
    _record("a", 2, elapsed=50.0),
    _record("b", 0, 30.0),
    _record("b", 1, 21.0),
    _record("b", 2, 33.0),
]


def test_every_episode_statistics():
    a = cell_stats(RECORDS)[("office", "a", 2)]
    assert a.mean_all_m == pytest.approx((12 + 22 + 50) / 3)
    assert a.median_all_m == pytest.approx(22.0)
    assert a.median_cost_m == pytest.approx(17.0)  # successes 12 and 22
    # Every episode: (12 + 22 + 50) / (10 + 20 + 30); successes only: seeds 0 and 1.
    assert a.ratio_all_to_known == pytest.approx(84 / 60)
    assert a.ratio_to_known == pytest.approx(34 / 30)


def test_terminal_table_counts_every_episode():
    table = terminal_table(RECORDS + [_record("a", 0, 11.0, robots=1)])
    lines = table.splitlines()
    assert lines[0].startswith("office, 3 seeds:")
    assert lines[1].split() == ["planner", "1", "robot", "2", "robots"]
    row = {line.split()[0]: line for line in lines[2:]}
    # "a", 2 robots: 2 of 3, mean (12 + 22 + 50) / 3 = 28.0, median 22.0, 84 / 60 = 1.40x.
    assert row["a"].endswith("2/3  28.0 / 22.0  1.40x")
    # "a", 1 robot: no known-map episode with 1 robot, so no ratio.
    assert "1/1  11.0 / 11.0  —" in row["a"]
    assert row["b"].split()[-5:] == ["3/3", "28.0", "/", "30.0", "1.40x"]
    assert row["known_map"].endswith("3/3  20.0 / 20.0  1.00x")


def test_paired_differences_counting_every_episode():
    every = paired_diffs(RECORDS, every_episode=True)
    ab = next(d for d in every if (d.a, d.b) == ("a", "b"))
    diffs = [12 - 30, 22 - 21, 50 - 33]
    assert ab.seeds == 3 and ab.mean_diff_m == pytest.approx(np.mean(diffs))
    lo, hi = stats.t.interval(0.95, 2, loc=np.mean(diffs), scale=stats.sem(diffs))
    assert (ab.ci_low_m, ab.ci_high_m) == (pytest.approx(lo), pytest.approx(hi))
    assert ab.p_value == pytest.approx(stats.ttest_rel([12, 22, 50], [30, 21, 33])[1])
    successes = next(d for d in paired_diffs(RECORDS) if (d.a, d.b) == ("a", "b"))
    assert successes.seeds == 2


def test_worst_episodes_rank_by_ratio_to_the_known_map_cost():
    worst = worst_episodes(RECORDS, count=3)
    ranked = [(e.planner, e.seed, round(e.ratio, 4)) for e in worst]
    # Ratios: b0 3.0, a2 1.667, a0 1.2, a1 1.1, b2 1.1, b1 1.05; the known map is left out.
    assert ranked == [("b", 0, 3.0), ("a", 2, round(50 / 30, 4)), ("a", 0, 1.2)]
    assert [e.success for e in worst] == [True, False, True]
    assert all(e.planner != "known_map" for e in worst_episodes(RECORDS))


def test_page_leads_with_every_episode_tables(tmp_path):
    config = {"small_worlds": False, "env": {"office": {}}, "world_versions": {"office": 2}}
    leaderboard.write_all(tmp_path, RECORDS, config)
    text = (tmp_path / "LEADERBOARD.md").read_text()
    order = [
        "### Cost of every episode",
        "### Ratio to known-map cost, every episode counted",
        "### Paired differences of cost, every episode counted",
        "### Worst episodes",
        "### On successes only",
        "### Paper: mean cost",
    ]
    positions = [text.index(heading) for heading in order]
    assert positions == sorted(positions)
    assert "Worlds: office generator 2" in text
    assert "`mrlsp-bench --video office b 2 0`" in text
    se = np.std([12, 22, 50], ddof=1) / math.sqrt(3)
    assert f"| a | 28.00 +- {se:.2f}" in text and "median 22.00" in text  # every episode
    csv_lines = (tmp_path / "paired.csv").read_text().splitlines()
    assert csv_lines[0].endswith(",counted")
    assert sum(line.endswith(",every") for line in csv_lines) == 3
    header = (tmp_path / "leaderboard.csv").read_text().splitlines()[0]
    assert header.endswith("median_cost_all_m,median_cost_m,ratio_all_to_known")
    assert not math.isnan(cell_stats(RECORDS)[("office", "b", 2)].ratio_all_to_known)


def test_a_results_folder_of_other_worlds_is_refused(tmp_path, monkeypatch):
    import json

    from benchmarks import run as bench
    from benchmarks.records import check_config
    from mrlsp_env import maps

    config = bench.run_config(bench.parse_settings([]))
    assert config["world_versions"] == dict(maps.GENERATOR_VERSIONS)
    check_config(tmp_path, config)
    check_config(tmp_path, config)  # the same settings resume
    # A folder written before versions were recorded holds generator-1 worlds.
    stored = {k: v for k, v in config.items() if k != "world_versions"}
    (tmp_path / "config.json").write_text(json.dumps(stored))
    monkeypatch.setitem(maps.GENERATOR_VERSIONS, "office", 2)
    with pytest.raises(ValueError, match="office worlds of generator version 1.*never mixed"):
        check_config(tmp_path, bench.run_config(bench.parse_settings([])))
    assert json.loads((tmp_path / "config.json").read_text()) == stored


def test_leaderboard_statistics():
    rs = []
    for seed, (a, b, known) in enumerate([(10.0, 12.0, 8.0), (14.0, 15.0, 10.0), (9.0, 13.0, 9.0)]):
        for planner, cost in (("a", a), ("b", b), ("known_map", known)):
            rs.append(
                dict(
                    world="office",
                    planner=planner,
                    robots=2,
                    seed=seed,
                    success=True,
                    cost_m=cost,
                    error=None,
                )
            )
    rs.append(
        dict(world="office", planner="a", robots=2, seed=9, success=False, cost_m=None, error=None)
    )
    cells = cell_stats(rs)
    a = cells[("office", "a", 2)]
    assert (a.episodes, a.successes) == (4, 3)
    assert a.mean_cost_m == pytest.approx(11.0)
    assert a.se_cost_m == pytest.approx(np.std([10, 14, 9], ddof=1) / math.sqrt(3))
    assert a.ratio_to_known == pytest.approx(33 / 27)
    diff = next(d for d in paired_diffs(rs) if (d.a, d.b) == ("a", "b"))
    assert diff.seeds == 3 and diff.mean_diff_m == pytest.approx(-7 / 3)
    lo, hi = stats.t.interval(0.95, 2, loc=-7 / 3, scale=stats.sem([-2, -1, -4]))
    assert (diff.ci_low_m, diff.ci_high_m) == (pytest.approx(lo), pytest.approx(hi))
    assert paper_ratio("office", "mrlsp", 2) == pytest.approx(145.28 / 129.48)
    # Counting failures: the failed seed 9 (no elapsed_m: an old record) costs its steps.
    rs[-1]["steps"] = 10
    step_m = step_length_m("office", {"small_worlds": False})
    assert step_m == pytest.approx(1.8 * 0.5)
    a = cell_stats(rs, {"small_worlds": False})[("office", "a", 2)]
    assert a.mean_all_m == pytest.approx((10 + 14 + 9 + 10 * step_m) / 4)
    rs[-1]["elapsed_m"] = 7.0
    a = cell_stats(rs)[("office", "a", 2)]
    assert a.mean_all_m == pytest.approx((10 + 14 + 9 + 7) / 4)
    assert a.ci_all_low_m < a.mean_all_m < a.ci_all_high_m


def test_unknown_planner_renders_with_dashes_for_paper_columns(tmp_path):
    rs = [
        dict(world="maze", planner=p, robots=n, seed=s, success=True, cost_m=c + s, error=None)
        for p, c in (("rl", 30.0), ("known_map", 20.0), ("mrlsp", 25.0))
        for n in (1, 2)
        for s in (0, 1)
    ]
    config = {"small_worlds": True, "env": {}}
    leaderboard.write_all(tmp_path, rs, config)
    text = (tmp_path / "LEADERBOARD.md").read_text()
    rl_rows = [line for line in text.splitlines() if line.startswith("| rl |")]
    assert any(row.endswith("| — | — |") for row in rl_rows), rl_rows  # paper costs
    assert any(" / — " in row for row in rl_rows), rl_rows  # paper ratios
    csv = (tmp_path / "leaderboard.csv").read_text()
    assert "maze,rl,1,2,2,0,1.000000" in csv
    assert (tmp_path / "cost_vs_robots_maze.png").stat().st_size > 0


def test_plot_files_of_variants_with_paths_stay_in_the_folder():
    from benchmarks.plots import plot_names
    from benchmarks.stats import cell_stats

    records = [
        {
            "world": "office",
            "planner": p,
            "robots": 1,
            "seed": 2000,
            "success": True,
            "cost_m": 1.0,
            "elapsed_m": 1.0,
            "error": None,
        }
        for p in ("lsa_lsp[weights='data/net.pt']", "optimistic")
    ]
    scatters, _ = plot_names(cell_stats(records))
    assert [f for *_, f in scatters] == [
        "scatter_office_lsa_lsp[weights='data_net.pt']_vs_optimistic.png"
    ]
