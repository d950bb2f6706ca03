"""The reference planners' frontiers against DESIGN.md's, in closed loop on validation maps.

Sets the sweeps beside this file (``<world>_<planner>/``: ``python -m benchmarks.sweep
--world <world> --planner <planner> --robots ... --param inflated_frontiers=True --seeds
1500-1599 --baseline known_map --workers 2``, on the clean commit in each
``run_info.json``) seed for seed beside the validation leaderboard's records of the same
planners with DESIGN.md's frontiers (``benchmarks/results/leaderboard_validation/``,
commit 49002e7, whose planners decide as the sweeps' commit does with
``inflated_frontiers=False``). Counts every episode (a failed one is charged its elapsed
distance). Writes ``compare.md`` beside this file.

Run from the repository root:
``python benchmarks/results/sweeps/inflated_frontiers/compare.py``.
"""

import statistics as st
from pathlib import Path

from scipy import stats

from benchmarks.records import load_results
from mrlsp_env.io import atomic_write_text

HERE = Path(__file__).resolve().parent
BASE = HERE.parents[1] / "leaderboard_validation" / "results.jsonl"
CASES = {
    "optimistic": (1, 2, 3),
    "lsa_lsp": (1, 2, 3),
    "mrlsp": (2, 3),
}
SEEDS = range(1500, 1600)


def _cost(record: dict) -> float:
    return float(record["cost_m"] if record["success"] else record["elapsed_m"])


def _records(path: Path) -> dict:
    return {
        (r["world"], r["planner"].split("[")[0], r["robots"], r["seed"]): r
        for r in load_results(path)
    }


def main() -> None:
    """Write compare.md and print it."""
    base = _records(BASE)
    lines = [
        "# The reference planners' frontiers (`inflated_frontiers=True`), validation maps"
        " 1500-1599",
        "",
        f"Made by `python {Path(__file__).resolve().relative_to(HERE.parents[3])}`"
        " (module docstring). Mean cost counting failures [m] (median), the ratio of means"
        " to the known map, episodes above 4x the seed's known-map cost, and the paired"
        " comparison (maps better / worse, paired t-test p). Known map: maze"
        f" {st.mean(_cost(base[('maze', 'known_map', 1, s)]) for s in SEEDS):.2f} m, office"
        f" {st.mean(_cost(base[('office', 'known_map', 1, s)]) for s in SEEDS):.2f} m.",
        "",
        "| world | planner | robots | DESIGN.md frontiers | ratio | > 4x | reference frontiers"
        " | ratio | > 4x (seeds) | better / worse | p |",
        "|---|---|---:|---:|---:|---:|---:|---:|---|---:|---:|",
    ]
    leads = []
    for world in ("maze", "office"):
        known = {s: _cost(base[(world, "known_map", 1, s)]) for s in SEEDS}
        known_mean = st.mean(known.values())
        new: dict = {}
        for planner in CASES:
            folder = HERE / f"{world}_{planner}" / "results.jsonl"
            if folder.exists():
                new.update(_records(folder))
        means: dict = {}
        for planner, teams in CASES.items():
            for robots in teams:
                key = (world, planner, robots)
                if not all((*key, s) in new for s in SEEDS):
                    continue
                old = [_cost(base[(*key, s)]) for s in SEEDS]
                got = [_cost(new[(*key, s)]) for s in SEEDS]
                means[(planner, robots)] = (st.mean(old), st.mean(got))
                over_old = sum(c > 4 * known[s] for s, c in zip(SEEDS, old, strict=True))
                over = [s for s, c in zip(SEEDS, got, strict=True) if c > 4 * known[s]]
                better = sum(g < o - 1e-9 for o, g in zip(old, got, strict=True))
                worse = sum(g > o + 1e-9 for o, g in zip(old, got, strict=True))
                p = stats.ttest_rel(got, old).pvalue
                lines.append(
                    f"| {world} | {planner} | {robots} | {st.mean(old):.2f} ({st.median(old):.2f})"
                    f" | {st.mean(old) / known_mean:.3f} | {over_old} |"
                    f" {st.mean(got):.2f} ({st.median(got):.2f}) | {st.mean(got) / known_mean:.3f}"
                    f" | {len(over)} ({', '.join(map(str, over)) or '-'}) | {better} / {worse}"
                    f" | {p:.3f} |"
                )
        for robots in (2, 3):
            if all((p, robots) in means for p in CASES):
                cells = []
                for k in (0, 1):
                    m = means[("mrlsp", robots)][k]
                    rival = min(means[("lsa_lsp", robots)][k], means[("optimistic", robots)][k])
                    cells.append(f"{100 * (1 - m / rival):.1f}%")
                leads.append(f"| {world} | {robots} | {cells[0]} | {cells[1]} |")
    lines += [
        "",
        "MR-LSP's lead over the better of optimistic and LSA-LSP:",
        "",
        "| world | robots | DESIGN.md frontiers | reference frontiers |",
        "|---|---:|---:|---:|",
        *leads,
    ]
    atomic_write_text(HERE / "compare.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
