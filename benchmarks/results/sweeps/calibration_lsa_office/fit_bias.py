"""Fit the P_S logit bias of issue 15 on the office checkpoint's held-out maps.

Run from the repository root, after ``python -m agents.learning.generate --world office
--seeds 1000-1499 --out data/office`` (the shipped weights' data)::

    python benchmarks/results/sweeps/calibration_lsa_office/fit_bias.py

It prints the reliability table (predicted P_S against the feasible share, by decile)
and the bias on the logit that minimises the log loss over the checkpoint's
``split.val_maps`` (50 maps of the training range; no validation or test map).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from agents.learning import train
from agents.learning.checkpoint import load_checkpoint
from agents.learning.estimator import shipped_weights
from agents.learning.generate import load_shards


def log_loss(labels: np.ndarray, logits: np.ndarray) -> float:
    """Mean binary cross-entropy of ``sigmoid(logits)`` against ``labels``."""
    q = np.clip(1.0 / (1.0 + np.exp(-logits)), 1e-6, 1 - 1e-6)
    return float(-(labels * np.log(q) + (1 - labels) * np.log(1 - q)).mean())


def main() -> None:
    """Print the reliability table and the fitted bias."""
    net, info = load_checkpoint(shipped_weights("office"))
    maps = sorted(info["metadata"]["split"]["val_maps"])
    arrays = load_shards(Path("data/office"), maps)
    data = train._Tensors(arrays, np.arange(len(arrays["seed"])))
    net.eval()
    torch.set_num_threads(1)
    chunks = []
    with torch.inference_mode():
        for start in range(0, len(data), 512):
            rows = torch.arange(start, min(start + 512, len(data)))
            x, pos, *_ = data.batch(rows, net.config)
            chunks.append(net(x, pos).numpy()[:, 0])
    logits = np.concatenate(chunks).astype(np.float64)
    labels = (data.fields["prob_feasible"].numpy() > 0.5).astype(np.float64)
    prob = 1.0 / (1.0 + np.exp(-logits))
    print(f"{len(labels)} samples of {len(maps)} maps, {labels.mean():.3f} feasible")
    edges = np.linspace(0.0, 1.0, 11)
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        inside = (prob >= lo) & (prob < hi)
        if inside.any():
            print(
                f"P in [{lo:.1f}, {hi:.1f}): {inside.sum():6d} samples, mean P"
                f" {prob[inside].mean():.3f}, feasible {labels[inside].mean():.3f}"
            )
    biases = np.linspace(-3.0, 1.0, 81)
    losses = [log_loss(labels, logits + b) for b in biases]
    best = int(np.argmin(losses))
    print(f"log loss {log_loss(labels, logits):.3f} as is, {losses[best]:.3f} with bias")
    print(f"bias {biases[best]:.2f}")


if __name__ == "__main__":
    main()
