"""The office MR-LSP lead over the three committed leaderboards, each and pooled.

The test (``../leaderboard/``), validation (``../leaderboard_validation/``) and unseen
(this folder) leaderboards play the same decisions (``RUNS.md``) on three disjoint sets of
100 maps. Per set and over all 300 maps, with 2 and 3 robots, the lead is
``1 - MR-LSP total / min(LSA-LSP total, optimistic total)``, every episode counted (a
failed one charged its elapsed cost), as in ``python -m benchmarks.gates``; the 95%
interval is a paired bootstrap over maps (4,000 resamples, seed 0), and the last column
the share of resamples with a lead of at least 13% (issue 15's gate). Writes
``pooled.md`` beside this file.

Run from the repository root: ``python benchmarks/results/leaderboard_unseen/pooled.py``.
"""

import json
from pathlib import Path

import numpy as np

from benchmarks.gates import OFFICE_LEAD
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


def _costs(folder: Path, robots: int) -> np.ndarray:
    """``float64[maps, 3]``: the office costs of :data:`PLANNERS` on the seeds all played."""
    config = json.loads((folder / "config.json").read_text())
    costs = _elapsed_costs(load_results(folder / "results.jsonl"), config)
    per = [costs[("office", p, robots)] for p in PLANNERS]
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
    atomic_write_text(HERE / "pooled.md", "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
