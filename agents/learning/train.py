"""Train the subgoal-property network: ``python -m agents.learning.train``.

DESIGN.md section 7 (ref): Adam, learning rate 0.002 halved after every epoch, 8 epochs,
batch 32, the loss of :func:`agents.learning.model.subgoal_loss`. The data set
(:mod:`agents.learning.generate`) is split *by map*: a seeded random
``val_fraction`` of the maps is held out, so no validation sample shares a map with a
training sample. After each epoch the validation metrics are computed and logged
(``metrics.jsonl`` beside the checkpoint): ``P_S`` ROC-AUC and accuracy (threshold 0.5),
``R_S`` mean absolute error on positives and ``R_E`` on negatives, both in metres.

Runs are deterministic given ``--seed`` and the number of torch threads.

Example:
    python -m agents.learning.train --data data/office --out agents/learning/weights/office.pt
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import os
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from agents.learning.checkpoint import save_checkpoint
from agents.learning.distill import load_teachers, teacher_labels
from agents.learning.estimator import images_to_tensor, maps_to_tensor
from agents.learning.features import MAP_CONTEXT_SCALES, MAP_CONTEXT_SIZE
from agents.learning.generate import MANIFEST_FILE, MAP_FIELD, check_world_version, load_shards
from agents.learning.labels import LABEL_FIELDS
from agents.learning.model import NetConfig, SubgoalNet, subgoal_loss
from mrlsp_env.checks import check_int, check_number
from mrlsp_env.progress import progress_bar

__all__ = ["TrainSettings", "evaluate", "main", "roc_auc", "split_maps", "train"]

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class TrainSettings:
    """Training settings (the command-line arguments).

    Attributes:
        epochs: Passes over the training maps' samples.
        batch_size: Samples per step.
        learning_rate: Initial Adam learning rate; halved after every epoch.
        lr_decay: Factor applied to the learning rate after each epoch.
        val_fraction: Fraction of maps held out for validation.
        seed: Seed of the split, the initial weights and the batch order.
        threads: torch CPU threads.
        max_samples: Use at most this many training samples (a seeded random subset);
            0 uses all.
        net: The architecture.
        teachers: Checkpoints (or ``"office"``/``"maze"``) of trained networks whose mean
            estimate replaces the training samples' labels (distillation, not in the
            paper; :func:`agents.learning.distill.teacher_labels`); empty trains on the
            labels as generated.
            Validation metrics always use the generated labels.
        success_weight: Factor on the loss's ``R_S`` term, ``> 0`` (1: the reference
            loss; larger asks the shared layers for better success costs, not in the
            paper). The validation loss uses the same factor.
    """

    epochs: int = 8
    batch_size: int = 32
    learning_rate: float = 0.002
    lr_decay: float = 0.5
    val_fraction: float = 0.1
    seed: int = 0
    threads: int = 2
    max_samples: int = 0
    net: NetConfig = field(default_factory=NetConfig)
    teachers: tuple[str, ...] = ()
    success_weight: float = 1.0

    def __post_init__(self) -> None:
        """Check the fields."""
        for name in ("epochs", "batch_size", "threads"):
            check_int(name, getattr(self, name), 1)
        if not 0.0 < self.val_fraction < 1.0:
            raise ValueError(f"val_fraction must be in (0, 1), got {self.val_fraction}")
        if not (self.learning_rate > 0 and 0 < self.lr_decay <= 1):
            raise ValueError(
                f"learning_rate must be > 0 and lr_decay in (0, 1], got "
                f"{self.learning_rate}, {self.lr_decay}"
            )
        if self.max_samples < 0:
            raise ValueError(f"max_samples must be >= 0, got {self.max_samples}")
        if not isinstance(self.teachers, (list, tuple)) or not all(
            isinstance(t, (str, os.PathLike)) for t in self.teachers
        ):
            raise ValueError(
                f"teachers must be a sequence of checkpoint paths, got {self.teachers!r}"
            )
        object.__setattr__(self, "teachers", tuple(str(t) for t in self.teachers))
        check_number("success_weight", self.success_weight, above=0)
        object.__setattr__(self, "success_weight", float(self.success_weight))

    def to_json(self) -> dict[str, Any]:
        """JSON-ready settings."""
        out = asdict(self)
        out["net"] = self.net.to_dict()
        return out


def split_maps(seeds: Sequence[int], val_fraction: float, seed: int) -> tuple[list[int], list[int]]:
    """Split map seeds into ``(train, validation)``; at least one map in each."""
    seeds = sorted(int(s) for s in set(seeds))
    if len(seeds) < 2:
        raise ValueError(
            f"need at least 2 maps to split into train and validation, got {len(seeds)}"
        )
    rng = np.random.default_rng(seed)
    count = min(len(seeds) - 1, max(1, int(round(val_fraction * len(seeds)))))
    val = sorted(int(s) for s in rng.choice(seeds, size=count, replace=False))
    train = [s for s in seeds if s not in set(val)]
    return train, val


def roc_auc(labels: np.ndarray, scores: np.ndarray) -> float:
    """Area under the ROC curve (Mann-Whitney, ties count half); NaN with one class only."""
    labels = np.asarray(labels).astype(bool)
    scores = np.asarray(scores, dtype=np.float64)
    n_pos, n_neg = int(labels.sum()), int((~labels).sum())
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    order = np.argsort(scores, kind="mergesort")
    ranks = np.empty(len(scores), dtype=np.float64)
    sorted_scores = scores[order]
    # Average ranks over ties.
    starts = np.flatnonzero(np.r_[True, sorted_scores[1:] != sorted_scores[:-1]])
    ends = np.r_[starts[1:], len(scores)]
    for lo, hi in zip(starts, ends, strict=True):
        ranks[order[lo:hi]] = 0.5 * (lo + hi - 1) + 1.0
    return float((ranks[labels].sum() - n_pos * (n_pos + 1) / 2.0) / (n_pos * n_neg))


class _Tensors:
    """The samples as torch tensors (images and map crops kept uint8 until a batch is drawn)."""

    def __init__(self, arrays: Mapping[str, np.ndarray], index: np.ndarray) -> None:
        self.images = torch.from_numpy(np.ascontiguousarray(arrays["images"][index]))
        self.maps = (
            torch.from_numpy(np.ascontiguousarray(arrays[MAP_FIELD][index]))
            if MAP_FIELD in arrays
            else None
        )
        self.fields = {
            name: torch.from_numpy(np.ascontiguousarray(arrays[name][index], dtype=np.float32))
            for name in ("positions", *LABEL_FIELDS)
        }

    def __len__(self) -> int:
        return len(self.images)

    def batch(self, rows: torch.Tensor, config: NetConfig) -> tuple[Any, ...]:
        """``(images, positions, maps or None, *labels)`` of ``rows`` for ``config``."""
        labels = tuple(self.fields[name][rows] for name in LABEL_FIELDS)
        maps = None
        if config.map_channels:
            if self.maps is None:
                raise ValueError("this network takes map crops; the data holds none")
            maps = maps_to_tensor(self.maps[rows], config)
        return (
            images_to_tensor(self.images[rows], config.image_shape),
            self.fields["positions"][rows],
            maps,
            *labels,
        )


def evaluate(
    net: SubgoalNet,
    data: _Tensors,
    resolution_m: float,
    batch_size: int = 256,
    success_weight: float = 1.0,
) -> dict[str, float]:
    """Validation metrics of ``net`` on ``data`` (loss, AUC, accuracy, MAE in metres).

    ``success_weight``: the loss's factor on ``R_S`` (:func:`subgoal_loss`).
    """
    net.eval()
    outputs, losses = [], []
    with torch.inference_mode():
        for start in range(0, len(data), batch_size):
            rows = torch.arange(start, min(start + batch_size, len(data)))
            x, pos, maps, *labels = data.batch(rows, net.config)
            out = net(x, pos, maps)
            losses.append(float(subgoal_loss(out, *labels, success_weight)) * len(rows))
            outputs.append(out.numpy())
    out = np.concatenate(outputs) if outputs else np.zeros((0, 3))
    label = data.fields["prob_feasible"].numpy() > 0.5
    prob = 1.0 / (1.0 + np.exp(-out[:, 0]))
    success = data.fields["success_cost"].numpy()
    exploration = data.fields["exploration_cost"].numpy()
    mae_s = (
        np.abs(np.maximum(out[label, 1], 0) - success[label]).mean() if label.any() else math.nan
    )
    mae_e = (
        np.abs(np.maximum(out[~label, 2], 0) - exploration[~label]).mean()
        if (~label).any()
        else math.nan
    )
    return {
        "loss": float(sum(losses) / max(len(data), 1)),
        "auc": roc_auc(label, prob),
        "accuracy": float(((prob > 0.5) == label).mean()) if len(label) else math.nan,
        "success_cost_mae_m": float(mae_s * resolution_m),
        "exploration_cost_mae_m": float(mae_e * resolution_m),
        "positive_fraction": float(label.mean()) if len(label) else math.nan,
        "samples": len(data),
    }


def _resolution_m(data_settings: Mapping[str, Any]) -> float:
    from mrlsp_env.worlds import spec

    config = spec(data_settings["world"]).config(small=bool(data_settings.get("small")))
    return float(config.resolution_m)


#: Data settings that every folder of one training run must share.
_SHARED_DATA_SETTINGS = (
    "world",
    "world_version",
    "small",
    "image_shape",
    "camera_shape",
    "frontiers",
)


def _read_data(
    folders: Sequence[Path],
) -> tuple[list[dict[str, Any]], list[int]]:
    """The folders' manifests and the union of their map seeds; check they fit together."""
    manifests = []
    for folder in folders:
        path = folder / MANIFEST_FILE
        if not path.exists():
            raise FileNotFoundError(
                f"{path} not found; run `python -m agents.learning.generate` first"
            )
        manifest = json.loads(path.read_text(encoding="utf-8"))
        check_world_version(path, manifest["settings"])
        manifests.append(manifest)
    first = manifests[0]["settings"]
    for folder, manifest in zip(folders[1:], manifests[1:], strict=True):
        for name in _SHARED_DATA_SETTINGS:
            if manifest["settings"].get(name) != first.get(name):
                raise ValueError(
                    f"{folder} holds data with {name}={manifest['settings'].get(name)!r}, "
                    f"{folders[0]} with {first.get(name)!r}; one network trains on data of "
                    f"the same {', '.join(_SHARED_DATA_SETTINGS)}"
                )
    seeds = sorted({int(s) for m in manifests for s in m["maps"]})
    return manifests, seeds


