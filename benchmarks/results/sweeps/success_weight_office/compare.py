"""LSA-LSP and MR-LSP on validation maps 1500-1599: true R_S, and heavier R_S loss terms.

Sets every setting of these sweeps beside the shipped network's records of the validation
leaderboard (commit 498f867, the same decision code), seed for seed, every episode
counted:

- ``oracle_rs_lsa_office/``: one-robot LSA-LSP with the shipped network, its ``R_S``
  (``oracle=R_S``) or ``R_S`` and ``R_E`` (``oracle=R_S+R_E``) replaced each step by the
  true-map labels (:mod:`agents.property_oracle`; ``R_S`` on the truly feasible
  frontiers, ``R_E`` on the others), ``P_S`` the network's;
- ``oracle_rs_teams_office/``: the same with ``oracle=R_S`` for LSA-LSP and MR-LSP teams
  of 2 and 3 (folders ``lsa_lsp`` and ``mrlsp``);
- ``sw_lsa_lsp_1/`` beside this file: one-robot LSA-LSP with ``office_sw4.pt`` and
  ``office_sw16.pt``, trained with ``--success-weight 4`` and ``16``.

Writes ``compare.md``. Run from the repository root: ``python
benchmarks/results/sweeps/success_weight_office/compare.py``.
"""

import statistics as st
from pathlib import Path

from benchmarks.records import load_results
from benchmarks.results.sweeps.stem_office.compare import tail_cells
from mrlsp_env.io import atomic_write_text

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[3]
BASE = HERE.parents[1] / "leaderboard_validation" / "results.jsonl"
SWEEPS = (
    HERE.parent / "oracle_rs_lsa_office",
    HERE.parent / "oracle_rs_teams_office" / "lsa_lsp",
    HERE.parent / "oracle_rs_teams_office" / "mrlsp",
    HERE / "sw_lsa_lsp_1",
)
CASES = (("lsa_lsp", 1), ("lsa_lsp", 2), ("lsa_lsp", 3), ("mrlsp", 2), ("mrlsp", 3))
SHIPPED = "shipped network (validation leaderboard)"
Records = dict[tuple[str, int], dict[str, dict[int, tuple[float, bool]]]]


def _records(path: Path, records: Records, label: str | None = None) -> None:
    """Add ``path``'s office records to ``records[(planner, robots)][setting]``."""
    for r in load_results(path):
        if r["world"] != "office":
            continue
        planner = r["planner"].split("[")[0].removesuffix("_oracle")
        setting = label or r["planner"].replace(str(HERE.relative_to(ROOT)) + "/", "")
        records.setdefault((planner, r["robots"]), {}).setdefault(setting, {})[r["seed"]] = (
            r["cost_m"],
            bool(r["success"]),
        )


def main() -> None:
    """Write compare.md and print it."""
    base: Records = {}
    _records(BASE, base, SHIPPED)
    known = {s: c for s, (c, _) in base[("known_map", 1)][SHIPPED].items()}
    seeds = sorted(known)
    found: Records = {}
    for folder in SWEEPS:
        _records(folder / "results.jsonl", found)
    lines = [
        "# LSA-LSP and MR-LSP with true R_S, and with heavier R_S loss terms, maps 1500-1599",
        "",
        f"Made by `python {Path(__file__).resolve().relative_to(ROOT)}` (module docstring)."
        f" Every episode counts; known map {st.mean(known.values()):.1f} m.",
        "",
        "| planner | robots | setting | mean [m] | median [m] | failures | > 4x known map (seeds)"
        " | worst ratio | vs shipped: better / worse | paired p |",
        "|---|---:|---|---:|---:|---:|---|---:|---:|---:|",
    ]
    means: dict[tuple[str, int, str], float] = {}
    for planner, robots in CASES:
        shipped = base[(planner, robots)][SHIPPED]
        settings = {SHIPPED: shipped, **found.get((planner, robots), {})}
        for label, records in settings.items():
            cost = [records[s][0] for s in seeds]
            ref = [shipped[s][0] for s in seeds]
            failures = sum(not records[s][1] for s in seeds)
            means[(planner, robots, "true R_S" if "R_S'" in label else label)] = st.mean(cost)
            paired = None if records is shipped else ref
            lines.append(
                f"| {planner} | {robots} | `{label}` | {st.mean(cost):.1f} |"
                f" {st.median(cost):.1f} | {failures} | {tail_cells(seeds, cost, paired, known)}"
            )
    lines += [
        "",
        "MR-LSP's lead over the better of optimistic and LSA-LSP given the same estimates"
        " (issue 15's 13% gate):",
        "",
        "| estimates | 2 robots | 3 robots |",
        "|---|---:|---:|",
    ]
    for name in (SHIPPED, "true R_S"):
        cells = []
        for k in (2, 3):
            optimistic = st.mean(base[("optimistic", k)][SHIPPED][s][0] for s in seeds)
            pair = [means.get(("mrlsp", k, name)), means.get(("lsa_lsp", k, name))]
            if None in pair:
                cells.append("")
                continue
            cells.append(f"{1 - pair[0] / min(optimistic, pair[1]):.1%}")
        lines.append(f"| {name} | {' | '.join(cells)} |")
    text = "\n".join(lines)
    atomic_write_text(HERE / "compare.md", text + "\n")
    print(text)


if __name__ == "__main__":
    main()
