"""How much of the learned planners' cost is owed to the network: the property oracle.

Compares, seed for seed on office validation maps 1500-1599, the shipped planners'
records in ``benchmarks/results/leaderboard_validation/`` (commit 49002e7; the planner
code of these sweeps decides the same with the same weights: golden record) with the
sweeps ``oracle_lsa_office/`` and ``oracle_mrlsp_office/`` beside this folder, where
``lsa_lsp_oracle`` and ``mrlsp_oracle`` (``agents.property_oracle``) take ``P_S`` alone
(``oracle='P_S'``) or all three properties (``oracle='all'``) from the true map, and
``oracle_weight_lsa_office/``, where LSA-LSP's ``P_S`` is the ``oracle_weight`` mix of
label and network (an estimator part of the way to the truth).
Counts every episode. Writes ``compare.md`` beside this file.

Run from the repository root: ``python benchmarks/results/sweeps/oracle_office/compare.py``.
"""

import statistics as st
from pathlib import Path

from scipy import stats

from benchmarks.records import load_results
from mrlsp_env.io import atomic_write_text

HERE = Path(__file__).resolve().parent
BASE = HERE.parents[1] / "leaderboard_validation" / "results.jsonl"
SWEEPS = tuple(
    HERE.parent / f"{name}_office" for name in ("oracle_lsa", "oracle_mrlsp", "oracle_weight_lsa")
)
LSA_WEIGHTS = (0.1, 0.25, 0.5)
#: (planner, robots) -> the rows shown: (label, record planner name).
CASES = {
    ("lsa_lsp", k): (
        ("network (shipped)", "lsa_lsp"),
        *(
            (
                f"P_S {w} oracle + {1 - w:g} network",
                f"lsa_lsp_oracle[oracle_weight={w},oracle='P_S']",
            )
            for w in LSA_WEIGHTS
        ),
        ("oracle P_S", "lsa_lsp_oracle[oracle='P_S']"),
        ("oracle all", "lsa_lsp_oracle[oracle='all']"),
    )
    for k in (1, 2, 3)
} | {
    ("mrlsp", k): (
        ("network (shipped)", "mrlsp"),
        ("oracle all", "mrlsp_oracle[oracle='all']"),
    )
    for k in (2, 3)
}


def _records(*paths: Path) -> dict:
    out = {}
    for path in paths:
        if (path / "results.jsonl").exists() or path.suffix == ".jsonl":
            source = path if path.suffix == ".jsonl" else path / "results.jsonl"
            for r in load_results(source):
                if r["world"] == "office":
                    out[(r["planner"], r["robots"], r["seed"])] = r
    return out


def _lead(recs: dict, mrlsp: str, lsa: str, optimistic: dict, k: int, seeds: list) -> str:
    if not all((mrlsp, k, s) in recs and (lsa, k, s) in recs for s in seeds):
        return ""
    m = st.mean(recs[(mrlsp, k, s)]["cost_m"] for s in seeds)
    best = min(st.mean(recs[(lsa, k, s)]["cost_m"] for s in seeds), optimistic[k])
    return f"{100 * (1 - m / best):.1f}%"


def main() -> None:
    """Write compare.md and print it."""
    recs = _records(BASE, *SWEEPS)
    known = {s: r["cost_m"] for (p, k, s), r in recs.items() if p == "known_map" and k == 1}
    seeds = sorted(known)
    optimistic = {
        k: st.mean(recs[("optimistic", k, s)]["cost_m"] for s in seeds) for k in (1, 2, 3)
    }
    lines = [
        "# Learned planners with subgoal properties from the true map, office validation maps",
        "",
        "Made by `python benchmarks/results/sweeps/oracle_office/compare.py` (module docstring).",
        f"Seeds 1500-1599 ({len(seeds)} maps); every episode counts (a failed one is charged its"
        f" elapsed distance); known map {st.mean(known.values()):.1f} m, optimistic"
        + " / ".join(f" {optimistic[k]:.1f}" for k in (1, 2, 3))
        + " m (1 / 2 / 3 robots).",
        "",
        "| planner | robots | properties | mean [m] | median [m] | failures"
        " | > 4x known map (seeds) | worst ratio | vs network: better / worse | paired p |",
        "|---|---:|---|---:|---:|---:|---|---:|---:|---:|",
    ]
    for (planner, robots), rows in CASES.items():
        ref = None
        for label, name in rows:
            if not all((name, robots, s) in recs for s in seeds):
                continue
            rs = [recs[(name, robots, s)] for s in seeds]
            cost = [r["cost_m"] for r in rs]
            fails = sum(not r["success"] for r in rs)
            over = [s for s, c in zip(seeds, cost, strict=True) if c > 4 * known[s]]
            worst = max(c / known[s] for s, c in zip(seeds, cost, strict=True))
            if ref is None:
                ref, vs, p = cost, "", ""
            else:
                better = sum(c < r - 1e-9 for c, r in zip(cost, ref, strict=True))
                worse = sum(c > r + 1e-9 for c, r in zip(cost, ref, strict=True))
                vs, p = f"{better} / {worse}", f"{stats.ttest_rel(cost, ref).pvalue:.3g}"
            lines.append(
                f"| {planner} | {robots} | {label} | {st.mean(cost):.1f} | {st.median(cost):.1f} |"
                f" {fails} | {len(over)} ({', '.join(map(str, over)) or '-'}) | {worst:.2f} |"
                f" {vs} | {p} |"
            )
    lines += [
        "",
        "MR-LSP's lead over the better of optimistic and LSA-LSP (issue 15's gate is 13%):",
        "",
        "| MR-LSP | LSA-LSP | 2 robots | 3 robots |",
        "|---|---|---:|---:|",
    ]
    for m_label, m_name, l_label, l_name in (
        ("network", "mrlsp", "network", "lsa_lsp"),
        ("oracle all", "mrlsp_oracle[oracle='all']", "oracle all", "lsa_lsp_oracle[oracle='all']"),
        ("oracle all", "mrlsp_oracle[oracle='all']", "network", "lsa_lsp"),
    ):
        cells = [_lead(recs, m_name, l_name, optimistic, k, seeds) for k in (2, 3)]
        lines.append(f"| {m_label} | {l_label} | " + " | ".join(cells) + " |")
    atomic_write_text(HERE / "compare.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
