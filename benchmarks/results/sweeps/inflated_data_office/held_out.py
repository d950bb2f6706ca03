"""Held-out P_S ROC-AUC of the ensemble's members and of their mean.

All three networks were trained with split seed 0 on seeds 1000-1499 and hold out the
same 50 maps (their metadata's ``split``), so each is scored on the samples of those maps
in both data sets: DESIGN.md's frontiers (``data/office``, the shipped data) and the
planners' default frontiers (``--inflated-frontiers``). Writes ``held_out.md``.

Run from the repository root: ``python benchmarks/results/sweeps/inflated_data_office/held_out.py
DATA_RAW DATA_INFLATED`` (the two data folders; this run: ``data/office
/work/data_inflated/office``).
"""

import sys
from pathlib import Path

import numpy as np

from agents.learning.checkpoint import load_checkpoint
from agents.learning.estimator import EnsembleEstimator, SubgoalEstimator
from agents.learning.generate import load_shards
from agents.learning.train import roc_auc
from mrlsp_env.io import atomic_write_text

HERE = Path(__file__).resolve().parent
SWEEPS = HERE.parent
MEMBERS = {
    "shipped": "agents/learning/weights/office.pt",
    "s1": str(SWEEPS / "stem_office" / "office_s1.pt"),
    "inflated": str(HERE / "office_inflated.pt"),
}


def main(extra: dict[str, str] | None = None, here: Path = HERE, script: str = __file__) -> None:
    """Score each network and the ensemble on both held-out sets; write held_out.md.

    ``extra`` (name: checkpoint) are scored too, after the ensemble, and must hold out the
    same maps; ``held_out.md`` is written in ``here``, naming ``script`` as its command.
    """
    raw, inflated = sys.argv[1:3]
    held = None
    for path in [*MEMBERS.values(), *(extra or {}).values()]:
        maps = load_checkpoint(path)[1]["metadata"]["split"]["val_maps"]
        assert held is None or maps == held, "the networks hold out different maps"
        held = maps
    estimators = {name: SubgoalEstimator.load(path) for name, path in MEMBERS.items()}
    estimators["ensemble"] = EnsembleEstimator(list(estimators.values()))
    for name, path in (extra or {}).items():
        estimators[name] = SubgoalEstimator.load(path)
    rows = ["| network | DESIGN.md frontiers | planners' frontiers |", "|---|---:|---:|"]
    scores = {}
    for label, folder in (("raw", raw), ("inflated", inflated)):
        data = load_shards(folder, held)
        for name, est in estimators.items():
            probs = [
                est.estimate(data["images"][k : k + 512], data["positions"][k : k + 512])[0]
                for k in range(0, len(data["images"]), 512)
            ]
            scores[(name, label)] = roc_auc(data["prob_feasible"] > 0.5, np.concatenate(probs))
        scores[("n", label)] = len(data["images"])
    for name in estimators:
        rows.append(
            f"| `{name}` | {scores[(name, 'raw')]:.4f} | {scores[(name, 'inflated')]:.4f} |"
        )
    text = "\n".join(
        [
            "# Held-out P_S ROC-AUC, office (50 maps of 1000-1499 that no member trained on)",
            "",
            f"Made by `python {Path(script).resolve().relative_to(SWEEPS.parents[2])} {raw}"
            f" {inflated}`"
            f" (module docstring); {scores[('n', 'raw')]:,} and {scores[('n', 'inflated')]:,}"
            " samples.",
            "",
            *rows,
        ]
    )
    atomic_write_text(here / "held_out.md", text + "\n")
    print(text)


if __name__ == "__main__":
    main()
