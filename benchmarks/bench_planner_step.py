"""Per-step planner time of the learned planners with and without the course-holding rules.

Run::

    python -m benchmarks.bench_planner_step

Issue 15 allows the rules that hold a learned planner's course (near-tie tolerance,
commitment, frontier lineage, the ``R_E`` floor and the limit-cycle watchdog,
:mod:`agents.commitment`) at most 20% more planner time per step. Times from different
episodes would mix in how the episodes differ, so both planners here see the *same*
observations: in every step of an episode driven by the planner with the rules
("holding"), the same planner without them ("reference": ``tie_tolerance=None,
commit_margin=None, lineage=False, min_exploration_cost=0, watchdog_window=None``) is
asked too, in alternating order, and each ``act`` call is timed. Its actions are thrown
away; it keeps its own state (its property cache) as it would. The shipped weights, on
validation maps (default 1500-1504), one core.

It writes ``benchmarks/results/planner_step.json`` and ``planner_step.md``: per world,
planner and team size the mean and median ``act`` time of each and their ratio (total
time over the same steps).
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks import RESULTS_DIR, provenance
from benchmarks.bench_grid import _git_commit
from mrlsp_env import __version__
from mrlsp_env.io import atomic_write_json, atomic_write_text
from mrlsp_env.seeds import parse_seeds

RESULTS = RESULTS_DIR

#: The rules off: the decisions of the first-wave planners (low-probability correction on).
REFERENCE_RULE: dict[str, Any] = {
    "tie_tolerance": None,
    "commit_margin": None,
    "lineage": False,
    "min_exploration_cost": 0.0,
    "watchdog_window": None,
}

#: (world, planner, robots) measured.
CASES = (
    ("office", "lsa_lsp", 1),
    ("office", "lsa_lsp", 3),
    ("office", "mrlsp", 2),
    ("office", "mrlsp", 3),
    ("maze", "mrlsp", 3),
)


def _pin_one_core() -> str:
    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        return "pinned to one core"
    except (AttributeError, OSError):
        return "not pinned"


def measure(world: str, planner: str, robots: int, seeds: Sequence[int]) -> dict[str, Any]:
    """Time both planners' ``act`` on the same observation stream of each seed."""
    from agents.protocol import TaskInfo
    from agents.registry import make_agent
    from mrlsp_env import make

    holding_ms: list[float] = []
    reference_ms: list[float] = []
    for seed in seeds:
        env = make(world, num_robots=robots, camera=True)
        observations, _ = env.reset(seed=seed)
        task = TaskInfo.from_env(env)
        holding = make_agent(planner)
        reference = make_agent(planner, **REFERENCE_RULE)
        holding.reset(task, seed=seed)
        reference.reset(task, seed=seed)
        step = 0
        while env.agents:
            order = (holding, reference) if step % 2 == 0 else (reference, holding)
            for agent in order:
                started = time.perf_counter()
                result = agent.act(observations)
                took = 1e3 * (time.perf_counter() - started)
                if agent is holding:
                    actions = result
                    holding_ms.append(took)
                else:
                    reference_ms.append(took)
            observations, *_ = env.step(actions)
            step += 1
    return {
        "world": world,
        "planner": planner,
        "robots": robots,
        "seeds": list(seeds),
        "steps": len(holding_ms),
        "holding_ms_mean": statistics.fmean(holding_ms),
        "holding_ms_median": statistics.median(holding_ms),
        "reference_ms_mean": statistics.fmean(reference_ms),
        "reference_ms_median": statistics.median(reference_ms),
        "ratio": sum(holding_ms) / sum(reference_ms),
    }


def _markdown(result: dict[str, Any]) -> str:
    lines = [
        "# Per-step planner time: course-holding rules on vs off",
        "",
        f"Command: `{result['command']}`  ",
        f"Commit: `{result['commit']}`, date {result['date']}  ",
        f"Machine: {result['machine']} ({result['pinning']})",
        "",
        "Both planners act on the same observations every step (module docstring of "
        "`benchmarks/bench_planner_step.py`); ratio = total time with the rules / without, "
        f"over the same steps. Issue 15's limit: ratio <= {result['limit']:.2f}.",
        "",
        "| world | planner | robots | steps | with rules, mean (median) [ms] "
        "| reference, mean (median) [ms] | ratio | within limit |",
        "|---|---|---:|---:|---:|---:|---:|---|",
    ]
    for c in result["cases"]:
        lines.append(
            f"| {c['world']} | {c['planner']} | {c['robots']} | {c['steps']} "
            f"| {c['holding_ms_mean']:.2f} ({c['holding_ms_median']:.2f}) "
            f"| {c['reference_ms_mean']:.2f} ({c['reference_ms_median']:.2f}) "
            f"| {c['ratio']:.3f} | {'yes' if c['ratio'] <= result['limit'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Measure every case and write the results files."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_planner_step")
    parser.add_argument("--seeds", default="1500-1504", help="validation seeds (default 1500-1504)")
    parser.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    provenance.add_allow_dirty_argument(parser)
    args = parser.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as err:
        parser.error(f"--seeds: {err}")
    if any(2000 <= s < 2100 for s in seeds):
        parser.error("--seeds: 2000-2099 are the test maps; measure on 1000-1999")
    source = provenance.check_or_exit(parser, args.out, args.allow_dirty)
    pinning = _pin_one_core()
    import torch

    torch.set_num_threads(1)
    cases = []
    for world, planner, robots in CASES:
        case = measure(world, planner, robots, seeds)
        print(
            f"{world} {planner} {robots} robots: {case['holding_ms_mean']:.2f} vs "
            f"{case['reference_ms_mean']:.2f} ms/step (x{case['ratio']:.3f})",
            file=sys.stderr,
        )
        cases.append(case)
    result = {
        "command": "python -m benchmarks.bench_planner_step"
        + ("" if argv is None and len(sys.argv) <= 1 else " " + " ".join(argv or sys.argv[1:])),
        "commit": _git_commit(),
        "provenance": source,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": f"{platform.platform()}, {os.cpu_count()} CPUs, Python "
        f"{platform.python_version()}, mrlsp-env {__version__}",
        "pinning": pinning,
        "limit": 1.2,
        "cases": cases,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out / "planner_step.json", result)
    atomic_write_text(args.out / "planner_step.md", _markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
