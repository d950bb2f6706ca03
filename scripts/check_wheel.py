"""Check a built wheel: under the size limit and free of repository results.

Usage: ``python scripts/check_wheel.py DIST_DIR`` (the folder ``pip wheel`` wrote to).
Exits 1 naming what is wrong.
"""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path

LIMIT_MB = 10.0


def main(argv: list[str]) -> int:
    """Check the one wheel in ``argv[0]``."""
    wheels = sorted(Path(argv[0]).glob("*.whl"))
    if len(wheels) != 1:
        print(f"check_wheel: expected one wheel in {argv[0]}, found {wheels}", file=sys.stderr)
        return 1
    wheel = wheels[0]
    size_mb = wheel.stat().st_size / 1e6
    with zipfile.ZipFile(wheel) as archive:
        results = [n for n in archive.namelist() if n.startswith("benchmarks/results/")]
    problems = []
    if size_mb >= LIMIT_MB:
        problems.append(f"{size_mb:.1f} MB, the limit is {LIMIT_MB:.0f} MB")
    if results:
        problems.append(f"{len(results)} files from benchmarks/results/, e.g. {results[:3]}")
    if problems:
        print(f"check_wheel: {wheel.name}: " + "; ".join(problems), file=sys.stderr)
        return 1
    print(f"check_wheel: {wheel.name}: {size_mb:.1f} MB, no results")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
