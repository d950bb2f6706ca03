"""The acceptance gates of the closed-loop planner issue, checked on a leaderboard's records.

Run::

    python -m benchmarks.gates benchmarks/results/leaderboard

to print, as a Markdown table, each gate with the numbers it rests on and whether it
holds (``--out FILE`` also writes it). Every episode counts, as in the leaderboard's
headline tables: a failed episode is charged the cost elapsed when it ended
(:func:`benchmarks.stats.elapsed_cost_m`). The gates:

- every learned planner (:data:`LEARNED`) reaches the goal on every map, in each world
  and team size it played;
- office, 2 and 3 robots: MR-LSP's mean cost is at least :data:`OFFICE_LEAD` below the
  lower of optimistic's and LSA-LSP's, with paired p < :data:`ALPHA` against each;
- LSA-LSP's mean cost is no higher than optimistic's, in every world and team size;
- MR-LSP with 100k samples costs no more on average than with 15k (where both played);
- no learned-planner episode costs more than :data:`TAIL_RATIO` times the known-map
  planner's on its seed;
- maze, 2 and 3 robots: MR-LSP's total cost is at most :data:`MAZE_RATIO` times the
  known-map planner's;
- one robot: MR-LSP's cost equals LSA-LSP's on every seed.

Beside each gate, the same rule is applied to the paper's own table of mean costs
(:data:`benchmarks.stats.PAPER_COST_CELLS`, in cells) where that table has the numbers:
the paper reports no per-episode costs, success rates or paired tests, and gives the
100k-sample result in its text only. By its own table the paper misses three of these
gates, all in the office: its MR-LSP leads the better baseline by 10.3% with 2 robots
(LSA-LSP; its 13.29% is the lead over optimistic) and by 4.6% with 3 (optimistic), and
with 3 robots its LSA-LSP costs more than optimistic. The lead gate judges the paper on
the lead alone, having no paired test to check.

The per-step time gate compares two runs of one benchmark, not one leaderboard:
``python -m benchmarks.bench_planner_step`` (``benchmarks/results/planner_step.md``).
A gate whose planners are absent from the records reads "not played".
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmarks.records import CONFIG_FILE, RESULTS_FILE, load_results
from benchmarks.stats import KNOWN_MAP, _elapsed_costs, cell_stats, paired_diffs, paper_cost
from mrlsp_env.io import atomic_write_text

#: The learned planners the success and tail gates cover.
LEARNED = ("lsa_lsp", "mrlsp", "mrlsp_100k")
#: MR-LSP's required lead over the better baseline in the office (a fraction of its cost).
OFFICE_LEAD = 0.13
#: Significance level of the paired tests.
ALPHA = 0.05
#: Highest allowed cost of a learned-planner episode over its seed's known-map cost.
TAIL_RATIO = 4.0
#: Highest allowed maze MR-LSP cost over the known-map cost (2 and 3 robots).
MAZE_RATIO = 1.05


@dataclass(frozen=True)
class Gate:
    """One gate at one place: what was measured and whether it holds.

    Attributes:
        name: The gate.
        where: World and team size(s) it was checked at.
        measured: The numbers it rests on, as text.
        holds: Whether it holds (``None``: not played).
        paper: The same rule applied to the paper's table of mean costs, or ``""``
            where that table has no numbers for it.
    """

    name: str
    where: str
    measured: str
    holds: bool | None
    paper: str = ""


def _verdict(text: str, ok: bool) -> str:
    return f"{text}: {'holds' if ok else 'misses'}"


def paper_lead(robots: int) -> str:
    """The office lead gate on the paper's table: MR-LSP's lead over its better baseline."""
    mean = {p: paper_cost("office", p, robots) for p in ("mrlsp", "optimistic", "lsa_lsp")}
    if any(math.isnan(v) for v in mean.values()):
        return ""
    best = min(("optimistic", "lsa_lsp"), key=lambda p: mean[p])
    lead = 1.0 - mean["mrlsp"] / mean[best]
    text = f"lead {lead:.1%} over {best} ({mean['mrlsp']:.2f} vs {mean[best]:.2f} cells)"
    return _verdict(text, lead >= OFFICE_LEAD)


def paper_equal(world: str) -> str:
    """The one-robot equality gate on the paper's table, which has means only."""
    mr, lsa = paper_cost(world, "mrlsp", 1), paper_cost(world, "lsa_lsp", 1)
    if math.isnan(mr) or math.isnan(lsa):
        return ""
    return _verdict(f"means {mr:.2f} and {lsa:.2f} cells (no per-seed costs)", mr == lsa)