def train(
    data_dir: str | os.PathLike[str] | Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    settings: TrainSettings,
    progress: bool = True,
) -> dict[str, Any]:
    """Train a network on the data set in ``data_dir``; save the checkpoint to ``out``.

    Args:
        data_dir: A generator folder, or several (for example the optimistic planner's
            data and DAgger data of a learned driver on the same maps). Several folders
            must share the world and image settings; the train/validation split is by
            map over the union of their seeds, so a map's samples from every folder fall
            on the same side.
        out: Checkpoint path.
        settings: Training settings.
        progress: Show progress bars when stderr is a terminal.

    Returns:
        The metadata stored in the checkpoint (settings, data, split, per-epoch metrics,
        wall times). The per-epoch log is also written to ``<out>.metrics.jsonl``.
    """
    from mrlsp_env.io import atomic_write_text

    started = time.perf_counter()
    torch.set_num_threads(settings.threads)
    torch.manual_seed(settings.seed)
    if isinstance(data_dir, (str, os.PathLike)):
        folders = [Path(data_dir)]
    else:
        folders = [Path(d) for d in data_dir]
    if not folders or len(set(folders)) != len(folders):
        raise ValueError(f"name each data folder once, got {[str(f) for f in folders]}")
    manifests, seeds = _read_data(folders)
    data_settings = manifests[0]["settings"]
    world = data_settings["world"]
    resolution = _resolution_m(data_settings)
    teachers = load_teachers(settings.teachers, world) if settings.teachers else None
    train_maps, val_maps = split_maps(seeds, settings.val_fraction, settings.seed)
    parts = [load_shards(folder) for folder in folders]
    has_maps = all(MAP_FIELD in p for p in parts)
    if settings.net.map_channels and not has_maps:
        raise ValueError(
            f"the network takes map crops, but {', '.join(map(str, folders))} hold none in "
            "every folder; generate the data with --map-context"
        )
    names = [n for n in parts[0] if n != MAP_FIELD or settings.net.map_channels]
    arrays = {name: np.concatenate([p[name] for p in parts]) for name in names}
    if settings.net.map_channels:
        shape = tuple(arrays[MAP_FIELD].shape[1:])
        want = (settings.net.map_size, settings.net.map_size, settings.net.map_channels)
        if shape != want:
            raise ValueError(f"the data's map crops are {shape}, the network takes {want}")
    del parts
    in_val = np.isin(arrays["seed"], val_maps)
    train_index = np.flatnonzero(~in_val)
    if settings.max_samples and len(train_index) > settings.max_samples:
        rng = np.random.default_rng(settings.seed)
        train_index = np.sort(rng.choice(train_index, settings.max_samples, replace=False))
    train_data = _Tensors(arrays, train_index)
    val_data = _Tensors(arrays, np.flatnonzero(in_val))
    del arrays
    if len(train_data) == 0 or len(val_data) == 0:
        raise ValueError(
            f"{', '.join(map(str, folders))}: the split left {len(train_data)} training and "
            f"{len(val_data)} validation samples; generate more maps"
        )
    distillation = None
    if teachers is not None:
        distilled = time.perf_counter()
        distillation = {"teachers": list(settings.teachers)}
        distillation.update(teacher_labels(train_data, teachers))
        distillation["wall_s"] = round(time.perf_counter() - distilled, 1)
        _log.info(
            "teacher labels for %d samples in %.0f s (agreement with the labels %.3f)",
            distillation["samples"],
            distillation["wall_s"],
            distillation["agreement"],
        )
    net = SubgoalNet(settings.net)
    optimiser = torch.optim.Adam(net.parameters(), lr=settings.learning_rate)
    schedule = torch.optim.lr_scheduler.StepLR(optimiser, step_size=1, gamma=settings.lr_decay)
    generator = torch.Generator().manual_seed(settings.seed)
    log_path = Path(str(out) + ".metrics.jsonl")
    history: list[dict[str, Any]] = []
    log_lines: list[str] = []
    steps_per_epoch = math.ceil(len(train_data) / settings.batch_size)
    for epoch in range(settings.epochs):
        net.train()
        epoch_started = time.perf_counter()
        order = torch.randperm(len(train_data), generator=generator)
        bar = progress_bar(
            steps_per_epoch, f"epoch {epoch + 1}/{settings.epochs}", "batch", progress
        )
        total = 0.0
        for k in range(steps_per_epoch):
            rows = order[k * settings.batch_size : (k + 1) * settings.batch_size]
            x, pos, maps, *labels = train_data.batch(rows, settings.net)
            loss = subgoal_loss(net(x, pos, maps), *labels, settings.success_weight)
            optimiser.zero_grad(set_to_none=True)
            loss.backward()
            optimiser.step()
            total += loss.item() * len(rows)
            bar.update(1)
            if k % 50 == 0:
                bar.set_postfix(loss=f"{loss.item():.4f}")
        bar.close()
        lr = optimiser.param_groups[0]["lr"]
        schedule.step()
        metrics = evaluate(net, val_data, resolution, success_weight=settings.success_weight)
        record = {
            "epoch": epoch + 1,
            "lr": lr,
            "train_loss": total / len(train_data),
            "epoch_s": round(time.perf_counter() - epoch_started, 2),
            **{f"val_{k}": v for k, v in metrics.items()},
        }
        history.append(record)
        log_lines.append(json.dumps(record, sort_keys=True))
        atomic_write_text(log_path, "\n".join(log_lines) + "\n")
        _log.info(
            "epoch %d: train loss %.4f, val loss %.4f, AUC %.3f, acc %.3f, R_S MAE %.2f m, "
            "R_E MAE %.2f m (%.0f s)",
            epoch + 1,
            record["train_loss"],
            metrics["loss"],
            metrics["auc"],
            metrics["accuracy"],
            metrics["success_cost_mae_m"],
            metrics["exploration_cost_mae_m"],
            record["epoch_s"],
        )
    metadata = {
        "world": world,
        "data": _data_metadata(folders, manifests, seeds),
        "split": {
            "train_maps": len(train_maps),
            "val_maps": val_maps,
            "train_samples": len(train_data),
            "val_samples": len(val_data),
        },
        "training": settings.to_json(),
        "distillation": distillation,
        "history": history,
        "final": history[-1],
        "train_wall_s": round(time.perf_counter() - started, 1),
        "torch": torch.__version__,
        "command": " ".join(["python -m agents.learning.train", *sys.argv[1:]]),
    }
    save_checkpoint(out, net, world, metadata)
    return metadata


