"""Held-out estimates of the office networks trained with a heavier ``R_S`` loss term.

Every network here was trained with split seed 0 on seeds 1000-1499 and holds out the same
50 maps (their metadata's ``split``). Each is scored on those maps' samples of the shipped
data (``data/office``, DESIGN.md's frontiers): ``P_S`` ROC-AUC, and the error of ``R_S``
on the feasible samples, overall and by the size of the true ``R_S`` (the extra cost
beyond the optimistic distance), where a network that reads every hallway as short is
wrong, and the share of feasible samples whose ``R_S`` is read 25 m or more too long or
too short. ``map_s0``, the network of ``map_office/`` that also sees the team map around the
subgoal, is scored on the same samples with their map crops (``data/office_map``, made
by the same command with ``--map-context``). Writes ``held_out.md``.

Run from the repository root: ``python
benchmarks/results/sweeps/success_weight_office/held_out.py data/office data/office_map``.
"""

import sys
from pathlib import Path

import numpy as np

from agents.learning.checkpoint import load_checkpoint
from agents.learning.estimator import SubgoalEstimator
from agents.learning.generate import MAP_FIELD, load_shards
from agents.learning.train import roc_auc
from mrlsp_env.io import atomic_write_text

HERE = Path(__file__).resolve().parent
SWEEPS = HERE.parent
NETWORKS = {
    "shipped (weight 1)": "agents/learning/weights/office.pt",
    "s1 (weight 1)": str(SWEEPS / "stem_office" / "office_s1.pt"),
    "weight 4": str(HERE / "office_sw4.pt"),
    "weight 16": str(HERE / "office_sw16.pt"),
    "map_s0 (weight 1, team map)": str(SWEEPS / "map_office" / "office_map_s0.pt"),
}
#: Bins of the true R_S [m] (office cells are 0.5 m).
BINS_M = ((0.0, 5.0), (5.0, 20.0), (20.0, 50.0), (50.0, float("inf")))
RESOLUTION_M = 0.5
#: An R_S error this large [m] counts as gross (the length of a room's side or more).
GROSS_M = 25.0


def main() -> None:
    """Score each network on the held-out samples; write held_out.md."""
    folder, map_folder = sys.argv[1:3]
    held = None
    networks = {name: path for name, path in NETWORKS.items() if Path(path).exists()}
    for path in networks.values():
        maps = load_checkpoint(path)[1]["metadata"]["split"]["val_maps"]
        assert held is None or maps == held, "the networks hold out different maps"
        held = maps
    data = load_shards(folder, held)
    map_data = load_shards(map_folder, held)
    assert np.array_equal(map_data["success_cost"], data["success_cost"]), "other samples"
    feasible = data["prob_feasible"] > 0.5
    truth = data["success_cost"][feasible] * RESOLUTION_M
    bins = [(lo <= truth) & (truth < hi) for lo, hi in BINS_M]
    head = (
        ["network", "P_S AUC", "R_S MAE [m]"]
        + [
            f"R_S {lo:g}-{hi:g} m: MAE (mean error), {int(b.sum())}"
            for (lo, hi), b in zip(BINS_M, bins, strict=True)
        ]
        + [f"read >= {GROSS_M:g} m too long / too short"]
    )
    rows = ["| " + " | ".join(head) + " |", "|---|" + "---:|" * (len(head) - 1)]
    for name, path in networks.items():
        est = SubgoalEstimator.load(path)
        source = map_data if est.map_context else data
        parts = [
            est.estimate(
                source["images"][k : k + 512],
                source["positions"][k : k + 512],
                source[MAP_FIELD][k : k + 512] if est.map_context else None,
            )
            for k in range(0, len(data["images"]), 512)
        ]
        prob = np.concatenate([p[0] for p in parts])
        success = np.concatenate([p[1] for p in parts])[feasible] * RESOLUTION_M
        error = success - truth
        cells = [f"`{name}`", f"{roc_auc(feasible, prob):.4f}", f"{np.abs(error).mean():.2f}"]
        cells += [f"{np.abs(error[b]).mean():.1f} ({error[b].mean():+.1f})" for b in bins]
        cells.append(f"{(error >= GROSS_M).mean():.1%} / {(error <= -GROSS_M).mean():.1%}")
        rows.append("| " + " | ".join(cells) + " |")
    text = "\n".join(
        [
            "# Held-out estimates, office (50 maps of 1000-1499 that no network trained on)",
            "",
            f"Made by `python {Path(__file__).resolve().relative_to(SWEEPS.parents[2])} {folder}"
            f" {map_folder}`"
            f" (module docstring); {len(feasible):,} samples, {int(feasible.sum()):,} feasible."
            " R_S columns: feasible samples binned by their true R_S; mean error is"
            " estimate minus truth (negative: the network reads the way as shorter).",
            "",
            *rows,
        ]
    )
    atomic_write_text(HERE / "held_out.md", text + "\n")
    print(text)


if __name__ == "__main__":
    main()
