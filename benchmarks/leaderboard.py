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

This module writes the files (:func:`write_all`) and rebuilds a folder from the command
line; the numbers come from :mod:`benchmarks.stats`, the text from
:mod:`benchmarks.report` and the plots from :mod:`benchmarks.plots`.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.plots import plot_names, scatter_png, team_size_png
from benchmarks.records import CONFIG_FILE, RESULTS_FILE, load_results
from benchmarks.report import csv_text, markdown, paired_csv_text, timing_markdown
from benchmarks.stats import tables
from mrlsp_env.io import atomic_write_bytes, atomic_write_json, atomic_write_text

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
    """Platform, processor, CPU count and key package versions."""
    from benchmarks.provenance import machine as describe

    return describe("numpy", "scipy")


# ---- writing ------------------------------------------------------------------------------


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