def paper_no_worse(world: str, robots: int, a: str, b: str) -> str:
    """``a``'s mean no higher than ``b``'s, on the paper's table (``""``: no numbers)."""
    mean_a, mean_b = paper_cost(world, a, robots), paper_cost(world, b, robots)
    if math.isnan(mean_a) or math.isnan(mean_b):
        return ""
    return _verdict(f"{mean_a:.2f} vs {mean_b:.2f} cells", mean_a <= mean_b)


def seeds_above_tail(mine: Mapping[int, float], known: Mapping[int, float]) -> list[int]:
    """The seeds, in order, where ``mine`` costs more than :data:`TAIL_RATIO` times ``known``.

    Args:
        mine: ``{seed: cost}`` of a planner (every episode counted).
        known: ``{seed: cost}`` of the known-map planner; seeds it lacks, or where it
            costs nothing, are left out.
    """
    return sorted(
        s for s in mine if s in known and known[s] > 0 and mine[s] / known[s] > TAIL_RATIO
    )


def _mean(costs: Mapping[int, float]) -> float:
    return math.fsum(costs.values()) / len(costs) if costs else math.nan


def evaluate(records: Sequence[Mapping[str, Any]], config: Mapping[str, Any] | None) -> list[Gate]:
    """The gates of ``records`` (episode records of one run) under ``config``."""
    costs = _elapsed_costs(records, config)
    cells = cell_stats(records, config)
    diffs = {(d.world, d.robots, d.a, d.b): d for d in paired_diffs(records, True, config)}
    worlds = sorted({w for w, _, _ in costs})
    sizes = sorted({r for _, _, r in costs})
    gates: list[Gate] = []

    def played(world: str, planner: str, robots: int) -> bool:
        return (world, planner, robots) in costs

    def paired(world: str, robots: int, a: str, b: str) -> tuple[float, float]:
        """Mean ``a - b`` [m] and its p value, whichever order the diffs hold."""
        if (world, robots, a, b) in diffs:
            d = diffs[(world, robots, a, b)]
            return d.mean_diff_m, d.p_value
        d = diffs[(world, robots, b, a)]
        return -d.mean_diff_m, d.p_value

    for world in worlds:
        for planner in LEARNED:
            here = [r for r in sizes if played(world, planner, r)]
            if not here:
                continue
            rates = [cells[(world, planner, r)] for r in here]
            text = ", ".join(
                f"{r}: {c.successes}/{c.episodes}" for r, c in zip(here, rates, strict=True)
            )
            ok = all(c.successes == c.episodes for c in rates)
            gates.append(Gate(f"{planner} reaches the goal on every map", world, text, ok))

    lead_gate = f"MR-LSP >= {OFFICE_LEAD:.0%} cheaper than the better baseline"
    for robots in (2, 3):
        names = ("mrlsp", "optimistic", "lsa_lsp")
        if not all(played("office", p, robots) for p in names):
            gates.append(Gate(lead_gate, f"office, {robots} robots", "not played", None))
            continue
        mean = {p: _mean(costs[("office", p, robots)]) for p in names}
        best = min(("optimistic", "lsa_lsp"), key=lambda p: mean[p])
        lead = 1.0 - mean["mrlsp"] / mean[best]
        parts, ok = [], lead >= OFFICE_LEAD
        for other in ("optimistic", "lsa_lsp"):
            diff, p_value = paired("office", robots, "mrlsp", other)
            ok = ok and diff < 0 and p_value < ALPHA
            parts.append(f"vs {other} {diff:+.1f} m, p {p_value:.3g}")
        text = f"lead {lead:.1%} over {best} ({mean['mrlsp']:.1f} vs {mean[best]:.1f} m); "
        gates.append(
            Gate(
                lead_gate,
                f"office, {robots} robots",
                text + "; ".join(parts),
                ok,
                paper_lead(robots),
            )
        )

    for name, a, b in (
        ("LSA-LSP no worse than optimistic", "lsa_lsp", "optimistic"),
        ("MR-LSP 100k no worse than 15k", "mrlsp_100k", "mrlsp"),
    ):
        for world in worlds:
            for robots in sizes:
                if not (played(world, a, robots) and played(world, b, robots)):
                    continue
                mean_a = _mean(costs[(world, a, robots)])
                mean_b = _mean(costs[(world, b, robots)])
                text = f"{mean_a:.1f} vs {mean_b:.1f} m"
                paper = (
                    paper_no_worse(world, robots, a, b)
                    if a == "lsa_lsp"
                    else "no table figure; its text reports a gain"
                )
                gates.append(Gate(name, f"{world}, {robots}", text, mean_a <= mean_b, paper))

    for world in worlds:
        for planner in LEARNED:
            for robots in sizes:
                if not (played(world, planner, robots) and played(world, KNOWN_MAP, robots)):
                    continue
                known = costs[(world, KNOWN_MAP, robots)]
                mine = costs[(world, planner, robots)]
                tails = sorted((mine[s] / known[s], s) for s in mine if s in known and known[s] > 0)
                over = seeds_above_tail(mine, known)
                worst = f"worst {tails[-1][0]:.2f}x (seed {tails[-1][1]})" if tails else ""
                seeds = ", ".join(map(str, over))
                text = f"{len(over)} above {TAIL_RATIO:g}x" + (f" ({seeds})" if over else "")
                gates.append(
                    Gate(
                        f"no {planner} episode above {TAIL_RATIO:g}x the known map",
                        f"{world}, {robots}",
                        f"{text}; {worst}",
                        not over,
                    )
                )

    for robots in (2, 3):
        cell = cells.get(("maze", "mrlsp", robots))
        if cell is None or not played("maze", KNOWN_MAP, robots):
            continue
        ratio = cell.ratio_all_to_known
        theirs = paper_cost("maze", "mrlsp", robots) / paper_cost("maze", KNOWN_MAP, robots)
        gates.append(
            Gate(
                f"maze MR-LSP <= {MAZE_RATIO:g}x the known map",
                f"maze, {robots}",
                f"{ratio:.4f}",
                ratio <= MAZE_RATIO,
                _verdict(f"{theirs:.4f}", theirs <= MAZE_RATIO),
            )
        )

    for world in worlds:
        if not (played(world, "mrlsp", 1) and played(world, "lsa_lsp", 1)):
            continue
        mr, lsa = costs[(world, "mrlsp", 1)], costs[(world, "lsa_lsp", 1)]
        shared = sorted(set(mr) & set(lsa))
        differ = [s for s in shared if not math.isclose(mr[s], lsa[s], abs_tol=1e-9)]
        gates.append(
            Gate(
                "one-robot MR-LSP equals LSA-LSP",
                f"{world}, 1",
                f"{len(shared) - len(differ)}/{len(shared)} seeds equal"
                + (f" (differ: {', '.join(map(str, differ[:10]))})" if differ else ""),
                not differ and len(shared) == len(mr) == len(lsa),
                paper_equal(world),
            )
        )
    return gates


