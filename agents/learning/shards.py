"""Files of the training data: one compressed shard per map and the folder's manifest.

:mod:`agents.learning.generate` writes them; :mod:`agents.learning.train` reads them.
A shard ``shard_<seed>.npz`` holds one row per sample for every name of
:data:`SAMPLE_FIELDS` (plus :data:`MAP_FIELD` for data with map crops) and ``episode``;
it is written atomically, so a torn file is never taken for a finished one.
"""

from __future__ import annotations

import json
import os
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.learning.labels import LABEL_FIELDS

__all__ = [
    "MANIFEST_FILE",
    "MAP_FIELD",
    "SAMPLE_FIELDS",
    "check_world_version",
    "load_shards",
    "read_shard",
    "sample_fields",
    "shard_path",
    "write_shard",
]

MANIFEST_FILE = "manifest.json"
#: Arrays of every shard, one row per sample.
SAMPLE_FIELDS: tuple[str, ...] = (
    "images",
    "positions",
    *LABEL_FIELDS,
    "seed",
    "step",
    "frontier_id",
    "robot_distance",
    "goal_distance",
)
#: The optional array of shards made with ``map_context``: the team map around each
#: subgoal (:func:`agents.learning.features.map_context`).
MAP_FIELD = "maps"


def sample_fields(map_context: bool) -> tuple[str, ...]:
    """:data:`SAMPLE_FIELDS`, plus :data:`MAP_FIELD` for data with map crops."""
    return (*SAMPLE_FIELDS, MAP_FIELD) if map_context else SAMPLE_FIELDS


def shard_path(out: Path, seed: int) -> Path:
    """Path of the shard of map ``seed``."""
    return Path(out) / f"shard_{int(seed)}.npz"


def write_shard(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Write ``arrays`` to ``path`` atomically (a temporary file, then a rename)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as handle:
        np.savez_compressed(handle, **arrays)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def read_shard(path: Path) -> dict[str, np.ndarray] | None:
    """The shard's arrays, or ``None`` when the file is missing or unreadable."""
    try:
        with np.load(path, allow_pickle=False) as data:
            fields = sample_fields(MAP_FIELD in data)
            arrays = {name: data[name] for name in (*fields, "episode")}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None  # missing, torn (BadZipFile), or holding pickled objects (ValueError)
    sizes = {len(arrays[name]) for name in fields}
    return arrays if len(sizes) == 1 else None


def check_world_version(path: str | os.PathLike[str], settings: Mapping[str, Any]) -> None:
    """Raise ``ValueError`` if data ``settings`` were made from another generator version.

    Manifests written before versions were recorded count as version 1.
    """
    from mrlsp_env.maps import version_mismatch

    why = version_mismatch(str(settings.get("world")), settings.get("world_version"))
    if why:
        raise ValueError(
            f"{path}: this data set was {why}, so regenerate it with"
            " `python -m agents.learning.generate` into a new folder"
        )


def load_shards(
    folder: str | os.PathLike[str], seeds: Sequence[int] | None = None
) -> dict[str, np.ndarray]:
    """Load and concatenate the shards of ``folder`` (all seeds of its manifest by default).

    Raises:
        FileNotFoundError: no manifest, or a listed shard is missing or unreadable.
    """
    folder = Path(folder)
    path = folder / MANIFEST_FILE
    if not path.exists():
        raise FileNotFoundError(f"{path} not found; run `python -m agents.learning.generate` first")
    manifest = json.loads(path.read_text(encoding="utf-8"))
    check_world_version(path, manifest.get("settings", {}))
    wanted = sorted(int(s) for s in manifest["maps"]) if seeds is None else [int(s) for s in seeds]
    parts = []
    for seed in wanted:
        arrays = read_shard(shard_path(folder, seed))
        if arrays is None:
            raise FileNotFoundError(
                f"shard of seed {seed} in {folder} is missing or unreadable; rerun the generator"
            )
        parts.append(arrays)
    if not parts:
        raise FileNotFoundError(f"{folder} holds no shards")
    fields = sample_fields(bool(manifest.get("settings", {}).get("map_context")))
    lacking = [s for s, p in zip(wanted, parts, strict=True) if not set(fields) <= set(p)]
    if lacking:
        raise FileNotFoundError(
            f"shards of seeds {lacking[:10]} in {folder} lack the map crops its manifest "
            "promises; rerun the generator"
        )
    return {name: np.concatenate([p[name] for p in parts]) for name in fields}
