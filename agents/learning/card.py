"""Write the model card of the shipped weights: ``python -m agents.learning.card``.

Reads the metadata stored in ``agents/learning/weights/{office,maze}.pt`` (data set,
split, settings, per-epoch validation metrics, wall times) and, when the data folders are
still there, their manifests (generation wall time), and writes
``agents/learning/weights/README.md``. Everything in the card comes from those files, so
the card always matches the weights.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.learning.checkpoint import load_checkpoint
from agents.learning.estimator import WEIGHTS_DIR, shipped_weights

__all__ = ["main", "model_card"]

#: The validation target of the learning issue.
AUC_TARGET = 0.85


def _fmt(value: Any, digits: int = 3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def _world_section(world: str, path: Path, data_root: Path) -> list[str]:
    net, info = load_checkpoint(path)
    meta = info["metadata"]
    data = meta["data"]
    split = meta["split"]
    training = meta["training"]
    final = meta["final"]
    manifest_path = data_root / world / "manifest.json"
    generation, cpu_s = data.get("generation"), data["generation_cpu_s"]
    if generation is None and manifest_path.exists():
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        # Only the folder the weights were trained on (a regenerated one may differ).
        if manifest.get("total_samples") == data["samples_total"]:
            generation = manifest.get("last_run")
            cpu_s = manifest.get("generation_cpu_s", cpu_s)
    params = sum(p.numel() for p in net.parameters())
    lo, hi = data["seed_range"]
    maps = data["settings"].get("map_context")
    lines = [
        f"## {world}",
        "",
        f"- File: `{path.name}` ({path.stat().st_size / 1e6:.2f} MB), weights SHA-256 "
        f"`{info['sha256'][:16]}...`; {params:,} parameters; torch {meta.get('torch')}.",
        f"- Data: `python -m agents.learning.generate --world {world} --seeds {lo}-{hi} "
        f"--out data/{world}{' --map-context' if maps else ''}"
        f"{' --inflated-frontiers' if data['settings'].get('frontiers') else ''}`"
        " (defaults: 1 robot, "
        "optimistic planner, max 1000 steps per map, "
        f"images {data['settings']['image_shape'][0]} x {data['settings']['image_shape'][1]} "
        f"from the {data['settings']['camera_shape'][0]} x {data['settings']['camera_shape'][1]}"
        f" panorama): {data['maps']} maps, {data['samples_total']:,} samples, of {world}"
        f" generator {data['settings'].get('world_version', 1)}.",
    ]
    if net.config.map_channels:
        lines.append(
            f"- Map context (not in the paper): the network also takes the team map around "
            f"each subgoal, {net.config.map_size} x {net.config.map_size} pixels at "
            f"{' and '.join(map(str, maps['scales']))} cells per pixel "
            "(`agents.learning.features.map_context`)."
        )
    if generation:
        lines.append(
            f"- Data generation time: {generation['wall_s'] / 60:.1f} min wall with "
            f"{generation['workers']} worker process"
            f"{'es' if generation['workers'] != 1 else ''} ({cpu_s / 60:.1f} "
            "worker-minutes in total)."
        )
    lines += [
        f"- Training: `{meta['command']}` - seed {training['seed']}, {training['epochs']} "
        f"epochs, batch {training['batch_size']}, Adam lr {training['learning_rate']} x "
        f"{training['lr_decay']} per epoch, {training['threads']} torch thread(s); "
        f"{split['train_samples']:,} training samples "
        + (
            f"(a seeded random subset of the {split['train_maps']} training maps' samples)"
            if training.get("max_samples")
            else f"(all samples of {split['train_maps']} training maps)"
        )
        + f", validation on {len(split['val_maps'])} held-out maps "
        f"({split['val_samples']:,} samples).",
        f"- Training time: {meta['train_wall_s'] / 60:.1f} min wall on this machine "
        "(including loading the data and the per-epoch validation).",
    ]
    success_weight = float(training.get("success_weight", 1.0))
    if success_weight != 1.0:
        lines.append(
            f"- Loss (not in the paper): the `R_S` term weighted x {success_weight:g} "
            "(`--success-weight`); the loss columns below include that factor."
        )
    distillation = meta.get("distillation")
    if distillation:
        teachers = distillation["teachers"]
        lines.append(
            f"- Labels (distillation, not in the paper): each training sample's labels are "
            f"the mean estimate of {len(teachers)} network{'s' if len(teachers) != 1 else ''}"
            f" ({', '.join(f'`{t}`' for t in teachers)}; `agents/learning/distill.py`), "
            f"whose `P_S` agreed with the generated label on {distillation['agreement']:.1%}"
            " of them; the validation metrics score the generated labels."
        )
    lines += [
        "",
        "| epoch | lr | train loss | val loss | val P_S ROC-AUC | val P_S accuracy |"
        " val R_S MAE [m] | val R_E MAE [m] | epoch [s] |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for h in meta["history"]:
        lines.append(
            f"| {h['epoch']} | {h['lr']:.5f} | {h['train_loss']:.4f} | {h['val_loss']:.4f} | "
            f"{h['val_auc']:.3f} | {h['val_accuracy']:.3f} | {h['val_success_cost_mae_m']:.2f}"
            f" | {h['val_exploration_cost_mae_m']:.2f} | {h['epoch_s']:.0f} |"
        )
    met = final["val_auc"] >= AUC_TARGET
    lines += [
        "",
        f"Validation P_S ROC-AUC {final['val_auc']:.3f}: target {AUC_TARGET} "
        + ("met." if met else f"missed by {AUC_TARGET - final['val_auc']:.3f}.")
        + f" Positives are {final['val_positive_fraction']:.1%} of the validation samples.",
        "",
    ]
    return lines


def model_card(worlds: Sequence[str] = ("office", "maze"), data_root: Path = Path("data")) -> str:
    """The model card text for the shipped weights of ``worlds``."""
    lines = [
        "# Shipped subgoal-property networks (model card)",
        "",
        "One `SubgoalNet` per world (`agents/learning/model.py`), estimating for a subgoal "
        "(frontier) seen in the robot's panorama: `P_S` (probability that the goal is "
        "reached through it), `R_S` (extra cost beyond the optimistic distance on success) "
        "and `R_E` (cost of exploring beyond it and coming back on failure), DESIGN.md "
        "section 7. Load with `agents.learning.estimator.SubgoalEstimator.load(world)`; the "
        "files are weights-only (`torch.load(path, weights_only=True)`) and carry their "
        "network config, training metadata and a checksum (`agents/learning/checkpoint.py`).",
        "",
        "Inputs: the 128 x 512 panorama rolled so the subgoal's bearing is the centre column,"
        " area-averaged to 32 x 128 for storage and to 16 x 64 at the network's input, and "
        "the subgoal and goal positions in the rolled view's frame (`agents/learning/"
        "features.py`). Labels from the true map (`agents/learning/labels.py`). The paper's "
        "network takes the full 128 x 512 image through 4 + 9 convolutions and 5 fully "
        "connected layers; this one is smaller (2 + 6 convolutions, 4 fully connected "
        "layers) so that it trains in minutes on 2 CPU cores.",
        "",
        "Training maps are seeds 1000-1499 (never the test maps 2000-2099). The validation "
        "split is by map: no validation sample shares a map with a training sample.",
        "",
        "Regenerate this card with `python -m agents.learning.card` after training.",
        "",
    ]
    for world in worlds:
        path = shipped_weights(world)
        if path.exists():
            lines += _world_section(world, path, data_root)
        else:
            lines += [f"## {world}", "", "No weights shipped yet.", ""]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Write ``agents/learning/weights/README.md`` (or ``--out``)."""
    from mrlsp_env.io import atomic_write_text

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path, default=Path("data"), help="data folders' root")
    parser.add_argument("--out", type=Path, default=WEIGHTS_DIR / "README.md")
    parser.add_argument(
        "--notes",
        type=Path,
        default=WEIGHTS_DIR / "NOTES.md",
        help="Markdown appended to the card (default weights/NOTES.md, when present)",
    )
    args = parser.parse_args(argv)
    text = model_card(data_root=args.data)
    if args.notes and args.notes.exists():
        text += "\n" + args.notes.read_text(encoding="utf-8")
    atomic_write_text(args.out, text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
