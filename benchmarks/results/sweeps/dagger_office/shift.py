"""Is the shipped office network worse on the states a learned planner reaches itself?

Scores ``agents/learning/weights/office.pt`` on the held-out maps of its own training split
(``split.val_maps`` in the checkpoint) that both data sets hold (seeds up to 1249): the
samples of the optimistic planner's runs (``data/office``, what it was trained on) and
of LSA-LSP's own runs with the same weights (``data/office_dagger_lsa``, made by
``python -m agents.learning.generate --world office --seeds 1000-1249 --driver lsa_lsp
--out data/office_dagger_lsa``). Writes ``shift.json`` next to this file.

Run from the repository root: ``python benchmarks/results/sweeps/dagger_office/shift.py``.
"""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import torch

from agents.learning.checkpoint import load_checkpoint
from agents.learning.estimator import images_to_tensor
from agents.learning.generate import load_shards
from agents.learning.train import roc_auc

torch.set_num_threads(1)
net, info = load_checkpoint("agents/learning/weights/office.pt")
held_out = [s for s in info["metadata"]["split"]["val_maps"] if s <= 1249]


def score(folder: str) -> dict:
    """AUC, log loss and calibration of the network on the held-out maps of ``folder``."""
    arrays = load_shards(folder, held_out)
    probs = []
    with torch.no_grad():
        for k in range(0, len(arrays["seed"]), 512):
            x = images_to_tensor(torch.from_numpy(arrays["images"][k : k + 512]), (16, 64))
            pos = torch.from_numpy(arrays["positions"][k : k + 512].astype(np.float32))
            probs.append(torch.sigmoid(net(x, pos)[:, 0]).numpy())
    p = np.concatenate(probs)
    y = arrays["prob_feasible"] > 0.5
    bins = np.clip((p * 10).astype(int), 0, 9)
    loss = -np.mean(np.where(y, np.log(np.clip(p, 1e-6, 1)), np.log(np.clip(1 - p, 1e-6, 1))))
    return {
        "samples": int(len(p)),
        "feasible_fraction": round(float(y.mean()), 3),
        "auc": round(roc_auc(y, p), 4),
        "log_loss": round(float(loss), 4),
        "calibration": {
            f"{b / 10:.1f}-{(b + 1) / 10:.1f}": {
                "samples": int((bins == b).sum()),
                "feasible": round(float(y[bins == b].mean()), 3) if (bins == b).any() else None,
            }
            for b in range(10)
        },
    }


assert net.config.image_shape == (16, 64)
out = {
    "command": "python benchmarks/results/sweeps/dagger_office/shift.py",
    "commit": subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip(),
    "weights_sha256": info["sha256"],
    "held_out_maps": held_out,
    "optimistic_driver": score("data/office"),
    "lsa_lsp_driver": score("data/office_dagger_lsa"),
}
Path(__file__).with_name("shift.json").write_text(json.dumps(out, indent=1) + "\n")
json.dump({k: v for k, v in out.items() if k != "held_out_maps"}, sys.stdout, indent=1)
