"""Time one MR-LSP PO-UCT planning call (agents.mrlsp_search.plan) and its peak memory.

Run::

    python -m benchmarks.bench_mrlsp

It writes ``benchmarks/results/mrlsp.json`` and ``mrlsp.md``: the median time of one
planning call over 7 synthetic subgoals (random ``P_S``, ``R_S``, ``R_E``, Euclidean
distances between random points) for 1, 2 and 3 robots at 15,000 samples and 3 robots at
100,000, pinned to one CPU core, against issue 6's targets. The authors' C++ planner's times
that issue 6 quotes were not measured here, so they stand apart from the measured table,
labelled as quoted with their source. Peak memory of the 100,000-sample call is measured in a fresh
subprocess as the growth of its peak resident set size over the call, next to the
bytes the search tree itself held.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from agents.lsp import SubgoalProps
from agents.mrlsp_search import plan
from benchmarks import RESULTS_DIR, provenance
from benchmarks.bench_grid import _git_commit
from mrlsp_env.io import atomic_write_json, atomic_write_text

RESULTS = RESULTS_DIR

#: (robots, samples, target median [ms]).
CASES = ((1, 15_000, 2.0), (2, 15_000, 5.0), (3, 15_000, 20.0))
LARGE = (3, 100_000, 150.0)
#: Quoted, not measured here: the authors' C++ planner on comparable synthetic inputs, as
#: issue 6 ("MR-LSP") reports it, timed by that issue's author on their own machine.
QUOTED_CPP = (
    "Quoted, not measured here (issue 6, timed by its author on comparable synthetic inputs "
    "on another machine): the authors' C++ planner takes about 470, 730 and 1,660 ms per call "
    "with 15,000 samples and 1, 2, 3 robots, and 11 s and 1.9 GB with 100,000 samples and 3 "
    "robots."
)
MEMORY_TARGET_MB = 200.0
NUM_SUBGOALS = 7


def _instance(seed: int, robots: int) -> dict[str, object]:
    rng = np.random.default_rng(seed)
    m = NUM_SUBGOALS
    points = rng.uniform(0, 100, size=(m, 2))
    between = np.hypot(*(points[:, None, :] - points[None, :, :]).transpose(2, 0, 1))
    return {
        "robot_to_frontier": rng.uniform(5, 60, size=(robots, m)),
        "frontier_to_goal": rng.uniform(0, 80, m),
        "frontier_to_frontier": between,
        "props": SubgoalProps(
            rng.uniform(0.0, 0.6, m), rng.uniform(0, 60, m), rng.uniform(0, 120, m)
        ),
    }


def _pin_one_core() -> str:
    if not hasattr(os, "sched_setaffinity"):
        return "not pinned (no sched_setaffinity)"
    core = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    return f"pinned to CPU {core}"


def bench_case(robots: int, samples: int, repeats: int, instances: int) -> dict[str, object]:
    """Median time of one planning call over ``instances`` inputs x ``repeats`` calls."""
    times = []
    nodes = []
    for k in range(instances):
        inst = _instance(k, robots)
        plan(**inst, samples=samples, seed=k)  # warm-up (page faults, caches)
        for r in range(repeats):
            start = time.perf_counter()
            decision = plan(**inst, samples=samples, seed=r)
            times.append(time.perf_counter() - start)
            nodes.append(decision.num_nodes)
    return {
        "robots": robots,
        "subgoals": NUM_SUBGOALS,
        "samples": samples,
        "calls": len(times),
        "median_ms": 1e3 * statistics.median(times),
        "min_ms": 1e3 * min(times),
        "max_ms": 1e3 * max(times),
        "median_nodes": statistics.median(nodes),
    }


def _status_kib(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise KeyError(field)


def _memory_child() -> None:
    """In a fresh process: one large call; prints peak-RSS growth and tree bytes as JSON.

    The peak is reset just before the call (``/proc/self/clear_refs``, Linux), so the growth
    is the call's own peak over the resident set before it.
    """
    robots, samples = LARGE[0], LARGE[1]
    inst = _instance(0, robots)
    plan(**inst, samples=10)  # load the extension before the baseline
    Path("/proc/self/clear_refs").write_text("5")
    before = _status_kib("VmRSS")
    decision = plan(**inst, samples=samples)
    peak = _status_kib("VmHWM")
    json.dump(
        {
            "rss_growth_mb": (peak - before) / 1024.0,
            "peak_rss_mb": peak / 1024.0,
            "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
            "tree_mb": decision.tree_bytes / 2**20,
            "nodes": decision.num_nodes,
        },
        sys.stdout,
    )


def bench_memory() -> dict[str, object]:
    """Peak memory of one 100,000-sample, 3-robot call, measured in a subprocess."""
    out = subprocess.run(
        [sys.executable, "-m", "benchmarks.bench_mrlsp", "--memory-child"],
        cwd=Path(__file__).resolve().parents[1],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    return json.loads(out)


def _markdown(result: dict) -> str:
    lines = [
        "# MR-LSP planning benchmark (PO-UCT, 7 subgoals)",
        "",
        f"Command: `{result['command']}`  ",
        f"Commit: `{result['commit']}`, date {result['date']}  ",
        f"Machine: {result['machine']}, {result['pinning']}",
        "",
        "One planning call (`agents.mrlsp_search.plan`), median over "
        f"{result['cases'][0]['calls']} calls (several synthetic instances, repeated).",
        "",
        "| robots | samples | median [ms] | min-max [ms] | target [ms] | tree nodes |",
        "|---:|---:|---:|---:|---:|---:|",
    ]
    for r in result["cases"]:
        ok = "ok" if r["median_ms"] <= r["target_ms"] else "MISSED"
        lines.append(
            f"| {r['robots']} | {r['samples']} | {r['median_ms']:.2f} | "
            f"{r['min_ms']:.2f}-{r['max_ms']:.2f} | {r['target_ms']:.0f} ({ok}) | "
            f"{r['median_nodes']:.0f} |"
        )
    mem = result["memory"]
    lines += [
        "",
        f"Memory of one {LARGE[1]}-sample, {LARGE[0]}-robot call (fresh process): peak RSS "
        f"during the call exceeded the RSS before it by {mem['rss_growth_mb']:.1f} MB (process "
        f"peak {mem['max_rss_mb']:.1f} MB, imports included); the tree "
        f"held {mem['tree_mb']:.1f} MB in {mem['nodes']} nodes; target {MEMORY_TARGET_MB:.0f} MB.",
        "",
        result.get("quoted", QUOTED_CPP),
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and write its results; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=5, help="calls per instance")
    parser.add_argument("--instances", type=int, default=4, help="synthetic inputs per case")
    parser.add_argument("--out", type=Path, default=RESULTS)
    parser.add_argument("--memory-child", action="store_true", help=argparse.SUPPRESS)
    provenance.add_allow_dirty_argument(parser)
    args = parser.parse_args(argv)
    if args.memory_child:
        _memory_child()
        return 0
    source = provenance.check_or_exit(parser, args.out, args.allow_dirty)
    commit = _git_commit()  # the code measured, before any later edit
    pinning = _pin_one_core()
    cases = []
    for robots, samples, target in (*CASES, LARGE):
        row = bench_case(robots, samples, args.repeats, args.instances)
        cases.append({**row, "target_ms": target})
    result = {
        "command": "python -m benchmarks.bench_mrlsp"
        + "".join(f" {a}" for a in (argv or sys.argv[1:])),
        "commit": commit,
        "provenance": source,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": provenance.machine(),
        "pinning": pinning,
        "cases": cases,
        "memory": {**bench_memory(), "target_mb": MEMORY_TARGET_MB},
        "quoted": QUOTED_CPP,
    }
    atomic_write_json(args.out / "mrlsp.json", result)
    atomic_write_text(args.out / "mrlsp.md", _markdown(result))
    sys.stdout.write(_markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
