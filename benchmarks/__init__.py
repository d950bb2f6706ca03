"""Benchmarks and the leaderboard runner of mrlsp-env; committed results in ``results/``."""
