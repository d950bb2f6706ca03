"""Distillation: train a network on other networks' mean estimate (not in the paper).

``python -m agents.learning.train --teachers A.pt B.pt ...`` replaces the training
samples' generated labels by the teachers' mean ``P_S``, ``R_S`` and ``R_E``
(:class:`~agents.learning.estimator.EnsembleEstimator`), so one network of the usual size
and speed learns what an ensemble estimates. Validation metrics still compare with the
generated labels. On office validation maps a three-network ensemble removed LSA-LSP's
one-robot episodes above 4x the known-map cost but took three networks' time per step
(``benchmarks/results/sweeps/README.md``); distillation tries to keep the first without
the second.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch

from agents.learning.estimator import EnsembleEstimator

__all__ = ["load_teachers", "teacher_labels"]


def load_teachers(teachers: Sequence[str], world: str) -> EnsembleEstimator:
    """The teacher networks as one float32 ensemble, checked against the data's ``world``.

    Raises:
        ValueError: a teacher of another world.
        FileNotFoundError, agents.learning.checkpoint.CheckpointError: a teacher
            checkpoint is missing or unusable.
    """
    ensemble = EnsembleEstimator.load(list(teachers), precision="float32")
    if str(ensemble.world) != world:
        raise ValueError(
            f"the teachers {list(teachers)} are {ensemble.world} networks; the data is {world}"
        )
    for member in ensemble.members:
        member.threads = None  # run on the trainer's threads
    return ensemble


def teacher_labels(
    data: Any, ensemble: EnsembleEstimator, batch_size: int = 1024
) -> dict[str, Any]:
    """Replace the labels of ``data`` by the mean estimate of ``ensemble``, in place.

    ``data`` is the trainer's sample set: uint8 ``images`` and ``maps`` (or ``None``)
    tensors and a ``fields`` dict of float32 tensors (``positions`` and the label fields).

    Each sample's target becomes the teachers' mean ``P_S``, ``R_S`` and ``R_E``
    (:class:`~agents.learning.estimator.EnsembleEstimator`, float32 inference). The
    cross-entropy then weighs both of its terms, and the ``R_E`` error, by the sample's
    class-balancing weight (:mod:`agents.learning.labels`: the positive weight of a
    positive sample, the negative weight of a negative one), and the ``R_S`` error by the
    teachers' ``P_S``: :func:`~agents.learning.model.subgoal_loss` with soft labels.

    Returns:
        What the checkpoint records: the number of samples and how often the teachers'
        ``P_S`` agrees with the generated label at 0.5.

    Raises:
        ValueError: teachers that take map crops when ``data`` holds none.
    """
    if ensemble.map_context and data.maps is None:
        raise ValueError(
            "the teachers take map crops, which this run does not load: train a network "
            "with --map-context on data made with --map-context"
        )
    outs: list[tuple[np.ndarray, ...]] = []
    for start in range(0, len(data), batch_size):
        stop = min(start + batch_size, len(data))
        maps = None if not ensemble.map_context else data.maps[start:stop].numpy()
        outs.append(
            ensemble.estimate(
                data.images[start:stop].numpy(), data.fields["positions"][start:stop].numpy(), maps
            )
        )
    prob, success, exploration = (np.concatenate([o[k] for o in outs]) for k in range(3))
    label = data.fields["prob_feasible"].numpy() > 0.5
    weight = data.fields["positive_weight"] + data.fields["negative_weight"]
    data.fields.update(
        prob_feasible=torch.from_numpy(prob.astype(np.float32)),
        success_cost=torch.from_numpy(success.astype(np.float32)),
        exploration_cost=torch.from_numpy(exploration.astype(np.float32)),
        positive_weight=weight.clone(),
        negative_weight=weight.clone(),
    )
    return {
        "samples": len(data),
        "agreement": float(((prob > 0.5) == label).mean()) if len(label) else math.nan,
    }
