"""Leaderboard plots: cost of one planner against another per seed, cost versus team size.

Each plot is returned as PNG bytes without metadata, so the same records give the same
bytes; matplotlib is imported (with the ``Agg`` backend) only when a plot is drawn.
"""

from __future__ import annotations

import io
import itertools
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from benchmarks.report import robots_label
from benchmarks.stats import KNOWN_MAP, CellStats, success_costs


def _file_name(name: str) -> str:
    """``name`` with path separators and other unsafe characters as ``_``.

    Planner variants of a sweep may hold any setting value, such as a weights path
    (``lsa_lsp[weights='data/net.pt']``); a plot's file must stay in the results folder.
    """
    return re.sub(r"[^\w.,=+'\[\]-]", "_", name)


def plot_names(
    cells: Mapping[tuple[str, str, int], CellStats],
) -> tuple[list[tuple[str, str, str, str]], dict[str, str]]:
    """The plots of a leaderboard: ``(world, a, b, file)`` scatters and world -> team plot."""
    scatters = []
    team_plots = {}
    for world in sorted({w for w, _, _ in cells}):
        planners = sorted({p for w, p, _ in cells if w == world})
        for a, b in itertools.combinations(planners, 2):
            scatters.append((world, a, b, _file_name(f"scatter_{world}_{a}_vs_{b}.png")))
        team_plots[world] = f"cost_vs_robots_{world}.png"
    return scatters, team_plots


def scatter_png(records: Sequence[Mapping[str, Any]], world: str, a: str, b: str) -> bytes:
    """Paper-style scatter: cost of ``a`` vs cost of ``b`` per seed, one panel per team."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    costs = success_costs(records)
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
