"""Time the LSP ordering search and the subgoal network, side by side.

Run::

    python -m benchmarks.bench_learning

It writes ``benchmarks/results/learning.json`` and ``learning.md``:

- the exact LSP search of :func:`agents.lsp.lsp_costs` (Rust dynamic program over
  subsets, the whole team in one call) against exhaustive enumeration of every ordering
  through the same cost function (:func:`agents.lsp.ordering_cost`), on random
  instances, interleaved in one process (compare the ratios);
- the network's time per planning step for 1-12 new subgoals in one batch (input
  preparation from the 128 x 512 panorama included), with the shipped office weights.
"""

from __future__ import annotations

import argparse
import datetime
import itertools
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from agents import lsp
from agents.learning.estimator import SubgoalEstimator, shipped_weights
from agents.learning.features import subgoal_inputs
from agents.learning.model import SubgoalNet
from benchmarks import RESULTS_DIR, provenance
from benchmarks.bench_grid import _git_commit
from mrlsp_env.io import atomic_write_json, atomic_write_text

RESULTS = RESULTS_DIR


def _instance(rng: np.random.Generator, m: int, robots: int) -> dict[str, object]:
    points = rng.uniform(0, 100, size=(m, 2))
    between = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))
    props = lsp.SubgoalProps(
        rng.uniform(0.0, 0.6, m), rng.uniform(0, 60, m), rng.uniform(0, 120, m)
    )
    return {
        "props": props,
        "to_goal": rng.uniform(0, 80, m),
        "between": between,
        "robots": rng.uniform(5, 60, size=(robots, m)),
    }


def _exhaustive(inst: dict[str, object]) -> np.ndarray:
    props, to_goal, between, robots = (
        inst["props"],
        inst["to_goal"],
        inst["between"],
        inst["robots"],
    )
    m = props.num_subgoals
    best = np.full(robots.shape, np.inf)
    for order in itertools.permutations(range(m)):
        for i in range(robots.shape[0]):
            cost = lsp.ordering_cost(order, robots[i, order[0]], props, to_goal, between)
            best[i, order[0]] = min(best[i, order[0]], cost)
    return best


def bench_search(sizes: Sequence[int], exhaustive_max: int, repeats: int) -> list[dict]:
    """Search time per call for ``m`` subgoals and 3 robots."""
    rng = np.random.default_rng(0)
    rows = []
    for m in sizes:
        instances = [_instance(rng, m, 3) for _ in range(repeats)]
        fast, slow, diff = [], [], 0.0
        for inst in instances:
            start = time.perf_counter()
            result = lsp.lsp_costs(inst["robots"], inst["to_goal"], inst["between"], inst["props"])
            fast.append(time.perf_counter() - start)
            if m <= exhaustive_max:
                start = time.perf_counter()
                reference = _exhaustive(inst)
                slow.append(time.perf_counter() - start)
                diff = max(diff, float(np.max(np.abs(reference - result.cost) / reference)))
        row = {"subgoals": m, "robots": 3, "search_ms": 1e3 * statistics.median(fast)}
        if slow:
            row["exhaustive_ms"] = 1e3 * statistics.median(slow)
            row["speedup"] = row["exhaustive_ms"] / row["search_ms"]
            row["max_relative_difference"] = diff
        rows.append(row)
    return rows


def bench_network(batch_sizes: Sequence[int], repeats: int) -> dict[str, object]:
    """Network time per step (one batch of new subgoals) with the shipped office weights."""
    path = shipped_weights("office")
    estimator = SubgoalEstimator.load("office") if path.exists() else SubgoalEstimator(SubgoalNet())
    rng = np.random.default_rng(1)
    panorama = rng.integers(0, 256, size=(128, 512, 3), dtype=np.uint8)
    rows = []
    for k in batch_sizes:
        points = rng.integers(0, 100, size=(k, 2))
        times = []
        for _ in range(repeats + 1):
            start = time.perf_counter()
            images, positions = subgoal_inputs(panorama, (50.0, 50.0), points, (90, 90))
            estimator.estimate(images, positions)
            times.append(time.perf_counter() - start)
        rows.append({"subgoals": k, "ms_per_step": 1e3 * statistics.median(times[1:])})
    return {"weights": str(path.name) if path.exists() else "untrained", "rows": rows}


def _markdown(result: dict) -> str:
    lines = [
        "# LSP search and subgoal network benchmark",
        "",
        f"Command: `{result['command']}`  ",
        f"Commit: `{result['commit']}`, date {result['date']}  ",
        f"Machine: {result['machine']}",
        "",
        "## Exact LSP search, 3 robots (median per call)",
        "",
        "| subgoals | Rust DP [ms] | exhaustive orderings [ms] | speed-up | max rel. diff |",
        "|---:|---:|---:|---:|---:|",
    ]
    for r in result["search"]:
        lines.append(
            f"| {r['subgoals']} | {r['search_ms']:.3f} | "
            + (
                f"{r['exhaustive_ms']:.1f} | {r['speedup']:.0f}x | "
                f"{r['max_relative_difference']:.1e} |"
                if "exhaustive_ms" in r
                else "- | - | - |"
            )
        )
    net = result["network"]
    lines += [
        "",
        f"## Network per planning step ({net['weights']}, 1 torch thread, inputs included)",
        "",
        "| new subgoals in the batch | ms per step |",
        "|---:|---:|",
    ]
    lines += [f"| {r['subgoals']} | {r['ms_per_step']:.2f} |" for r in net["rows"]]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and write its results; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", type=Path, default=RESULTS)
    provenance.add_allow_dirty_argument(parser)
    args = parser.parse_args(argv)
    source = provenance.check_or_exit(parser, args.out, args.allow_dirty)
    result = {
        "command": "python -m benchmarks.bench_learning"
        + "".join(f" {a}" for a in (argv or sys.argv[1:])),
        "commit": _git_commit(),
        "provenance": source,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": provenance.machine("torch"),
        "search": bench_search([2, 4, 6, 7, 8, 10, 12], exhaustive_max=7, repeats=args.repeats),
        "network": bench_network([1, 2, 4, 8, 12], repeats=args.repeats * 4),
    }
    atomic_write_json(args.out / "learning.json", result)
    atomic_write_text(args.out / "learning.md", _markdown(result))
    sys.stdout.write(_markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
