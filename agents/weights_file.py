"""Weights-only files of the learned planners: safe loading, checksum, world version.

A weights file is one file written by ``torch.save`` holding only tensors, strings and
numbers, so it loads with ``torch.load(path, weights_only=True)`` (no pickled code runs):
a header of the caller's format (``format``, ``version``, ``world``, ``world_version``
and its own fields), ``sha256`` (:func:`weights_digest`) and ``state_dict``.
:func:`write_weights_file` writes one atomically; :func:`read_weights_file` loads one,
checking its format, version, digest and world generator version. The SubgoalNet
checkpoints (:mod:`agents.learning.checkpoint`) and the RL policies
(:mod:`agents.rl.policy`) are such files.
"""

from __future__ import annotations

import hashlib
import io
import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import torch

__all__ = [
    "CheckpointError",
    "read_weights_file",
    "weights_digest",
    "world_header",
    "write_weights_file",
]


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