def markdown(gates: Sequence[Gate], source: str) -> str:
    """The gates as a Markdown table, with a count of those that hold."""
    mark = {True: "holds", False: "**missed**", None: "not played"}
    lines = [
        f"# Acceptance gates of `{source}`",
        "",
        "Made by `python -m benchmarks.gates`; every episode counted.",
        "",
        "| gate | where | measured | result | the paper's table, same rule |",
        "|---|---|---|---|---|",
    ]
    lines += [
        f"| {g.name} | {g.where} | {g.measured} | {mark[g.holds]} | {g.paper or 'not reported'} |"
        for g in gates
    ]
    held = sum(g.holds is True for g in gates)
    checked = sum(g.holds is not None for g in gates)
    judged = [g.paper for g in gates if g.paper.endswith((": holds", ": misses"))]
    missed = sum(p.endswith(": misses") for p in judged)
    lines += [
        "",
        f"{held} of {checked} checked gates hold.",
        "",
        "The last column applies each gate's rule to the paper's mean costs (its tables, in"
        " grid cells; DESIGN.md section 8) where they have the numbers; the paper reports no"
        " per-episode costs, success rates or paired tests. By the same rules the paper's"
        f" table misses {missed} of the {len(judged)} gates it can be judged on here.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Print (and optionally write) the gates of a results folder."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.gates", description=__doc__)
    parser.add_argument("folder", type=Path, help="results folder of benchmarks.run/full")
    parser.add_argument("--out", type=Path, help="also write the table to this file")
    args = parser.parse_args(argv)
    results = args.folder / RESULTS_FILE
    if not results.is_file():
        parser.error(f"{results} not found: give a results folder of benchmarks.run or full")
    records = load_results(results)
    if not records:
        parser.error(f"{results} holds no episode records")
    config_path = args.folder / CONFIG_FILE
    config = json.loads(config_path.read_text()) if config_path.is_file() else None
    text = markdown(evaluate(records, config), str(args.folder))
    sys.stdout.write(text)
    if args.out is not None:
        atomic_write_text(args.out, text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
