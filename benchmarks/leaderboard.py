"""Leaderboard tables, paired statistics and plots from a run's ``results.jsonl``.

Run::

    python -m benchmarks.leaderboard benchmarks/results/leaderboard

to rebuild the files of a results folder (``benchmarks.run`` does this after its
episodes); a rebuild keeps the run's command, commit, machine and wall time in
``run_info.json`` and ``TIMING.md``.

``LEADERBOARD.md``, ``leaderboard.csv``, ``paired.csv`` and the plots are a pure
function of ``results.jsonl`` and ``config.json``: the same results give
byte-identical files. What measures time or names the machine (planner time per step,
episodes per minute, command, commit, machine) goes to ``TIMING.md`` and
``run_info.json`` instead.

Tables follow the paper's (DESIGN.md section 8): per world, rows are planners and
columns team sizes. The headline tables count every episode: a failed episode
(including one whose planner raised) is charged the cost elapsed when it ended (the
record's ``elapsed_m``: steps x step length; for records written before that field,
``steps`` x the step length of ``config.json``'s env settings), with mean, median and
success rate, the ratio of total cost to the known-map planner's on the same seeds, and
paired differences over every seed both planners played. A worst-episodes table lists,
per team size, the episodes with the highest cost over the known-map cost of their seed,
with the command that records each one's video. The same statistics over successful
episodes only follow as a secondary view. Plots: per world, mean cost versus team size
(``cost_vs_robots_WORLD.png``) and, per pair of planners, cost of one against the other
per seed (``scatter_WORLD_A_vs_B.png``). Planners without paper numbers (e.g. the RL
baseline) show "—" in the paper columns.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import io
import itertools
import json
import math
import os
import platform
import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from mrlsp_env.io import atomic_write_bytes, atomic_write_json, atomic_write_text

#: Paper's mean cost per episode [grid cells] (DESIGN.md section 8), by world, then
#: planner name in ``agents.registry``, then team size.
PAPER_COST_CELLS: dict[str, dict[str, dict[int, float]]] = {
    "maze": {
        "optimistic": {1: 207.50, 2: 144.88, 3: 144.44},
        "lsa_lsp": {1: 162.46, 2: 133.12, 3: 132.66},
        "mrlsp": {1: 162.46, 2: 134.22, 3: 132.30},
        "known_map": {1: 130.55, 2: 130.55, 3: 130.55},
    },
    "office": {
        "optimistic": {1: 206.90, 2: 167.56, 3: 156.25},
        "lsa_lsp": {1: 159.84, 2: 161.96, 3: 158.23},
        "mrlsp": {1: 159.84, 2: 145.28, 3: 149.10},
        "known_map": {1: 129.48, 2: 129.48, 3: 129.48},
    },
}
#: Other names the learned planners may be registered under.
PAPER_ALIASES: dict[str, str] = {"mr_lsp": "mrlsp", "lsalsp": "lsa_lsp", "lsa-lsp": "lsa_lsp"}
KNOWN_MAP = "known_map"
CONFIDENCE = 0.95
#: Rows of each world and team size in the worst-episodes table.
WORST_EPISODES = 5
#: What a missing number shows as in the Markdown tables.
MISSING = "—"


def step_length_m(world: str, config: Mapping[str, Any] | None = None) -> float:
    """Length of one move [m] in ``world`` under the run settings ``config``.

    Args:
        world: World kind (``office`` or ``maze``).
        config: The run's ``config.json`` (``small_worlds`` and per-world ``env``
            keyword arguments); ``None`` means full-size worlds with default settings.

    Returns:
        ``step_cells`` (the env setting, else its default) x the world's resolution.
    """
    from mrlsp_env.envs.config import NavConfig
    from mrlsp_env.worlds import spec

    config = config or {}
    env = (config.get("env") or {}).get(world, {})
    step_cells = float(env.get("step_cells", NavConfig().step_cells))
    world_config = spec(world).config(small=bool(config.get("small_worlds")))
    return step_cells * float(world_config.resolution_m)


def elapsed_cost_m(record: Mapping[str, Any], step_m: float) -> float:
    """Cost of an episode counting failures [m]: ``cost_m`` on success, else elapsed.

    Uses the record's ``elapsed_m`` when it has one, else ``steps x step_m``.
    """
    if _succeeded(record):
        return float(record["cost_m"])
    if record.get("elapsed_m") is not None:
        return float(record["elapsed_m"])
    return float(record.get("steps") or 0) * step_m


def _succeeded(record: Mapping[str, Any]) -> bool:
    return bool(record["success"]) and record["cost_m"] is not None and record["error"] is None


@dataclass(frozen=True)
class CellStats:
    """Statistics of one (world, planner, team size) cell.

    Attributes:
        episodes: Episodes recorded.
        successes: Episodes that reached the goal.
        errors: Episodes whose planner or env raised.
        mean_cost_m: Mean cost of the successful episodes [m] (``nan`` if none).
        se_cost_m: Standard error of that mean [m] (``nan`` below 2 successes).
        ci_low_m: Lower end of its 95% t confidence interval [m].
        ci_high_m: Upper end [m].
        ratio_to_known: Mean cost over the known-map planner's mean cost on the seeds
            where both succeeded (``nan`` without known-map results).
        mean_all_m: Mean cost counting failures at their elapsed cost [m], over every
            episode (:func:`elapsed_cost_m`).
        se_all_m: Its standard error [m].
        ci_all_low_m: Lower end of its 95% t confidence interval [m].
        ci_all_high_m: Upper end [m].
        median_all_m: Median cost counting failures [m], over every episode.
        median_cost_m: Median cost of the successful episodes [m].
        ratio_all_to_known: Total cost counting failures over the known-map planner's
            total on the seeds both played (``nan`` without known-map results).
    """

    episodes: int
    successes: int
    errors: int
    mean_cost_m: float
    se_cost_m: float
    ci_low_m: float
    ci_high_m: float
    ratio_to_known: float
    mean_all_m: float = math.nan
    se_all_m: float = math.nan
    ci_all_low_m: float = math.nan
    ci_all_high_m: float = math.nan
    median_all_m: float = math.nan
    median_cost_m: float = math.nan
    ratio_all_to_known: float = math.nan

    @property
    def success_rate(self) -> float:
        """Successes over episodes."""
        return self.successes / self.episodes if self.episodes else math.nan


@dataclass(frozen=True)
class PairedDiff:
    """Paired difference of cost, planner ``a`` minus planner ``b``, on shared seeds.

    Attributes:
        world: World kind.
        robots: Team size.
        a: First planner.
        b: Second planner.
        seeds: Seeds where both succeeded.
        mean_diff_m: Mean of ``cost_a - cost_b`` [m].
        ci_low_m: Lower end of the 95% t confidence interval [m].
        ci_high_m: Upper end [m].
        p_value: Two-sided paired t-test p value (``nan`` when undefined).
    """

    world: str
    robots: int
    a: str
    b: str
    seeds: int
    mean_diff_m: float
    ci_low_m: float
    ci_high_m: float
    p_value: float


def _mean_ci(values: Sequence[float]) -> tuple[float, float, float, float]:
    """Mean, standard error and 95% t interval of ``values`` (``nan`` where undefined)."""
    n = len(values)
    if n == 0:
        return math.nan, math.nan, math.nan, math.nan
    mean = math.fsum(values) / n
    if n < 2:
        return mean, math.nan, math.nan, math.nan
    var = math.fsum((v - mean) ** 2 for v in values) / (n - 1)
    se = math.sqrt(var / n)
    half = float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1)) * se
    return mean, se, mean - half, mean + half


def _costs(records: Iterable[Mapping[str, Any]]) -> dict[tuple[str, str, int], dict[int, float]]:
    """``(world, planner, robots) -> {seed: cost_m}`` of the successful episodes."""
    out: dict[tuple[str, str, int], dict[int, float]] = {}
    for r in records:
        key = (r["world"], r["planner"], int(r["robots"]))
        costs = out.setdefault(key, {})
        if _succeeded(r):
            costs[int(r["seed"])] = float(r["cost_m"])
    return out


def cell_stats(
    records: Sequence[Mapping[str, Any]], config: Mapping[str, Any] | None = None
) -> dict[tuple[str, str, int], CellStats]:
    """Statistics of every (world, planner, robots) cell present in ``records``.

    Args:
        records: Episode records.
        config: The run's ``config.json``, for the step length of records without
            ``elapsed_m`` (see :func:`step_length_m`).
    """
    costs = _costs(records)
    elapsed = _elapsed_costs(records, config)
    counts: dict[tuple[str, str, int], list[int]] = {}
    for r in records:
        key = (r["world"], r["planner"], int(r["robots"]))
        c = counts.setdefault(key, [0, 0, 0])
        c[0] += 1
        c[1] += int(bool(r["success"]) and r["error"] is None)
        c[2] += int(r["error"] is not None)
    out = {}
    for key in sorted(counts):
        world, _, robots = key
        by_seed = costs[key]
        values = [by_seed[s] for s in sorted(by_seed)]
        mean, se, lo, hi = _mean_ci(values)
        known = costs.get((world, KNOWN_MAP, robots), {})
        shared = sorted(set(by_seed) & set(known))
        ratio = (
            math.fsum(by_seed[s] for s in shared) / math.fsum(known[s] for s in shared)
            if shared and math.fsum(known[s] for s in shared) > 0
            else math.nan
        )
        episodes, successes, errors = counts[key]
        every = elapsed[key]
        all_values = [every[s] for s in sorted(every)]
        all_mean, all_se, all_lo, all_hi = _mean_ci(all_values)
        known_all = elapsed.get((world, KNOWN_MAP, robots), {})
        both = sorted(set(every) & set(known_all))
        known_total = math.fsum(known_all[s] for s in both)
        ratio_all = (
            math.fsum(every[s] for s in both) / known_total
            if both and known_total > 0
            else math.nan
        )
        out[key] = CellStats(
            episodes,
            successes,
            errors,
            mean,
            se,
            lo,
            hi,
            ratio,
            all_mean,
            all_se,
            all_lo,
            all_hi,
            _median(all_values),
            _median(values),
            ratio_all,
        )
    return out


def _median(values: Sequence[float]) -> float:
    return float(np.median(values)) if len(values) else math.nan


def _elapsed_costs(
    records: Iterable[Mapping[str, Any]], config: Mapping[str, Any] | None = None
) -> dict[tuple[str, str, int], dict[int, float]]:
    """``(world, planner, robots) -> {seed: cost counting failures}`` of every episode."""
    out: dict[tuple[str, str, int], dict[int, float]] = {}
    steps_m: dict[str, float] = {}
    for r in records:
        if not _succeeded(r) and r.get("elapsed_m") is None and r["world"] not in steps_m:
            steps_m[r["world"]] = step_length_m(r["world"], config)
        key = (r["world"], r["planner"], int(r["robots"]))
        out.setdefault(key, {})[int(r["seed"])] = elapsed_cost_m(
            r, steps_m.get(r["world"], math.nan)
        )
    return out


def paired_diffs(
    records: Sequence[Mapping[str, Any]],
    every_episode: bool = False,
    config: Mapping[str, Any] | None = None,
) -> list[PairedDiff]:
    """Paired cost differences of every pair of planners, per world and team size.

    Args:
        records: Episode records.
        every_episode: Compare every seed both planners played, a failed episode
            charged its elapsed cost (:func:`elapsed_cost_m`); by default only the
            seeds where both succeeded.
        config: The run's ``config.json``, for the step length of old records.
    """
    costs = _elapsed_costs(records, config) if every_episode else _costs(records)
    out = []
    groups = sorted({(w, r) for w, _, r in costs})
    for world, robots in groups:
        names = sorted(p for w, p, r in costs if (w, r) == (world, robots))
        for a, b in itertools.combinations(names, 2):
            ca, cb = costs[(world, a, robots)], costs[(world, b, robots)]
            seeds = sorted(set(ca) & set(cb))
            diffs = [ca[s] - cb[s] for s in seeds]
            mean, se, lo, hi = _mean_ci(diffs)
            # Differences equal up to rounding have no spread to test (a t test of them
            # would only measure floating-point noise).
            spread = len(diffs) >= 2 and se > 1e-9 * max(1.0, *map(abs, diffs))
            if spread:
                p_value = float(stats.ttest_rel([ca[s] for s in seeds], [cb[s] for s in seeds])[1])
            elif len(diffs) >= 2:  # identical differences: the interval is a point
                lo = hi = mean
                p_value = math.nan
            else:
                p_value = math.nan
            out.append(PairedDiff(world, robots, a, b, len(seeds), mean, lo, hi, p_value))
    return out


def paper_cost(world: str, planner: str, robots: int) -> float:
    """The paper's mean cost [grid cells] for this cell, or ``nan`` if it has none."""
    name = PAPER_ALIASES.get(planner, planner)
    return PAPER_COST_CELLS.get(world, {}).get(name, {}).get(robots, math.nan)


