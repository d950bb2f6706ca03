"""One-robot LSA-LSP on validation maps 1500-1599: oracle R_S, and heavier R_S loss terms.

Sets every setting of two sweeps beside the shipped network's records of the validation
leaderboard (commit 498f867, the same decision code), seed for seed, every episode
counted:

- ``oracle_rs_lsa_office/``: LSA-LSP with the shipped network, its ``R_S`` (``oracle=R_S``)
  or ``R_S`` and ``R_E`` (``oracle=R_S+R_E``) replaced each step by the true-map labels
  (:mod:`agents.property_oracle`; ``R_S`` on the truly feasible frontiers, ``R_E`` on the
  others), ``P_S`` the network's;
- ``sw_lsa_lsp_1/`` beside this file: LSA-LSP with ``office_sw4.pt`` and
  ``office_sw16.pt``, trained with ``--success-weight 4`` and ``16``.

Writes ``compare.md``. Run from the repository root: ``python
benchmarks/results/sweeps/success_weight_office/compare.py``.
"""

import statistics as st
from pathlib import Path

from scipy import stats

from benchmarks.records import load_results
from mrlsp_env.io import atomic_write_text

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[3]
BASE = HERE.parents[1] / "leaderboard_validation" / "results.jsonl"
SWEEPS = (HERE.parent / "oracle_rs_lsa_office", HERE / "sw_lsa_lsp_1")


def _one_robot(path: Path) -> dict[str, dict[int, tuple[float, bool]]]:
    """``{planner label: {seed: (cost, success)}}`` of the one-robot office records."""
    out: dict[str, dict[int, tuple[float, bool]]] = {}
    for r in load_results(path):
        if r["world"] == "office" and r["robots"] == 1:
            out.setdefault(r["planner"], {})[r["seed"]] = (r["cost_m"], bool(r["success"]))
    return out


def main() -> None:
    """Write compare.md and print it."""
    base = _one_robot(BASE)
    known, shipped = base["known_map"], base["lsa_lsp"]
    seeds = sorted(known)
    known = {s: cost for s, (cost, _) in known.items()}
    rows = {"lsa_lsp (shipped network, validation leaderboard)": shipped}
    for folder in SWEEPS:
        for label, records in _one_robot(folder / "results.jsonl").items():
            if label != "known_map":
                rows[label.replace(str(HERE.relative_to(ROOT)) + "/", "")] = records
    lines = [
        "# One-robot LSA-LSP with true R_S, and with heavier R_S loss terms, maps 1500-1599",
        "",
        f"Made by `python {Path(__file__).resolve().relative_to(ROOT)}` (module docstring)."
        f" Every episode counts; known map {st.mean(known.values()):.1f} m.",
        "",
        "| setting | mean [m] | median [m] | failures | > 4x known map (seeds) | worst ratio"
        " | vs shipped: better / worse | paired p |",
        "|---|---:|---:|---:|---|---:|---:|---:|",
    ]
    for label, records in rows.items():
        cost = [records[s][0] for s in seeds]
        ref = [shipped[s][0] for s in seeds]
        failures = sum(not records[s][1] for s in seeds)
        over = [s for s, c in zip(seeds, cost, strict=True) if c > 4 * known[s]]
        worst = max(c / known[s] for s, c in zip(seeds, cost, strict=True))
        if records is shipped:
            vs = p = ""
        else:
            better = sum(c < r - 1e-9 for c, r in zip(cost, ref, strict=True))
            worse = sum(c > r + 1e-9 for c, r in zip(cost, ref, strict=True))
            vs, p = f"{better} / {worse}", f"{stats.ttest_rel(cost, ref).pvalue:.3f}"
        lines.append(
            f"| `{label}` | {st.mean(cost):.1f} | {st.median(cost):.1f} | {failures} |"
            f" {len(over)} ({', '.join(map(str, over)) or '-'}) | {worst:.2f} | {vs} | {p} |"
        )
    text = "\n".join(lines)
    atomic_write_text(HERE / "compare.md", text + "\n")
    print(text)


if __name__ == "__main__":
    main()
