"""Which code made a results file: the commit, and a hash of any uncommitted changes.

Results committed under ``benchmarks/results/`` must name the code that made them, so
every tool that writes there (:mod:`benchmarks.run` and :mod:`benchmarks.full`,
:mod:`benchmarks.sweep`, the ``bench_*`` benchmarks and :mod:`benchmarks.world_stats`)
calls :func:`check_clean` before it measures anything: from a git tree with uncommitted
changes to tracked files it refuses, unless ``--allow-dirty`` is given, in which case the
SHA-256 of ``git diff HEAD`` is recorded beside the commit. Changes under
``benchmarks/results/`` itself are outputs, not code, so they neither count as dirty nor
enter the hash (else a resumed run, or a second benchmark after a first, would be
refused for the files the first one wrote). Untracked files do not count either
(``git status --untracked-files=no``). Folders elsewhere (tests, scratch runs) are never
refused; they still get the provenance record of the code's own checkout.

:func:`machine` describes the machine a result was measured on, for every writer alike:
platform, processor (name and widest vector instructions, which choose numpy's and
torch's kernels: two runs of one timing benchmark, on machines whose platform strings
differed only in a kernel build tag, once differed by 13% in a float64 / float32 ratio),
CPU count, and versions.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import platform
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

#: How many dirty files the refusal names before "and N more".
NAMED_FILES = 5
#: The results folder, relative to a checkout's root (``benchmarks.RESULTS_DIR``).
RESULTS_PARTS = ("benchmarks", "results")
#: Pathspec keeping the results folder out of the dirtiness check and the diff.
_PATHSPEC = (".", ":(exclude)" + "/".join(RESULTS_PARTS))
_CODE_ROOT = Path(__file__).resolve().parents[1]


class DirtyTreeError(ValueError):
    """Refused: results would go into ``benchmarks/results/`` from a dirty git tree."""


#: Vector instruction sets named by :func:`cpu_model`, widest first (``/proc/cpuinfo`` flags).
VECTOR_FLAGS = ("avx512f", "avx2", "avx", "sse4_2", "neon", "asimd")


def cpu_model(cpuinfo: str | None = None) -> str:
    """The processor's name and widest vector instructions, e.g. ``"Xeon ... (avx512f)"``.

    Args:
        cpuinfo: The text of ``/proc/cpuinfo`` (read when ``None``); without one (not
            Linux), ``platform.processor()`` names the processor.
    """
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text(errors="replace")
        except OSError:
            cpuinfo = ""
    name, flags = "", set()
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        key = key.strip().lower()
        if key in ("model name", "hardware", "cpu model") and not name:
            name = " ".join(value.split())
        elif key in ("flags", "features") and not flags:
            flags = set(value.split())
    name = name or platform.processor() or "unknown processor"
    widest = next((flag for flag in VECTOR_FLAGS if flag in flags), None)
    return f"{name} ({widest})" if widest else name


def machine(*packages: str) -> str:
    """Platform, processor, CPU count, Python and the versions of ``packages``.

    Args:
        packages: Distribution names (``"numpy"``, ``"torch"``, ...); one that is not
            installed is left out. ``mrlsp-env`` always comes last.
    """
    from mrlsp_env import __version__

    parts = [platform.platform(), cpu_model(), f"{os.cpu_count()} CPUs"]
    parts.append(f"Python {platform.python_version()}")
    for name in packages:
        try:
            parts.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            continue
    return ", ".join([*parts, f"mrlsp-env {__version__}"])


def results_checkout(out_dir: str | Path) -> Path | None:
    """The checkout whose ``benchmarks/results/`` holds ``out_dir``, or ``None``."""
    path = Path(out_dir).resolve()
    for folder in (path, *path.parents):
        if (folder.parent.name, folder.name) == RESULTS_PARTS:
            return folder.parent.parent
    return None


def _git(root: Path, *args: str) -> bytes:
    return subprocess.run(
        ["git", *args], cwd=root, capture_output=True, check=True, timeout=60
    ).stdout


def _state(root: Path) -> tuple[dict[str, Any], list[str]]:
    """The provenance record of the checkout at ``root`` and its dirty files."""
    try:
        commit = _git(root, "rev-parse", "HEAD").decode().strip()
        status = _git(root, "status", "--porcelain", "--untracked-files=no", "--", *_PATHSPEC)
        files = [line[3:] for line in status.decode(errors="replace").splitlines() if line]
        diff = (
            _git(root, "diff", "HEAD", "--no-color", "--no-ext-diff", "--", *_PATHSPEC)
            if files
            else None
        )
    except (OSError, subprocess.SubprocessError):
        # Not a git checkout (an installed package) or no git: nothing to name.
        return {"commit": "unknown", "dirty": False, "diff_sha256": None}, []
    return {
        "commit": commit,
        "dirty": bool(files),
        "diff_sha256": None if diff is None else hashlib.sha256(diff).hexdigest(),
    }, files


def short_commit() -> str:
    """This code's commit, short, with ``-dirty`` when :func:`check_clean` would call it so.

    The stamp the results pages print; ``"unknown"`` outside git.
    """
    record, _ = _state(_CODE_ROOT)
    if record["commit"] == "unknown":
        return "unknown"
    return record["commit"][:7] + ("-dirty" if record["dirty"] else "")


def check_clean(out_dir: str | Path, allow_dirty: bool = False) -> dict[str, Any]:
    """Check a results folder may be written; return the provenance record to store.

    Args:
        out_dir: The folder the tool will write into.
        allow_dirty: Write into ``benchmarks/results/`` from a dirty tree all the same.

    Returns:
        ``{"commit": full hash, "dirty": bool, "diff_sha256": hex or None}``: of the
        checkout holding ``out_dir`` when it is under ``benchmarks/results/``, else of
        the checkout this code runs from (``commit`` is ``"unknown"`` outside git).
        ``diff_sha256`` hashes ``git diff HEAD`` (results folder left out) when dirty.

    Raises:
        DirtyTreeError: ``out_dir`` is under ``benchmarks/results/``, the tree has
            uncommitted changes to tracked files and ``allow_dirty`` is false.
    """
    checkout = results_checkout(out_dir)
    record, files = _state(_CODE_ROOT if checkout is None else checkout)
    if checkout is not None and files and not allow_dirty:
        named = ", ".join(files[:NAMED_FILES])
        more = f" and {len(files) - NAMED_FILES} more" if len(files) > NAMED_FILES else ""
        raise DirtyTreeError(
            f"refusing to write results into {out_dir}: the git tree {checkout} has "
            f"uncommitted changes to tracked files ({named}{more}), so the results would "
            "not name the code that made them; commit or stash the changes, or pass "
            "--allow-dirty to record a SHA-256 of `git diff HEAD` with the results"
        )
    return record


def add_allow_dirty_argument(parser: argparse.ArgumentParser) -> None:
    """``--allow-dirty``: the flag :func:`check_clean`'s refusal names."""
    parser.add_argument(
        "--allow-dirty",
        action="store_true",
        help="write into benchmarks/results/ from a git tree with uncommitted changes to"
        " tracked files, recording a SHA-256 of `git diff HEAD` with the results",
    )


def check_or_exit(
    parser: argparse.ArgumentParser, out_dir: str | Path, allow_dirty: bool
) -> dict[str, Any]:
    """:func:`check_clean` for a command line: a refusal exits with a usage error (2)."""
    try:
        return check_clean(out_dir, allow_dirty)
    except DirtyTreeError as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
