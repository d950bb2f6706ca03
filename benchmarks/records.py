"""The results folder of a leaderboard run: ``results.jsonl`` and ``config.json``.

``results.jsonl`` holds one JSON record per episode (:func:`benchmarks.episode.run_episode`),
appended as each one finishes and made durable (:func:`append_record`), so a killed run
loses at most the episodes in flight; :func:`load_results` repairs a last line cut short
and keeps the first record of a repeated episode; :func:`write_sorted` rewrites the file
in episode order at the end of a run. ``config.json`` holds the settings that change
results; :func:`check_config` writes it in a new folder and refuses a folder of other
settings or other world versions.

The bottom of the runner: the runner (:mod:`benchmarks.run`), the leaderboard writer
(:mod:`benchmarks.leaderboard`), the sweeps and the whole-leaderboard command read and
write results folders through this module, which imports none of them.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from mrlsp_env.io import atomic_write_json, atomic_write_text
from mrlsp_env.maps import version_mismatch

log = logging.getLogger("benchmarks.records")

RESULTS_FILE = "results.jsonl"
CONFIG_FILE = "config.json"
#: Version of the results format; part of ``config.json``.
FORMAT_VERSION = 1
#: Record fields that measure time and so differ between otherwise identical runs.
TIMING_FIELDS: tuple[str, ...] = ("decision_ms_mean", "reset_ms", "wall_s")
EpisodeKey = tuple[str, str, int, int]


def record_key(record: Mapping[str, Any]) -> EpisodeKey:
    """The ``(world, planner, robots, seed)`` key of a results record."""
    return (record["world"], record["planner"], int(record["robots"]), int(record["seed"]))


def check_config(out: Path, config: Mapping[str, Any]) -> None:
    """Write ``config.json`` in a new folder, or check the stored one equals ``config``.

    Raises:
        ValueError: The folder holds results of other settings (or results without a
            ``config.json``); nothing is changed.
    """
    path = out / CONFIG_FILE
    if path.exists():
        stored = json.loads(path.read_text(encoding="utf-8"))
        stored_versions = stored.get("world_versions", {})
        for world in sorted(set(stored.get("env", {})) & set(config.get("world_versions", {}))):
            why = version_mismatch(world, stored_versions.get(world))
            if why:
                raise ValueError(
                    f"{out} holds results {why}, so use another --out (results of"
                    " different worlds are never mixed)"
                )
        if stored != json.loads(json.dumps(config)):
            raise ValueError(
                f"{out} holds results of other settings:\n  stored {json.dumps(stored)}\n"
                f"  now    {json.dumps(config, sort_keys=True)}\n"
                "use another --out (or the same settings) to keep results comparable"
            )
        return
    if (out / RESULTS_FILE).exists():
        raise ValueError(
            f"{out / RESULTS_FILE} exists but {CONFIG_FILE} does not, so its settings are "
            "unknown; use another --out"
        )
    atomic_write_json(path, config)


def load_results(path: Path) -> list[dict[str, Any]]:
    """Read ``results.jsonl``, repairing a last line cut short by a killed run.

    A truncated or unreadable last line is dropped and the file rewritten atomically
    without it; a bad line elsewhere raises ``ValueError``. A repeated episode keeps
    its first record.
    """
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    complete, tail = lines[:-1], lines[-1]  # tail is "" when the file ends with "\n"
    records: list[dict[str, Any]] = []
    repaired = bool(tail)
    for number, line in enumerate(complete, start=1):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            if number == len(complete) and not tail:
                repaired = True
                continue
            raise ValueError(
                f"{path}:{number} is not valid JSON; fix or remove that line"
            ) from None
    if repaired:
        log.warning("%s: dropping a truncated last line (from an interrupted run)", path)
        atomic_write_text(path, "".join(json.dumps(r) + "\n" for r in records))
    unique: dict[EpisodeKey, dict[str, Any]] = {}
    for record in records:
        unique.setdefault(record_key(record), record)
    return list(unique.values())


def append_record(path: Path, record: Mapping[str, Any]) -> None:
    """Append one JSON line to ``path`` and make it durable (flush + fsync)."""
    with open(path, "a", encoding="utf-8") as f:
        f.write(json.dumps(record) + "\n")
        f.flush()
        os.fsync(f.fileno())


def write_sorted(path: Path, records: Iterable[Mapping[str, Any]]) -> None:
    """Rewrite ``path`` atomically with ``records`` sorted by episode key."""
    ordered = sorted(records, key=record_key)
    atomic_write_text(path, "".join(json.dumps(r) + "\n" for r in ordered))