def paper_ratio(world: str, planner: str, robots: int) -> float:
    """The paper's cost over its known-map cost, or ``nan``."""
    known = paper_cost(world, KNOWN_MAP, robots)
    return paper_cost(world, planner, robots) / known


# ---- formatting -----------------------------------------------------------------------


def fmt(value: float, digits: int = 2) -> str:
    """``value`` with ``digits`` decimals, or :data:`MISSING` for ``nan``."""
    return MISSING if math.isnan(value) else f"{value:.{digits}f}"


def robots_label(n: int) -> str:
    """``1 robot``, ``2 robots``, ..."""
    return f"{n} robot{'s' if n != 1 else ''}"


def mean_text(mean: float, se: float, lo: float, hi: float) -> str:
    """``mean +- se (lo to hi)``, or the mean alone below 2 values."""
    if math.isnan(se):  # fewer than 2 values: no spread to show
        return fmt(mean)
    return f"{fmt(mean)} +- {fmt(se)} ({fmt(lo)} to {fmt(hi)})"


def _cost_text(c: CellStats) -> str:
    mean = mean_text(c.mean_cost_m, c.se_cost_m, c.ci_low_m, c.ci_high_m)
    return f"{mean}; median {fmt(c.median_cost_m)}"


def success_text(c: CellStats) -> str:
    """``successes/episodes (rate%)``, and the errors if any."""
    return f"{c.successes}/{c.episodes} ({100 * c.success_rate:.0f}%)" + (
        f", {c.errors} errors" if c.errors else ""
    )


