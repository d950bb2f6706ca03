"""Run a small leaderboard on the small worlds and print it.

Run::

    python examples/small_leaderboard.py --out small_leaderboard

Every registered planner plays the small office and maze with 1, 2 and 3 robots on five
test seeds (a minute or so on two cores). Start it again and it resumes: the episodes
already in ``OUT/results.jsonl`` are skipped. The full-size leaderboard is
``python -m benchmarks.run`` (see its ``--help``).
"""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

from benchmarks.run import Settings, run_benchmark


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("small_leaderboard"))
    parser.add_argument("--seeds", default="2000-2004", help="test seeds, e.g. 2000-2004")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")

    settings = Settings(
        worlds=("office", "maze"),
        robots=(1, 2, 3),
        seeds=args.seeds,
        workers=args.workers,
        out=args.out,
        small=True,
        max_cycles=300,
    )
    out = run_benchmark(settings, command="python examples/small_leaderboard.py")
    print((out / "LEADERBOARD.md").read_text(encoding="utf-8"))


if __name__ == "__main__":
    main()
