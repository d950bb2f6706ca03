"""Office networks for the planners' default frontiers, in closed loop on maps 1500-1599.

- ``inflated``: ``office_inflated.pt`` beside this file, the shipped training recipe on
  samples of the frontiers the planners take by default (inflated, not grouped), not
  DESIGN.md's. Data: ``python -m agents.learning.generate --world office --seeds
  1000-1499 --out /work/data_inflated/office --inflated-frontiers --workers 2
  --no-progress`` (commit 470ab90; 500 maps, 118,183 samples, 17.2 min with 2 workers);
  training: ``python -m agents.learning.train --data /work/data_inflated/office --out
  work/office_inflated.pt --threads 1 --no-progress`` (25.6 min beside other jobs). Sweeps
  ``inflated_lsa_lsp_*`` and ``inflated_mrlsp_*`` (commands in each ``run_info.json``;
  their ``weights`` path held this same file).
- ``ensemble``: the mean ``P_S``, ``R_S`` and ``R_E`` of the shipped network,
  ``stem_office/office_s1.pt`` and ``office_inflated.pt`` (``ensemble.py`` beside this
  file); sweeps ``ensemble_*``.

Compared seed for seed with the validation leaderboard (``shipped``: commit 498f867, the
same decision code) by :func:`stem_office.compare.compare`. Writes ``compare.md``.

Run from the repository root: ``python benchmarks/results/sweeps/inflated_data_office/compare.py``.
"""

from pathlib import Path

HERE = Path(__file__).resolve().parent
NETS = {
    "inflated": "`office_inflated.pt`: stride 1, seed 0, 118,183 samples of the planners'"
    " default frontiers (inflated, not grouped); held-out AUC 0.979 (its own split)",
    "ensemble": "mean of the shipped network, `stem_office/office_s1.pt` and `office_inflated.pt`",
}


if __name__ == "__main__":
    from benchmarks.results.sweeps.stem_office import compare as stem

    stem.compare(
        NETS,
        HERE,
        "# Office networks for the planners' default frontiers, validation maps 1500-1599",
        __file__,
        shipped="the shipped `office.pt` (DESIGN.md-frontier data), validation leaderboard"
        " at 498f867",
    )
