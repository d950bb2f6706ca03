"""Checkpoints of :class:`~agents.learning.model.SubgoalNet`: weights only, config, checksum.

A checkpoint is one file written by ``torch.save`` holding only tensors, strings and
numbers, so it loads with ``torch.load(path, weights_only=True)`` (no pickled code runs)::

    {"format": "mrlsp-subgoalnet", "version": 1, "world": "office", "world_version": 2,
     "net_config": "<json of NetConfig>", "metadata": "<json: data, training, metrics>",
     "sha256": "<hex digest of the weights>", "state_dict": {name: tensor}}

The digest covers every tensor's name, dtype, shape and bytes in sorted-name order;
:func:`load_checkpoint` recomputes it. Files are written atomically. The generic reader
and writer of such weights files are in :mod:`agents.weights_file`.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from agents.learning.model import NetConfig, SubgoalNet
from agents.weights_file import (
    CheckpointError,
    read_weights_file,
    world_header,
    write_weights_file,
)

__all__ = ["CheckpointError", "load_checkpoint", "save_checkpoint"]

FORMAT = "mrlsp-subgoalnet"
VERSION = 1


def save_checkpoint(
    path: str | os.PathLike[str], net: SubgoalNet, world: str, metadata: dict[str, Any]
) -> Path:
    """Write ``net``'s weights, config and ``metadata`` (JSON-ready) to ``path`` atomically."""
    header = {
        "format": FORMAT,
        "version": VERSION,
        **world_header(world),
        "net_config": json.dumps(net.config.to_dict(), sort_keys=True),
        "metadata": json.dumps(metadata, sort_keys=True),
    }
    return write_weights_file(path, header, net.state_dict())


def load_checkpoint(path: str | os.PathLike[str]) -> tuple[SubgoalNet, dict[str, Any]]:
    """Load a checkpoint safely; return the network (in eval mode) and its header.

    Returns:
        ``(net, info)`` where ``info`` holds ``world``, ``net_config``, ``metadata`` and
        ``sha256``.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        CheckpointError: the file is not a readable weights-only checkpoint (corrupt,
            truncated, or holding pickled objects), is not a SubgoalNet checkpoint, fails
            its checksum, or its weights do not fit the architecture it names.
    """
    path = Path(path)
    payload = read_weights_file(path, FORMAT, VERSION)
    state = payload["state_dict"]
    try:
        config = NetConfig.from_dict(json.loads(payload["net_config"]))
        metadata = json.loads(payload["metadata"])
    except (KeyError, TypeError, ValueError) as err:
        raise CheckpointError(f"{path} has an unreadable network config: {err}") from None
    net = SubgoalNet(config)
    try:
        net.load_state_dict(state, strict=True)
    except RuntimeError as err:
        first = str(err).splitlines()[:3]
        raise CheckpointError(
            f"{path}: the weights do not fit the SubgoalNet architecture {config}: "
            + " ".join(first)
        ) from None
    net.eval()
    info = {
        "world": payload.get("world"),
        "net_config": config,
        "metadata": metadata,
        "sha256": payload["sha256"],
    }
    return net, info
