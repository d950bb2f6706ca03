"""The three-network ensemble distilled into one office network, closed loop on 1500-1599.

- ``distilled``: ``office_distilled.pt`` beside this file, trained with the shipped recipe
  (seeds 1000-1499, split seed 0, 8 epochs) on the samples of the planners' default
  frontiers (``/work/data_inflated/office``, made as ``inflated_data_office/compare.py``
  says), their labels replaced by the mean estimate of the shipped network,
  ``stem_office/office_s1.pt`` and ``inflated_data_office/office_inflated.pt``:
  ``python -m agents.learning.train --data /work/data_inflated/office --out
  benchmarks/results/sweeps/distilled_office/office_distilled.pt --threads 2
  --no-progress --teachers agents/learning/weights/office.pt
  benchmarks/results/sweeps/stem_office/office_s1.pt
  benchmarks/results/sweeps/inflated_data_office/office_inflated.pt`` (commit efa9be3).
  Sweeps ``distilled_*`` (commands in each ``run_info.json``; their ``weights`` path held
  this same file).
- ``ensemble``: the teachers' mean itself, the sweeps of ``inflated_data_office/``.

Compared seed for seed with the validation leaderboard (``shipped``: commit 498f867, the
same decision code) by :func:`stem_office.compare.compare`. Writes ``compare.md``.

Run from the repository root: ``python benchmarks/results/sweeps/distilled_office/compare.py``.
"""

from pathlib import Path

HERE = Path(__file__).resolve().parent
NETS = {
    "ensemble": "mean of the shipped network, `stem_office/office_s1.pt` and"
    " `inflated_data_office/office_inflated.pt` (three networks' time)",
    "distilled": "`office_distilled.pt`: one network trained on the ensemble's estimates of"
    " the planners' default frontiers (one network's time)",
}


if __name__ == "__main__":
    from benchmarks.results.sweeps.stem_office import compare as stem

    stem.compare(
        NETS,
        HERE,
        "# The office ensemble distilled into one network, validation maps 1500-1599",
        __file__,
        dirs={"ensemble": HERE.parent / "inflated_data_office"},
        shipped="the shipped `office.pt` (DESIGN.md-frontier data), validation leaderboard"
        " at 498f867",
    )
