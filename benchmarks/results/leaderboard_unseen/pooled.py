"""The office MR-LSP lead over the three committed leaderboards, each and pooled.

The test (``../leaderboard/``), validation (``../leaderboard_validation/``) and unseen
(this folder) leaderboards play the same decisions (``RUNS.md``) on three disjoint sets of
100 maps. Per set and over all 300 maps, with 2 and 3 robots, the lead is
``1 - MR-LSP total / min(LSA-LSP total, optimistic total)``, every episode counted (a
failed one charged its elapsed cost), as in ``python -m benchmarks.gates``; the 95%
interval is a paired bootstrap over maps (4,000 resamples, seed 0), and the last column
the share of resamples with a lead of at least 13% (issue 15's gate). Two more of that
issue's missed gates follow, per set and pooled: MR-LSP with 100k samples against 15k
(office, 3 robots; the mean paired difference, its paired bootstrap interval from the
same generator, and the paired t-test's p), and the office episodes above 4x the
known-map cost, per planner and team size. Writes ``pooled.md`` beside this file.

Run from the repository root: ``python benchmarks/results/leaderboard_unseen/pooled.py``.
"""

import functools
import json
from pathlib import Path

import numpy as np
from scipy import stats

from benchmarks.gates import OFFICE_LEAD, TAIL_RATIO, seeds_above_tail
from benchmarks.records import load_results
from benchmarks.stats import _elapsed_costs
from mrlsp_env.io import atomic_write_text

HERE = Path(__file__).resolve().parent
SETS = {
    "test 2000-2099": HERE.parent / "leaderboard",
    "validation 1500-1599": HERE.parent / "leaderboard_validation",
    "unseen 3000-3099": HERE,
}
PLANNERS = ("mrlsp", "lsa_lsp", "optimistic")
RESAMPLES = 4000


@functools.cache
def _all_costs(folder: Path) -> dict[tuple[str, str, int], dict[int, float]]:
    """Every episode's cost of one leaderboard, a failed one charged its elapsed cost."""
    config = json.loads((folder / "config.json").read_text())
    return _elapsed_costs(load_results(folder / "results.jsonl"), config)


def _costs(folder: Path, robots: int, planners: tuple[str, ...] = PLANNERS) -> np.ndarray:
    """``float64[maps, len(planners)]``: office costs on the seeds all ``planners`` played."""
    costs = _all_costs(folder)
    per = [costs[("office", p, robots)] for p in planners]
    seeds = sorted(set.intersection(*(set(c) for c in per)))
    return np.array([[c[s] for c in per] for s in seeds], dtype=np.float64)


def _lead(costs: np.ndarray) -> np.ndarray:
    """The lead of each resample: ``costs`` is ``float64[..., maps, 3]``."""
    total = costs.sum(axis=-2)
    return 1.0 - total[..., 0] / np.minimum(total[..., 1], total[..., 2])


def main() -> None:
    """Write ``pooled.md``."""
    lines = [
        "# Office MR-LSP lead over the better of LSA-LSP and optimistic, three map sets",
        "",
        "Made by `python benchmarks/results/leaderboard_unseen/pooled.py` (its docstring"
        " says how).",
        "",
        "| robots | maps | MR-LSP / LSA-LSP / optimistic mean [m] | lead | 95% bootstrap"
        f" | resamples with lead >= {OFFICE_LEAD:.0%} |",
        "|---:|---|---:|---:|---:|---:|",
    ]
    rng = np.random.default_rng(0)
    for robots in (2, 3):
        parts = {name: _costs(folder, robots) for name, folder in SETS.items()}
        parts["all 300 maps"] = np.concatenate(list(parts.values()))
        for name, costs in parts.items():
            picks = rng.integers(0, len(costs), size=(RESAMPLES, len(costs)))
            boots = _lead(costs[picks])
            low, high = np.quantile(boots, [0.025, 0.975])
            means = " / ".join(f"{m:.1f}" for m in costs.mean(axis=0))
            lines.append(
                f"| {robots} | {name} | {means} | {_lead(costs):.1%} | {low:.1%} to {high:.1%}"
                f" | {(boots >= OFFICE_LEAD).mean():.1%} |"
            )
    lines += _samples_table(rng) + _tails_table()
    atomic_write_text(HERE / "pooled.md", "\n".join(lines) + "\n")


def _samples_table(rng: np.random.Generator) -> list[str]:
    """MR-LSP 100k against 15k samples, office, 3 robots: per set and over all maps."""
    lines = [
        "",
        "## MR-LSP with 100k samples against 15k (office, 3 robots)",
        "",
        "| maps | 100k / 15k mean [m] | 100k - 15k [m] | 95% bootstrap | paired t p"
        " | maps 100k worse / better |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    parts = {name: _costs(folder, 3, ("mrlsp_100k", "mrlsp")) for name, folder in SETS.items()}
    parts["all 300 maps"] = np.concatenate(list(parts.values()))
    for name, costs in parts.items():
        diff = costs[:, 0] - costs[:, 1]
        boots = diff[rng.integers(0, len(diff), size=(RESAMPLES, len(diff)))].mean(axis=1)
        low, high = np.quantile(boots, [0.025, 0.975])
        p = stats.ttest_rel(costs[:, 0], costs[:, 1]).pvalue
        lines.append(
            f"| {name} | {costs[:, 0].mean():.1f} / {costs[:, 1].mean():.1f}"
            f" | {diff.mean():+.1f} | {low:+.1f} to {high:+.1f} | {p:.2f}"
            f" | {(diff > 0).sum()} / {(diff < 0).sum()} |"
        )
    return lines


def _tails_table() -> list[str]:
    """Office episodes above :data:`TAIL_RATIO` times the known-map cost of their seed."""
    planners = ("lsa_lsp", "mrlsp", "mrlsp_100k", "optimistic")
    columns = [(p, r) for p in planners for r in (1, 2, 3) if p != "mrlsp_100k" or r == 3]
    lines = [
        "",
        f"## Office episodes above {TAIL_RATIO:g}x the known-map cost of their seed",
        "",
        "| maps | " + " | ".join(f"{p} {r}" for p, r in columns) + " |",
        "|---|" + "---:|" * len(columns),
    ]
    counts = {column: [0, 0] for column in columns}
    for name, folder in SETS.items():
        costs = _all_costs(folder)
        cells = []
        for p, r in columns:
            mine, known = costs[("office", p, r)], costs[("office", "known_map", r)]
            above = seeds_above_tail(mine, known)
            counts[(p, r)][0] += len(above)
            counts[(p, r)][1] += len(set(mine) & set(known))
            cells.append(f"{len(above)} ({', '.join(map(str, above))})" if above else "0")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines.append(
        "| all 300 maps | "
        + " | ".join(f"{a} of {n}" for a, n in (counts[c] for c in columns))
        + " |"
    )
    return lines


if __name__ == "__main__":
    main()
