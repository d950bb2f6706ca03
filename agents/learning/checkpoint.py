"""Checkpoints of :class:`~agents.learning.model.SubgoalNet`: weights only, config, checksum.

A checkpoint is one file written by ``torch.save`` holding only tensors, strings and
numbers, so it loads with ``torch.load(path, weights_only=True)`` (no pickled code runs)::

    {"format": "mrlsp-subgoalnet", "version": 1, "world": "office", "world_version": 2,
     "net_config": "<json of NetConfig>", "metadata": "<json: data, training, metrics>",
     "sha256": "<hex digest of the weights>", "state_dict": {name: tensor}}

The digest covers every tensor's name, dtype, shape and bytes in sorted-name order;
:func:`load_checkpoint` recomputes it. Files are written atomically.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import torch

from agents.learning.model import NetConfig, SubgoalNet

__all__ = [
    "CheckpointError",
    "load_checkpoint",
    "read_weights_file",
    "save_checkpoint",
    "weights_digest",
    "write_weights_file",
]

FORMAT = "mrlsp-subgoalnet"
VERSION = 1


class CheckpointError(ValueError):
    """A checkpoint file cannot be used: corrupt, truncated, unsafe or of another network."""


def weights_digest(state_dict: dict[str, torch.Tensor]) -> str:
    """SHA-256 over the names, dtypes, shapes and bytes of the tensors, in name order."""
    digest = hashlib.sha256()
    for name in sorted(state_dict):
        tensor = state_dict[name].detach().cpu().contiguous()
        digest.update(f"{name}|{tensor.dtype}|{tuple(tensor.shape)}|".encode())
        digest.update(tensor.numpy().tobytes() if tensor.numel() else b"")
    return digest.hexdigest()


def write_weights_file(
    path: str | os.PathLike[str], header: dict[str, Any], state_dict: dict[str, torch.Tensor]
) -> Path:
    """Write ``header`` (strings and numbers), the tensors and their digest atomically.

    The file is what :func:`read_weights_file` reads: ``header`` plus ``sha256`` and
    ``state_dict``, saved by ``torch.save``.
    """
    from mrlsp_env.io import atomic_write_bytes

    state = {k: v.detach().cpu().clone() for k, v in state_dict.items()}
    payload = {**header, "sha256": weights_digest(state), "state_dict": state}
    buffer = io.BytesIO()
    torch.save(payload, buffer)
    return atomic_write_bytes(path, buffer.getvalue())


def read_weights_file(path: str | os.PathLike[str], kind: str, version: int) -> dict[str, Any]:
    """Load a weights-only file of format ``kind`` and ``version``, checking its digest.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        CheckpointError: the file is not a readable weights-only file (corrupt,
            truncated, or holding pickled objects), is of another format or version,
            holds no tensors, fails its checksum, or was made for worlds of another
            generator version (:data:`mrlsp_env.maps.GENERATOR_VERSIONS`).
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    if not zipfile.is_zipfile(path):
        # torch.save writes a zip archive; anything else is damaged or something else.
        raise CheckpointError(f"{path} is not a readable checkpoint (corrupt or truncated?)")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        raise CheckpointError(
            f"{path} is not a weights-only checkpoint (it needs pickled objects, which are "
            f"refused for safety): {str(err).splitlines()[0]}"
        ) from None
    except (RuntimeError, EOFError, OSError, ValueError, KeyError) as err:
        raise CheckpointError(
            f"{path} is not a readable checkpoint (corrupt or truncated?): {err}"
        ) from None
    if not isinstance(payload, dict) or payload.get("format") != kind:
        raise CheckpointError(f"{path} is not a {kind} checkpoint")
    if payload.get("version") != version:
        raise CheckpointError(
            f"{path} has checkpoint version {payload.get('version')}; this code reads {version}"
        )
    state = payload.get("state_dict")
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise CheckpointError(f"{path} holds no state_dict of tensors")
    if weights_digest(state) != payload.get("sha256"):
        raise CheckpointError(f"{path} fails its checksum: the weights were altered or damaged")
    _check_world_version(path, payload)
    return payload


def world_header(world: str) -> dict[str, Any]:
    """The header fields that tie a weights file to its worlds: kind and generator version."""
    from mrlsp_env.maps import GENERATOR_VERSIONS

    return {"world": str(world), "world_version": GENERATOR_VERSIONS.get(str(world))}


def _check_world_version(path: Path, payload: dict[str, Any]) -> None:
    """Refuse weights trained on worlds of another generator version (files without one: 1)."""
    from mrlsp_env.maps import GENERATOR_VERSIONS, version_mismatch

    world = str(payload.get("world"))
    why = (
        version_mismatch(world, payload.get("world_version"))
        if world in GENERATOR_VERSIONS
        else None
    )
    if why:
        raise CheckpointError(f"{path} was {why}, so retrain on the new worlds")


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