def _cost_all_text(c: CellStats) -> str:
    mean = mean_text(c.mean_all_m, c.se_all_m, c.ci_all_low_m, c.ci_all_high_m)
    return f"{mean}; median {fmt(c.median_all_m)}; {100 * c.success_rate:.0f}% success"


def _ratio_text(
    cells: Mapping[tuple[str, str, int], CellStats],
    world: str,
    planner: str,
    robots: int,
    every_episode: bool = False,
) -> str:
    cell = cells.get((world, planner, robots))
    if cell is None:
        ours = MISSING
    else:
        ours = fmt(cell.ratio_all_to_known if every_episode else cell.ratio_to_known, 3)
    return f"{ours} / {fmt(paper_ratio(world, planner, robots), 3)}"


def md_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """A Markdown table, the first column left-aligned and the others right-aligned."""
    lines = ["| " + " | ".join(header) + " |", "|---" + "|---:" * (len(header) - 1) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def terminal_table(
    records: Sequence[Mapping[str, Any]], config: Mapping[str, Any] | None = None
) -> str:
    """A compact plain-text table of every cell, for the terminal.

    Per world, one row per planner and one column per team size:
    ``successes/episodes  mean / median [m]  ratio to known map``, where the costs and
    the ratio count every episode (a failure at its elapsed cost, as in the headline
    tables of ``LEADERBOARD.md``).
    """
    cells = cell_stats(records, config)
    blocks = []
    for world in sorted({w for w, _, _ in cells}):
        seeds = len({int(r["seed"]) for r in records if r["world"] == world})
        planners = sorted({p for w, p, _ in cells if w == world})
        robots = sorted({r for w, _, r in cells if w == world})
        rows = [["planner", *(robots_label(r) for r in robots)]]
        for planner in planners:
            row = [planner]
            for r in robots:
                c = cells.get((world, planner, r))
                row.append(
                    MISSING
                    if c is None
                    else f"{c.successes}/{c.episodes}  {fmt(c.mean_all_m, 1)} /"
                    f" {fmt(c.median_all_m, 1)}  {fmt(c.ratio_all_to_known, 2)}"
                    + ("" if math.isnan(c.ratio_all_to_known) else "x")
                    + (f"  {c.errors} errors" if c.errors else "")
                )
            rows.append(row)
        widths = [max(len(row[k]) for row in rows) for k in range(len(rows[0]))]
        lines = [
            f"{world}, {seeds} seed{'s' if seeds != 1 else ''}:"
            " successes/episodes, mean / median cost [m]"
            " and ratio to known map, every episode counted (a failure at its elapsed cost)"
        ]
        for row in rows:
            cols = [
                row[0].ljust(widths[0]),
                *(v.rjust(w) for v, w in zip(row[1:], widths[1:], strict=True)),
            ]
            lines.append("  ".join(cols).rstrip())
        blocks.append("\n".join(lines))
    return "\n\n".join(blocks)


MAZE_PAPER_NOTE = (
    "Note: the paper's maze known-map mean (130.55 cells) is inconsistent with the"
    " reference maze generator's maps: their midpoint-to-goal path averages about 75 cells"
    " (74.9 over seeds 2000-2099, `benchmarks/results/worlds.md`), and no unit or"
    " resolution factor explains both it and the office figure. The maze ratios above"
    " rest on that number, so read them with care."
)
"""Printed under the maze's ratio table (issue 14)."""


@dataclass(frozen=True)
class WorstEpisode:
    """An episode among the most expensive relative to the known-map cost of its seed.

    Attributes:
        world: World kind.
        robots: Team size.
        planner: Planner name.
        seed: World seed.
        cost_m: Cost counting failures [m] (:func:`elapsed_cost_m`).
        known_m: The known-map planner's cost on the same seed [m].
        success: Whether the episode reached the goal.
    """

    world: str
    robots: int
    planner: str
    seed: int
    cost_m: float
    known_m: float
    success: bool

    @property
    def ratio(self) -> float:
        """Cost over the known-map cost."""
        return self.cost_m / self.known_m if self.known_m > 0 else math.inf


def worst_episodes(
    records: Sequence[Mapping[str, Any]],
    config: Mapping[str, Any] | None = None,
    count: int = WORST_EPISODES,
) -> list[WorstEpisode]:
    """Per world and team size, the ``count`` episodes with the highest cost ratio.

    The ratio divides an episode's cost counting failures by the known-map planner's
    cost on the same seed; episodes of seeds without a known-map record are left out.
    Ties go to the planner name, then the seed.
    """
    elapsed = _elapsed_costs(records, config)
    succeeded = {
        (r["world"], r["planner"], int(r["robots"]), int(r["seed"])): _succeeded(r) for r in records
    }
    found: dict[tuple[str, int], list[WorstEpisode]] = {}
    for (world, planner, robots), by_seed in sorted(elapsed.items()):
        if planner == KNOWN_MAP:
            continue
        known = elapsed.get((world, KNOWN_MAP, robots), {})
        for seed, cost in by_seed.items():
            if seed in known:
                success = succeeded[(world, planner, robots, seed)]
                found.setdefault((world, robots), []).append(
                    WorstEpisode(world, robots, planner, seed, cost, known[seed], success)
                )
    out = []
    for key in sorted(found):
        ranked = sorted(found[key], key=lambda e: (-e.ratio, e.planner, e.seed))
        out += ranked[:count]
    return out


@dataclass(frozen=True)
class Tables:
    """Everything a leaderboard page shows, computed once from the records.

    Attributes:
        cells: :func:`cell_stats`.
        diffs: :func:`paired_diffs` on the seeds where both planners succeeded.
        diffs_all: :func:`paired_diffs` over every episode.
        worst: :func:`worst_episodes`.
    """

    cells: dict[tuple[str, str, int], CellStats]
    diffs: list[PairedDiff]
    diffs_all: list[PairedDiff]
    worst: list[WorstEpisode]


def tables(records: Sequence[Mapping[str, Any]], config: Mapping[str, Any] | None) -> Tables:
    """The :class:`Tables` of ``records`` under the run settings ``config``."""
    return Tables(
        cell_stats(records, config),
        paired_diffs(records),
        paired_diffs(records, every_episode=True, config=config),
        worst_episodes(records, config),
    )


def _diff_table(diffs: Sequence[PairedDiff]) -> list[str]:
    if not diffs:
        return ["Only one planner ran: no pairs."]
    return md_table(
        ["robots", "A", "B", "seeds", "mean A - B", "95% CI", "p (paired t)"],
        (
            [
                str(d.robots),
                d.a,
                d.b,
                str(d.seeds),
                fmt(d.mean_diff_m),
                f"{fmt(d.ci_low_m)} to {fmt(d.ci_high_m)}",
                fmt(d.p_value, 4),
            ]
            for d in diffs
        ),
    )


def markdown(
    board: Tables,
    config: Mapping[str, Any],
    plots: Sequence[str],
    team_plots: Mapping[str, str] | None = None,
    link_prefix: str = "",
) -> str:
    """``LEADERBOARD.md``: per world, tables that count every episode, then the rest.

    Per world: cost counting failures (mean and median) with the success rate, the ratio
    to the known-map cost and paired differences counting every episode, the worst
    episodes, then the same statistics on successful episodes only, and the paper's
    costs.

    Args:
        board: :func:`tables` of the records.
        config: The run's ``config.json``.
        plots: File names of the scatter plots.
        team_plots: World -> file name of its cost-versus-team-size plot.
        link_prefix: Put before every link (for a copy of the page in another folder).
    """
    cells, diffs, diffs_all, worst = board.cells, board.diffs, board.diffs_all, board.worst
    team_plots = team_plots or {}
    small = bool(config.get("small_worlds"))
    lines = [
        "# Leaderboard",
        "",
        f"Settings (`config.json`): `{json.dumps(config, sort_keys=True)}`.",
        "",
        "Every episode counts in the headline tables: a failed episode (a timeout, or a"
        " planner that raised) is charged the cost elapsed when it ended (steps x step"
        " length), the ratio to known map divides a planner's total cost so counted by the"
        " known-map planner's on the same seeds, and the paired differences compare every"
        " seed both planners played. Means come with their standard error and 95% t"
        " confidence interval, medians beside them. The same statistics over successful"
        " episodes only follow, as a secondary view. The paper's costs (DESIGN.md section"
        " 8, 100 test maps) are in grid cells, so compare the ratios to known map, not the"
        " costs."
        + (
            " These are the small test-size worlds: the paper's numbers are for the"
            " full-size worlds and are shown for reference only."
            if small
            else ""
        ),
        "",
        "Planner time per step, episodes per minute, command, commit and machine:"
        " `TIMING.md` and `run_info.json`.",
    ]
    worlds = sorted({w for w, _, _ in cells})
    if worlds:
        # Folders written before versions were recorded hold generator-1 worlds.
        versions = config.get("world_versions", {})
        played = ", ".join(f"{w} generator {versions.get(w, 1)}" for w in worlds)
        lines += [
            "",
            f"Worlds: {played} (`mrlsp_env.maps.GENERATOR_VERSIONS`); every record of a"
            " world comes from that one generator version.",
        ]
    for world in worlds:
        planners = sorted({p for w, p, _ in cells if w == world})
        robots = sorted({r for w, _, r in cells if w == world})
        header = ["planner", *(robots_label(r) for r in robots)]

        def row(planner: str, fmt: Any, world: str = world, robots: list = robots) -> list[str]:
            return [
                planner,
                *(
                    fmt(cells[(world, planner, r)]) if (world, planner, r) in cells else MISSING
                    for r in robots
                ),
            ]

        lines += [
            "",
            f"## {world}",
            "",
            "### Cost of every episode [m]: mean +- standard error (95% CI); median; success",
            "",
        ]
        lines += md_table(header, (row(p, _cost_all_text) for p in planners))
        if world in team_plots:
            name = team_plots[world]
            lines += ["", f"Mean cost versus team size: [{name}]({link_prefix}{name})"]
        lines += ["", "### Ratio to known-map cost, every episode counted (ours / paper)", ""]
        lines += md_table(
            header,
            ([p, *(_ratio_text(cells, world, p, r, True) for r in robots)] for p in planners),
        )
        if world == "maze":
            lines += ["", MAZE_PAPER_NOTE]
        lines += ["", "### Paired differences of cost, every episode counted, A - B [m]", ""]
        lines += _diff_table([d for d in diffs_all if d.world == world])
        mine = [e for e in worst if e.world == world]
        lines += [
            "",
            "### Worst episodes (cost counting failures over the known-map cost of the seed)",
            "",
        ]
        if mine:
            lines += md_table(
                [
                    "robots",
                    "planner",
                    "seed",
                    "cost [m]",
                    "known map [m]",
                    "ratio",
                    "success",
                    "video (made on demand)",
                ],
                (
                    [
                        str(e.robots),
                        e.planner,
                        str(e.seed),
                        fmt(e.cost_m),
                        fmt(e.known_m),
                        fmt(e.ratio),
                        "yes" if e.success else "no",
                        f"`mrlsp-bench --video {e.world} {e.planner} {e.robots} {e.seed}`",
                    ]
                    for e in mine
                ),
            )
        else:
            lines.append("No episodes beside the known-map planner's.")
        lines += [
            "",
            "### On successes only",
            "",
            "#### Mean cost [m] +- standard error (95% CI); median",
            "",
        ]
        lines += md_table(header, (row(p, _cost_text) for p in planners))
        lines += ["", "#### Success rate", ""]
        lines += md_table(header, (row(p, success_text) for p in planners))
        lines += [
            "",
            "#### Ratio to known-map cost on seeds where both succeeded (ours / paper)",
            "",
        ]
        lines += md_table(
            header,
            ([p, *(_ratio_text(cells, world, p, r) for r in robots)] for p in planners),
        )
        lines += ["", "#### Paired differences of cost, A - B [m] (seeds where both succeeded)", ""]
        lines += _diff_table([d for d in diffs if d.world == world])
        lines += ["", "### Paper: mean cost [grid cells]", ""]
        lines += md_table(
            header, ([p, *(fmt(paper_cost(world, p, r)) for r in robots)] for p in planners)
        )
    if plots:
        lines += ["", "## Scatter plots (cost of A vs cost of B per seed)", ""]
        lines += [f"- [{name}]({link_prefix}{name})" for name in plots]
    return "\n".join(lines) + "\n"


def _csv_line(fields: Sequence[Any]) -> str:
    """One CSV line, quoted where needed (sweep variants have commas in their names)."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="").writerow(fields)
    return buf.getvalue()


def csv_text(cells: Mapping[tuple[str, str, int], CellStats]) -> str:
    """``leaderboard.csv``: one row per (world, planner, robots)."""
    header = (
        "world,planner,robots,episodes,successes,errors,success_rate,mean_cost_m,se_cost_m,"
        "ci95_low_m,ci95_high_m,ratio_to_known,paper_cost_cells,paper_ratio_to_known,"
        "mean_cost_all_m,se_cost_all_m,ci95_all_low_m,ci95_all_high_m,median_cost_all_m,"
        "median_cost_m,ratio_all_to_known"
    )
    lines = [header]
    for (world, planner, robots), c in sorted(cells.items()):
        values = [
            c.success_rate,
            c.mean_cost_m,
            c.se_cost_m,
            c.ci_low_m,
            c.ci_high_m,
            c.ratio_to_known,
            paper_cost(world, planner, robots),
            paper_ratio(world, planner, robots),
            c.mean_all_m,
            c.se_all_m,
            c.ci_all_low_m,
            c.ci_all_high_m,
            c.median_all_m,
            c.median_cost_m,
            c.ratio_all_to_known,
        ]
        lines.append(
            _csv_line(
                [world, planner, robots, c.episodes, c.successes, c.errors]
                + ["" if math.isnan(v) else f"{v:.6f}" for v in values]
            )
        )
    return "\n".join(lines) + "\n"


def paired_csv_text(diffs: Sequence[PairedDiff], diffs_all: Sequence[PairedDiff] = ()) -> str:
    """``paired.csv``: one row per (world, robots, planner pair) and way of counting.

    ``counted`` is ``successes`` (seeds where both succeeded, ``diffs``) or ``every``
    (every seed both played, failures at their elapsed cost, ``diffs_all``).
    """
    lines = ["world,robots,a,b,seeds,mean_diff_m,ci95_low_m,ci95_high_m,p_value,counted"]
    for counted, group in (("successes", diffs), ("every", diffs_all)):
        for d in group:
            values = [d.mean_diff_m, d.ci_low_m, d.ci_high_m, d.p_value]
            lines.append(
                _csv_line(
                    [d.world, d.robots, d.a, d.b, d.seeds]
                    + ["" if math.isnan(v) else f"{v:.6f}" for v in values]
                    + [counted]
                )
            )
    return "\n".join(lines) + "\n"


def scatter_png(records: Sequence[Mapping[str, Any]], world: str, a: str, b: str) -> bytes:
    """Paper-style scatter: cost of ``a`` vs cost of ``b`` per seed, one panel per team."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    costs = _costs(records)
    robots = sorted({r for w, p, r in costs if w == world and p in (a, b)})
    fig, axes = plt.subplots(1, len(robots), figsize=(4 * len(robots), 4), squeeze=False)
    for ax, n in zip(axes[0], robots, strict=True):
        ca, cb = costs.get((world, a, n), {}), costs.get((world, b, n), {})
        seeds = sorted(set(ca) & set(cb))
        x, y = [cb[s] for s in seeds], [ca[s] for s in seeds]
        ax.scatter(x, y, s=12, alpha=0.7)
        top = max([*x, *y, 1.0]) * 1.05
        ax.plot([0, top], [0, top], color="black", linewidth=0.8)
        ax.set_xlim(0, top)
        ax.set_ylim(0, top)
        ax.set_aspect("equal")
        ax.set_xlabel(f"{b} cost [m]")
        ax.set_ylabel(f"{a} cost [m]")
        title = f"{world}, {robots_label(n)}\n{len(seeds)} seeds where both succeeded"
        ax.set_title(title, fontsize=10)
    return _png(fig)


def _png(fig: Any) -> bytes:
    """The figure as PNG bytes, closed; no metadata, so the same data give the same bytes."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def errorbar_plot(
    lines: Mapping[str, Sequence[tuple[float, CellStats]]],
    xlabel: str,
    title: str,
    dashed: Iterable[str] = (),
    xticks: Sequence[float] | None = None,
    log_x: bool = False,
) -> bytes:
    """Mean cost on successes vs ``x``, with 95% CI error bars, one line per label.

    Args:
        lines: Label -> ``(x, cell)`` points (cells without successes are left out).
        xlabel: Label of the x axis.
        title: Title of the plot.
        dashed: Labels drawn dashed (reference lines such as the known map).
        xticks: Ticks of the x axis (default: matplotlib's).
        log_x: Logarithmic x axis.

    Returns:
        PNG bytes (deterministic).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    dashed = set(dashed)
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, points in lines.items():
        points = [(x, c) for x, c in points if not math.isnan(c.mean_cost_m)]
        if not points:
            continue
        xs = [x for x, _ in points]
        ys = [c.mean_cost_m for _, c in points]
        err = [
            [0.0 if math.isnan(c.ci_low_m) else c.mean_cost_m - c.ci_low_m for _, c in points],
            [0.0 if math.isnan(c.ci_high_m) else c.ci_high_m - c.mean_cost_m for _, c in points],
        ]
        ax.errorbar(
            xs,
            ys,
            yerr=err,
            label=label,
            marker="o",
            capsize=3,
            linestyle="--" if label in dashed else "-",
        )
    if log_x:
        ax.set_xscale("log")
    if xticks is not None:
        ax.set_xticks(list(xticks), [f"{x:g}" for x in xticks])
    ax.set_xlabel(xlabel)
    ax.set_ylabel("mean cost on successes [m] (95% CI)")
    ax.set_title(title, fontsize=10)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    return _png(fig)


def team_size_png(cells: Mapping[tuple[str, str, int], CellStats], world: str) -> bytes:
    """Mean cost on successes versus team size in ``world``, one line per planner."""
    planners = sorted({p for w, p, _ in cells if w == world})
    robots = sorted({r for w, _, r in cells if w == world})
    lines = {
        p: [(float(r), cells[(world, p, r)]) for r in robots if (world, p, r) in cells]
        for p in planners
    }
    return errorbar_plot(
        lines, "robots", f"{world}: mean cost vs team size", dashed=[KNOWN_MAP], xticks=robots
    )


# ---- timing and run information (not deterministic) ---------------------------------------


def timing(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Planner time per step [ms] and episodes per minute (per worker), per cell."""
    groups: dict[tuple[str, str, int], list[Mapping[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["world"], r["planner"], int(r["robots"])), []).append(r)
    out = []
    for (world, planner, robots), rs in sorted(groups.items()):
        decision = [r["decision_ms_mean"] for r in rs if r.get("decision_ms_mean") is not None]
        wall = [r["wall_s"] for r in rs if r.get("wall_s") is not None]
        network = [
            r["planner_stats"]["inference_ms_per_step"]
            for r in rs
            if (r.get("planner_stats") or {}).get("inference_steps")
        ]
        out.append(
            {
                "world": world,
                "planner": planner,
                "robots": robots,
                "episodes": len(rs),
                "decision_ms_per_step": float(np.mean(decision)) if decision else None,
                "network_ms_per_step": float(np.mean(network)) if network else None,
                "episodes_per_minute_per_worker": 60 * len(wall) / sum(wall)
                if wall and sum(wall) > 0
                else None,
            }
        )
    return out


def _git_commit() -> str:
    from benchmarks.bench_grid import _git_commit as commit

    return commit()


def machine() -> str:
    """Platform, CPU count and key package versions."""
    import scipy

    from mrlsp_env import __version__

    return (
        f"{platform.platform()}, {os.cpu_count()} CPUs, Python {platform.python_version()},"
        f" numpy {np.__version__}, scipy {scipy.__version__}, mrlsp-env {__version__}"
    )


def timing_markdown(info: Mapping[str, Any]) -> str:
    """``TIMING.md``: planner time per step and throughput, with command and machine."""
    run = info.get("run") or {}
    lines = [
        "# Leaderboard timing",
        "",
        f"Command: `{run.get('command')}`  ",
        f"Commit: `{info['commit']}`, date {info['date']}  ",
        f"Machine: {info['machine']}",
        "",
    ]
    if run.get("episodes_run") is not None:
        rate = 60 * run["episodes_run"] / run["run_wall_s"] if run.get("run_wall_s") else math.nan
        lines += [
            f"Last invocation: {run['episodes_run']} episodes in {run['run_wall_s']:.1f} s"
            f" with {run.get('workers')} workers, backend {run.get('backend', 'local')}"
            f" ({fmt(rate, 1)} episodes per minute).",
            "",
        ]
    full = info.get("full")
    if full:
        lines += [
            f"Whole leaderboard (`{full.get('command')}`): {full['wall_s']:.1f} s wall time"
            f" ({full['episodes_wall_s']:.1f} s episodes, {full['videos_wall_s']:.1f} s"
            f" for {full['videos']} videos).",
            "",
        ]
    rows = [
        [
            t["world"],
            t["planner"],
            str(t["robots"]),
            str(t["episodes"]),
            "-" if t["decision_ms_per_step"] is None else f"{t['decision_ms_per_step']:.3f}",
            "-" if t.get("network_ms_per_step") is None else f"{t['network_ms_per_step']:.2f}",
            "-"
            if t["episodes_per_minute_per_worker"] is None
            else f"{t['episodes_per_minute_per_worker']:.1f}",
        ]
        for t in info["timing"]
    ]
    lines += md_table(
        [
            "world",
            "planner",
            "robots",
            "episodes",
            "planner ms/step",
            "network ms/evaluating step",
            "episodes/min/worker",
        ],
        rows,
    )
    lines += [
        "",
        "Network ms/evaluating step: time of the learned planners' network (all new subgoals"
        " of a step in one batch, input preparation included), averaged over the steps that"
        " evaluated at least one subgoal.",
    ]
    return "\n".join(lines) + "\n"


# ---- writing ------------------------------------------------------------------------------


def plot_names(
    cells: Mapping[tuple[str, str, int], CellStats],
) -> tuple[list[tuple[str, str, str, str]], dict[str, str]]:
    """The plots of a leaderboard: ``(world, a, b, file)`` scatters and world -> team plot."""
    scatters = []
    team_plots = {}
    for world in sorted({w for w, _, _ in cells}):
        planners = sorted({p for w, p, _ in cells if w == world})
        for a, b in itertools.combinations(planners, 2):
            scatters.append((world, a, b, f"scatter_{world}_{a}_vs_{b}.png"))
        team_plots[world] = f"cost_vs_robots_{world}.png"
    return scatters, team_plots


def write_all(
    out: Path,
    records: Sequence[Mapping[str, Any]],
    config: Mapping[str, Any],
    run: Mapping[str, Any] | None = None,
) -> list[Path]:
    """Write every leaderboard file of ``records`` into ``out``, atomically.

    Args:
        out: The results folder.
        records: The episode records (any order).
        config: The run configuration of ``config.json``.
        run: About the invocation (``command``, ``episodes_run``, ``run_wall_s``,
            ``workers``, ``backend``), for ``run_info.json`` and ``TIMING.md``; ``None``
            keeps the run information already in ``run_info.json`` (a rebuild) and
            adds ``rebuilt`` (commit and date).

    Returns:
        The files written.
    """
    out = Path(out)
    board = tables(records, config)
    cells = board.cells
    written = []
    scatters, team_plots = plot_names(cells)
    for world, a, b, name in scatters:
        written.append(atomic_write_bytes(out / name, scatter_png(records, world, a, b)))
    for world, name in team_plots.items():
        written.append(atomic_write_bytes(out / name, team_size_png(cells, world)))
    plots = [name for *_, name in scatters]
    written.append(
        atomic_write_text(out / "LEADERBOARD.md", markdown(board, config, plots, team_plots))
    )
    written.append(atomic_write_text(out / "leaderboard.csv", csv_text(cells)))
    written.append(
        atomic_write_text(out / "paired.csv", paired_csv_text(board.diffs, board.diffs_all))
    )
    now = {
        "commit": _git_commit(),
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    stored = out / "run_info.json"
    if run is None and stored.exists():
        # A rebuild of the tables: the run's command, commit, machine and wall time stay.
        info = {
            **json.loads(stored.read_text(encoding="utf-8")),
            "timing": timing(records),
            "rebuilt": now,
        }
    else:
        info = {**now, "machine": machine(), "run": dict(run or {}), "timing": timing(records)}
    written.append(atomic_write_json(out / "run_info.json", info))
    written.append(atomic_write_text(out / "TIMING.md", timing_markdown(info)))
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """Rebuild the leaderboard files of a results folder; returns the exit code."""
    from benchmarks.run import CONFIG_FILE, RESULTS_FILE, load_results

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("folder", type=Path, help="results folder of benchmarks.run")
    args = parser.parse_args(argv)
    config_path = args.folder / CONFIG_FILE
    if not config_path.exists():
        parser.error(f"{config_path} not found: is {args.folder} a benchmarks.run folder?")
    config = json.loads(config_path.read_text(encoding="utf-8"))
    records = load_results(args.folder / RESULTS_FILE)
    write_all(args.folder, records, config, run=None)
    sys.stdout.write((args.folder / "LEADERBOARD.md").read_text(encoding="utf-8"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