def _data_metadata(
    folders: Sequence[Path], manifests: Sequence[Mapping[str, Any]], seeds: Sequence[int]
) -> dict[str, Any]:
    """What the checkpoint records of its data (the model card reads it)."""

    def one(folder: Path, manifest: Mapping[str, Any], seeds: Sequence[int]) -> dict[str, Any]:
        return {
            "folder": str(folder),
            "settings": manifest["settings"],
            "maps": len(seeds),
            "seed_range": [seeds[0], seeds[-1]],
            "samples_total": int(manifest.get("total_samples", 0)),
            "generation_cpu_s": manifest.get("generation_cpu_s"),
            # Wall time and workers of the generator's last run, for the model card.
            "generation": manifest.get("last_run"),
        }

    if len(folders) == 1:
        return one(folders[0], manifests[0], seeds)
    each = [
        one(f, m, sorted(int(s) for s in m["maps"]))
        for f, m in zip(folders, manifests, strict=True)
    ]
    cpu = [e["generation_cpu_s"] for e in each]
    return {
        "folder": ", ".join(str(f) for f in folders),
        "settings": manifests[0]["settings"],
        "maps": len(seeds),
        "seed_range": [seeds[0], seeds[-1]],
        "samples_total": sum(e["samples_total"] for e in each),
        "generation_cpu_s": None if None in cpu else round(sum(cpu), 2),
        "generation": None,
        "folders": each,
    }


