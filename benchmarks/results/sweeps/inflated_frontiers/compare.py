"""The reference planners' frontiers against DESIGN.md's, in closed loop on validation maps.

Sets the sweeps beside this file seed for seed beside the validation leaderboard's records
of the same planners with DESIGN.md's frontiers (``benchmarks/results/leaderboard_validation/``,
commit 49002e7, whose planners decide as the sweeps' commits do with
``inflated_frontiers=False``). The sweeps (``python -m benchmarks.sweep --world <world>
--planner <planner> --robots ... --param inflated_frontiers=True [--param
frontier_grouping=False] --seeds 1500-1599 --baseline known_map --workers 2``, on the clean
commit in each ``run_info.json``):

- ``<world>_<planner>/``: grouped, as the reference (commit 21d1831);
- ``<world>_<planner>_ungrouped/``: ``frontier_grouping=False`` (commit 0d88b1a).

Counts every episode (a failed one is charged its elapsed distance). Writes ``compare.md``
beside this file.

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
VARIANTS = {"grouped": "", "ungrouped": "_ungrouped"}
SEEDS = range(1500, 1600)


def _cost(record: dict) -> float:
    return float(record["cost_m"] if record["success"] else record["elapsed_m"])


def _records(path: Path) -> dict:
    return {
        (r["world"], r["planner"].split("[")[0], r["robots"], r["seed"]): r
        for r in load_results(path)
    }


def _variant(world: str, suffix: str) -> dict:
    found: dict = {}
    for planner in CASES:
        path = HERE / f"{world}_{planner}{suffix}" / "results.jsonl"
        if path.exists():
            found.update(_records(path))
    return found


def main() -> None:
    """Write compare.md and print it."""
    base = _records(BASE)
    known_means = {
        w: st.mean(_cost(base[(w, "known_map", 1, s)]) for s in SEEDS) for w in ("maze", "office")
    }
    lines = [
        "# The reference planners' frontiers (`inflated_frontiers=True`), validation maps"
        " 1500-1599",
        "",
        f"Made by `python {Path(__file__).resolve().relative_to(HERE.parents[3])}`"
        " (module docstring). Per planner: the ratio of its mean cost (every episode counted)"
        " to the known map's, the mean [m] and median, episodes above 4x the seed's known-map"
        " cost, and against DESIGN.md's frontiers the maps better / worse and the paired"
        f" t-test p. Known map: maze {known_means['maze']:.2f} m, office"
        f" {known_means['office']:.2f} m.",
        "",
        "| world | planner | robots | frontiers | ratio | mean (median) [m] | > 4x (seeds)"
        " | better / worse | p |",
        "|---|---|---:|---|---:|---:|---|---:|---:|",
    ]
    leads = []
    for world in ("maze", "office"):
        known = {s: _cost(base[(world, "known_map", 1, s)]) for s in SEEDS}
        runs = {"DESIGN.md": base, **{v: _variant(world, sfx) for v, sfx in VARIANTS.items()}}
        means: dict = {}
        for planner, teams in CASES.items():
            for robots in teams:
                key = (world, planner, robots)
                old = [_cost(base[(*key, s)]) for s in SEEDS]
                for name, recs in runs.items():
                    if not all((*key, s) in recs for s in SEEDS):
                        continue
                    got = [_cost(recs[(*key, s)]) for s in SEEDS]
                    means[(name, planner, robots)] = st.mean(got)
                    over = [s for s, c in zip(SEEDS, got, strict=True) if c > 4 * known[s]]
                    vs, p = "", ""
                    if name != "DESIGN.md":
                        better = sum(g < o - 1e-9 for o, g in zip(old, got, strict=True))
                        worse = sum(g > o + 1e-9 for o, g in zip(old, got, strict=True))
                        vs, p = f"{better} / {worse}", f"{stats.ttest_rel(got, old).pvalue:.3f}"
                    lines.append(
                        f"| {world} | {planner} | {robots} | {name} |"
                        f" {st.mean(got) / known_means[world]:.3f} |"
                        f" {st.mean(got):.2f} ({st.median(got):.2f}) |"
                        f" {len(over)} ({', '.join(map(str, over)) or '-'}) | {vs} | {p} |"
                    )
        for robots in (2, 3):
            cells = []
            for name in runs:
                if all((name, p, robots) in means for p in CASES):
                    rival = min(means[(name, q, robots)] for q in ("lsa_lsp", "optimistic"))
                    cells.append(f"{100 * (1 - means[(name, 'mrlsp', robots)] / rival):.1f}%")
                else:
                    cells.append("")
            leads.append(f"| {world} | {robots} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "MR-LSP's lead over the better of optimistic and LSA-LSP:",
        "",
        "| world | robots | " + " | ".join(["DESIGN.md", *VARIANTS]) + " |",
        "|---|---:|" + "---:|" * (1 + len(VARIANTS)),
        *leads,
    ]
    atomic_write_text(HERE / "compare.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
