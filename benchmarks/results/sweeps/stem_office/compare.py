"""Office networks retrained on today's data, in closed loop on validation maps 1500-1599.

Compares each network's sweeps (folders ``<net>_lsa_lsp`` and ``<net>_mrlsp`` beside this
file, or in the folders given to :func:`compare` by another script) seed for seed with the
shipped network's records in ``benchmarks/results/leaderboard_validation/`` (commit
49002e7; the planner code of the sweeps decides the same with the same weights: golden
record and 12 replayed validation episodes, commit 5021b04). Counts every episode. Writes
``compare.md`` beside this file. That leaderboard has since been regenerated (commit
498f867, planners on the reference planners' frontiers), so the committed ``compare.md``
is the one to read; rerun, this script would compare with the newer records.

Run from the repository root: ``python benchmarks/results/sweeps/stem_office/compare.py``.
"""

import statistics as st
from collections.abc import Mapping, Sequence
from pathlib import Path

from scipy import stats

from benchmarks.records import load_results
from mrlsp_env.io import atomic_write_text

HERE = Path(__file__).resolve().parent
BASE = HERE.parents[1] / "leaderboard_validation" / "results.jsonl"
NETS = {
    "shipped": "the shipped `office.pt`: stride 1, seed 0, 134,960 samples made by an earlier"
    " optimistic planner",
    "s1": "`office_s1.pt`: stride 1, seed 0, the 134,138 samples the same command makes today",
    "stem2": "`office_stem2.pt`: stride-2 stem, seed 0, today's samples",
    "stem2_seed1": "`office_stem2_seed1.pt`: stride-2 stem, seed 1 (another split),"
    " today's samples",
}
CASES = (("lsa_lsp", 1), ("lsa_lsp", 2), ("lsa_lsp", 3), ("mrlsp", 2), ("mrlsp", 3))


def _records(path: Path) -> dict:
    return {
        (r["planner"], r["robots"], r["seed"]): r
        for r in load_results(path)
        if r["world"] == "office"
    }


def tail_cells(
    seeds: Sequence[int], cost: Sequence[float], ref: Sequence[float] | None, known: Mapping
) -> str:
    """The table cells after the failures: tail, worst ratio, and pairing against ``ref``.

    Episodes above 4x the known map ``known`` (seed: cost), the worst ratio to it, and
    against ``ref`` (``None``: the reference row itself, left blank) the seeds better /
    worse and the paired t-test p.
    """
    over = [s for s, c in zip(seeds, cost, strict=True) if c > 4 * known[s]]
    worst = max(c / known[s] for s, c in zip(seeds, cost, strict=True))
    vs = p = ""
    if ref is not None:
        better = sum(c < r - 1e-9 for c, r in zip(cost, ref, strict=True))
        worse = sum(c > r + 1e-9 for c, r in zip(cost, ref, strict=True))
        vs, p = f"{better} / {worse}", f"{stats.ttest_rel(cost, ref).pvalue:.3f}"
    return f"{len(over)} ({', '.join(map(str, over)) or '-'}) | {worst:.2f} | {vs} | {p} |"


def main() -> None:
    """Write compare.md and print it."""
    compare(NETS, HERE, "# Office networks in closed loop, validation maps 1500-1599", __file__)


def compare(
    networks: Mapping[str, str],
    here: Path,
    title: str,
    script: str,
    dirs: Mapping[str, Path] | None = None,
    base: Path = BASE,
    shipped: str | None = None,
) -> None:
    """Write ``here/compare.md`` for ``networks`` (name: description) and print it.

    The sweeps of network ``name`` are the folders ``<dir>/<name>_lsa_lsp*`` and
    ``<dir>/<name>_mrlsp*``, ``<dir>`` being ``dirs[name]`` or ``here``; ``"shipped"`` is
    the records of the leaderboard ``base`` (``results.jsonl``), described by ``shipped``.
    """
    base = _records(base)
    known = {s: r["cost_m"] for (p, k, s), r in base.items() if p == "known_map" and k == 1}
    optimistic = {(k, s): r["cost_m"] for (p, k, s), r in base.items() if p == "optimistic"}
    nets = {"shipped": {(p, k, s): r for (p, k, s), r in base.items()}}
    descriptions = {"shipped": shipped or NETS["shipped"], **networks}
    for name in networks:
        if name == "shipped":
            continue
        recs = {}
        for planner in ("lsa_lsp", "mrlsp"):
            # One folder per planner, or several (``<name>_<planner>_<robots>``).
            root = (dirs or {}).get(name, here)
            for folder in sorted(root.glob(f"{name}_{planner}*")):
                if not (folder / "results.jsonl").exists():
                    continue
                for (p, k, s), r in _records(folder / "results.jsonl").items():
                    if not p.startswith("known_map"):
                        recs[(planner, k, s)] = r
        if recs:
            nets[name] = recs
    seeds = sorted(known)
    made_by = Path(script).resolve().relative_to(HERE.parents[3])
    lines = [
        title,
        "",
        f"Made by `python {made_by}` (module docstring).",
        "Every episode counts (a failed one is charged its elapsed distance); known map",
        f"{st.mean(known.values()):.1f} m, optimistic"
        + " / ".join(f" {st.mean(optimistic[(k, s)] for s in seeds):.1f}" for k in (1, 2, 3))
        + " m (1 / 2 / 3 robots).",
        "",
        "Networks:",
        "",
        *[f"- `{n}`: {descriptions[n]}" for n in nets],
        "",
        "| planner | robots | network | mean [m] | median [m] | failures | > 4x known map (seeds)"
        " | worst ratio | vs shipped: better / worse | paired p |",
        "|---|---:|---|---:|---:|---:|---|---:|---:|---:|",
    ]
    for planner, robots in CASES:
        for name, recs in nets.items():
            if not all((planner, robots, s) in recs for s in seeds):
                continue
            cost = [recs[(planner, robots, s)]["cost_m"] for s in seeds]
            ref = [nets["shipped"][(planner, robots, s)]["cost_m"] for s in seeds]
            fails = sum(not recs[(planner, robots, s)]["success"] for s in seeds)
            lines.append(
                f"| {planner} | {robots} | `{name}` | {st.mean(cost):.1f} | {st.median(cost):.1f} |"
                f" {fails} | {tail_cells(seeds, cost, None if name == 'shipped' else ref, known)}"
            )
    lines += [
        "",
        "MR-LSP's lead over the better of optimistic and LSA-LSP (same network), issue 15's"
        " 13% gate:",
        "",
        "| network | 2 robots | 3 robots |",
        "|---|---:|---:|",
    ]
    for name, recs in nets.items():
        cells = []
        for k in (2, 3):
            if not all(("mrlsp", k, s) in recs and ("lsa_lsp", k, s) in recs for s in seeds):
                cells.append("")
                continue
            m = st.mean(recs[("mrlsp", k, s)]["cost_m"] for s in seeds)
            lsa = st.mean(recs[("lsa_lsp", k, s)]["cost_m"] for s in seeds)
            opt = st.mean(optimistic[(k, s)] for s in seeds)
            cells.append(f"{100 * (1 - m / min(lsa, opt)):.1f}%")
        lines.append(f"| `{name}` | " + " | ".join(cells) + " |")
    atomic_write_text(here / "compare.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