def _net_config(base: NetConfig, stem_stride: int, map_context: bool = False) -> NetConfig:
    """``base`` with ``stem_stride`` (its input enlarged by the same factor) and a map input."""
    if map_context:
        base = dataclasses.replace(
            base, map_channels=2 * len(MAP_CONTEXT_SCALES), map_size=MAP_CONTEXT_SIZE
        )
    if stem_stride == base.stem_stride:
        return base
    scale = stem_stride / base.stem_stride
    height, width = (int(v * scale) for v in base.image_shape)
    return dataclasses.replace(base, image_shape=(height, width), stem_stride=stem_stride)


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(
        prog="python -m agents.learning.train", description=__doc__.split("\n\n")[0]
    )
    defaults = TrainSettings()
    parser.add_argument(
        "--data",
        type=Path,
        nargs="+",
        required=True,
        help="data folder(s) of the generator (several: trained on their union)",
    )
    parser.add_argument("--out", type=Path, required=True, help="checkpoint path (.pt)")
    parser.add_argument("--epochs", type=int, default=defaults.epochs)
    parser.add_argument("--batch-size", type=int, default=defaults.batch_size)
    parser.add_argument("--lr", type=float, default=defaults.learning_rate)
    parser.add_argument("--val-fraction", type=float, default=defaults.val_fraction)
    parser.add_argument("--seed", type=int, default=defaults.seed)
    parser.add_argument("--threads", type=int, default=defaults.threads)
    parser.add_argument("--max-samples", type=int, default=0, help="cap on training samples")
    parser.add_argument(
        "--stem-stride",
        type=int,
        choices=(1, 2),
        default=defaults.net.stem_stride,
        help="2: the network takes the stored 32 x 128 images through a stride-2 first "
        "convolution (default 1: 16 x 64 area-averaged images)",
    )
    parser.add_argument(
        "--map-context",
        action="store_true",
        help="the network also takes the team map around each subgoal (data made with "
        "generate --map-context; not in the paper)",
    )
    parser.add_argument(
        "--teachers",
        nargs="+",
        default=(),
        metavar="WEIGHTS",
        help="train on the mean estimate of these trained networks instead of the "
        "generated labels (distillation; not in the paper)",
    )
    parser.add_argument(
        "--success-weight",
        type=float,
        default=defaults.success_weight,
        help="factor on the loss's R_S term (default 1: the reference loss; not in the paper)",
    )
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        settings = TrainSettings(
            epochs=args.epochs,
            batch_size=args.batch_size,
            learning_rate=args.lr,
            val_fraction=args.val_fraction,
            seed=args.seed,
            threads=args.threads,
            max_samples=args.max_samples,
            net=_net_config(defaults.net, args.stem_stride, args.map_context),
            teachers=tuple(args.teachers),
            success_weight=args.success_weight,
        )
        metadata = train(args.data, args.out, settings, not args.no_progress)
    except (ValueError, FileNotFoundError) as err:
        parser.error(str(err))
    final = metadata["final"]
    _log.info(
        "saved %s: val AUC %.3f, %.0f s", args.out, final["val_auc"], metadata["train_wall_s"]
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
