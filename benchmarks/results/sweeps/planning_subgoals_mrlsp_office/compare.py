"""This sweep beside the validation leaderboard's MR-LSP (7 planning subgoals), seed for seed.

Every episode counted (a failed one charged its elapsed cost). Per variant and team size:
the mean and median cost, the shipped planner's mean on the same seeds, the paired t-test's
p, the lead over the better of LSA-LSP and optimistic (issue 15's rule, from the validation
leaderboard's records of those two), the episodes above 4x the known-map cost, and the maps
the variant plays better / worse than shipped. Writes ``compare.md`` beside this file.

Run from the repository root:
``python benchmarks/results/sweeps/planning_subgoals_mrlsp_office/compare.py``.
"""

from pathlib import Path

import numpy as np
from scipy import stats

from benchmarks.gates import TAIL_RATIO, seeds_above_tail
from benchmarks.results.leaderboard_unseen.pooled import _all_costs
from mrlsp_env.io import atomic_write_text

HERE = Path(__file__).resolve().parent
VALIDATION = HERE.parents[1] / "leaderboard_validation"


def main() -> None:
    """Write ``compare.md``."""
    base, swept = _all_costs(VALIDATION), _all_costs(HERE)
    lines = [
        "# MR-LSP planning subgoals against the shipped 7 (validation maps 1500-1599)",
        "",
        "Made by `python benchmarks/results/sweeps/planning_subgoals_mrlsp_office/compare.py`;"
        " every episode counted.",
        "",
        "| variant | robots | mean (median) [m] | shipped 7 [m] | paired p | lead, variant /"
        f" shipped | above {TAIL_RATIO:g}x | maps better / worse |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for (world, planner, robots), mine in sorted(swept.items()):
        if world != "office" or planner == "known_map":
            continue
        shipped = base[("office", "mrlsp", robots)]
        seeds = sorted(set(mine) & set(shipped))
        a = np.array([mine[s] for s in seeds])
        b = np.array([shipped[s] for s in seeds])
        rival = min(
            sum(base[("office", p, robots)][s] for s in seeds) for p in ("lsa_lsp", "optimistic")
        )
        tails = seeds_above_tail({s: mine[s] for s in seeds}, base[("office", "known_map", robots)])
        lines.append(
            f"| `{planner}` | {robots} | {a.mean():.1f} ({np.median(a):.1f}) | {b.mean():.1f}"
            f" | {stats.ttest_rel(a, b).pvalue:.2f}"
            f" | {1 - a.sum() / rival:.1%} / {1 - b.sum() / rival:.1%} | {len(tails)}"
            f" | {(a < b - 0.01).sum()} / {(a > b + 0.01).sum()} |"
        )
    atomic_write_text(HERE / "compare.md", "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
