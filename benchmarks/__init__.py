"""Benchmarks and the leaderboard runner of mrlsp-env; committed results in ``results/``."""

from pathlib import Path

#: Where results go by default: ``benchmarks/results`` *relative to the working
#: directory* (the committed results when run from a checkout's root; never the installed
#: package's folder).
RESULTS_DIR = Path("benchmarks", "results")
