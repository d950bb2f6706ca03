"""Held-out P_S ROC-AUC of the distilled network beside its three teachers and their mean.

Scores as ``inflated_data_office/held_out.py`` does (same 50 held-out maps, both frontier
kinds), with ``office_distilled.pt`` beside this file added. Writes ``held_out.md`` here.

Run from the repository root: ``python benchmarks/results/sweeps/distilled_office/held_out.py
DATA_RAW DATA_INFLATED`` (this run: ``data/office /work/data_inflated/office``).
"""

from pathlib import Path

HERE = Path(__file__).resolve().parent

if __name__ == "__main__":
    from benchmarks.results.sweeps.inflated_data_office import held_out

    held_out.main({"distilled": str(HERE / "office_distilled.pt")}, HERE, __file__)
