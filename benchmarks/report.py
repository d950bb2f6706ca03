"""Leaderboard text: number formats, ``LEADERBOARD.md``, the CSV files, ``TIMING.md``.

Pure functions of the statistics (:mod:`benchmarks.stats`): :func:`markdown` is the
page ``LEADERBOARD.md`` (tables follow the paper's, DESIGN.md section 8: per world, rows
are planners and columns team sizes), :func:`csv_text` and :func:`paired_csv_text` are
``leaderboard.csv`` and ``paired.csv``, :func:`timing_markdown` is ``TIMING.md`` and
:func:`terminal_table` is the compact table the runner prints. The number formats
(:func:`fmt`, :func:`mean_text`, :func:`success_text`) and :func:`md_table` are shared with
the sweeps and the whole-leaderboard summary.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from benchmarks.stats import CellStats, PairedDiff, Tables, cell_stats, paper_cost, paper_ratio

#: What a missing number shows as in the Markdown tables.
MISSING = "—"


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
        board: :func:`benchmarks.stats.tables` of the records.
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


# ---- CSV files ------------------------------------------------------------------------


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


# ---- timing (not deterministic) ----------------------------------------------------------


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
