"""Per-step planner time of the learned planners now and as the first wave made them.

Run::

    python -m benchmarks.bench_planner_step

Issue 15 allows its changes at most 20% more planner time per step: the rules that hold
a learned planner's course (near-tie tolerance, commitment, frontier lineage, the ``R_E``
floor, the limit-cycle watchdog, :mod:`agents.commitment`; the view weight) and float64
network inference (:class:`agents.learning.estimator.SubgoalEstimator`), and whatever
frontiers the defaults take (the first wave's are DESIGN.md's). Times from
different episodes would mix in how the episodes differ, so three planners here see the
*same* observations: in every step of an episode driven by the default planner
("holding"), the same planner with the rules off ("reference": :data:`REFERENCE_RULE`)
and with the rules off and float32 inference ("first_wave") are asked too, in rotating
order, and each ``act`` call is timed. Their actions are thrown away; each keeps its own
state (its property cache) as it would. The shipped weights, on validation maps
(default 1500-1504), one core.

It writes ``benchmarks/results/planner_step.json`` and ``planner_step.md``: per world,
planner and team size the mean and median ``act`` time of each, and the ratios of total
time over the same steps: holding / first wave (the limit), holding / reference (the
rules) and reference / first wave (float64).
"""

from __future__ import annotations

import argparse
import datetime
import os
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks import RESULTS_DIR, provenance
from benchmarks.bench_grid import _git_commit
from mrlsp_env.io import atomic_write_json, atomic_write_text
from mrlsp_env.seeds import parse_seeds

RESULTS = RESULTS_DIR

#: The rules off: the decisions of the first-wave planners (low-probability correction on),
#: over DESIGN.md's frontiers of the raw map, as the first wave took them.
REFERENCE_RULE: dict[str, Any] = {
    "inflated_frontiers": False,
    "tie_tolerance": None,
    "commit_margin": None,
    "lineage": False,
    "min_exploration_cost": 0.0,
    "watchdog_window": None,
    "view_weight": 1.0,
}

#: The planners timed side by side: the defaults, the rules off, and the rules off with
#: float32 inference (the first wave's planner).
VARIANTS = ("holding", "reference", "first_wave")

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


def measured_seeds(parser: argparse.ArgumentParser, text: str) -> list[int]:
    """The seeds of ``--seeds``; exits through ``parser`` on a bad range or a test map."""
    try:
        seeds = parse_seeds(text)
    except ValueError as err:
        parser.error(f"--seeds: {err}")
    if any(2000 <= s < 2100 for s in seeds):
        parser.error("--seeds: 2000-2099 are the test maps; measure on 1000-1999")
    return seeds


def timing_header(
    parser: argparse.ArgumentParser, args: argparse.Namespace, argv: Sequence[str] | None
) -> dict[str, Any]:
    """Start a timing run: refuse a dirty tree, pin one core and one torch thread.

    Returns the results' header (command, commit, provenance, start date, machine,
    pinning), the commit read now, before any later edit of the tree.
    """
    source = provenance.check_or_exit(parser, args.out, args.allow_dirty)
    commit = _git_commit()
    pinning = _pin_one_core()
    import torch

    torch.set_num_threads(1)
    words = list(sys.argv[1:] if argv is None else argv)
    return {
        "command": " ".join(["python -m", parser.prog.removeprefix("python -m ").strip(), *words]),
        "commit": commit,
        "provenance": source,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": provenance.machine("numpy", "torch"),
        "pinning": pinning,
    }


def _first_wave_estimator(world: str) -> Any:
    """The shipped weights of ``world`` run in float32, as the first-wave planners did."""
    from agents.learning.estimator import SubgoalEstimator

    return SubgoalEstimator.load(world, precision="float32")


def measure(world: str, planner: str, robots: int, seeds: Sequence[int]) -> dict[str, Any]:
    """Time the three planners' ``act`` on the same observation stream of each seed."""
    from agents.protocol import TaskInfo
    from agents.registry import make_agent
    from mrlsp_env import make

    fast = _first_wave_estimator(world)
    times: dict[str, list[float]] = {name: [] for name in VARIANTS}
    for seed in seeds:
        env = make(world, num_robots=robots, camera=True)
        observations, _ = env.reset(seed=seed)
        task = TaskInfo.from_env(env)
        agents = {
            "holding": make_agent(planner),
            "reference": make_agent(planner, **REFERENCE_RULE),
            "first_wave": make_agent(planner, estimator=fast, **REFERENCE_RULE),
        }
        for agent in agents.values():
            agent.reset(task, seed=seed)
        step = 0
        while env.agents:
            names = list(VARIANTS)
            shift = step % len(names)
            for name in names[shift:] + names[:shift]:
                started = time.perf_counter()
                result = agents[name].act(observations)
                times[name].append(1e3 * (time.perf_counter() - started))
                if name == "holding":
                    actions = result
            observations, *_ = env.step(actions)
            step += 1
    case: dict[str, Any] = {
        "world": world,
        "planner": planner,
        "robots": robots,
        "seeds": list(seeds),
        "steps": len(times["holding"]),
    }
    for name, values in times.items():
        case[f"{name}_ms_mean"] = statistics.fmean(values)
        case[f"{name}_ms_median"] = statistics.median(values)
    case["ratio"] = sum(times["holding"]) / sum(times["first_wave"])
    case["rules_ratio"] = sum(times["holding"]) / sum(times["reference"])
    case["precision_ratio"] = sum(times["reference"]) / sum(times["first_wave"])
    return case


def _markdown(result: dict[str, Any]) -> str:
    lines = [
        "# Per-step planner time: issue 15's planners against the first wave's",
        "",
        f"Command: `{result['command']}`  ",
        f"Commit: `{result['commit']}`, date {result['date']}  ",
        f"Machine: {result['machine']} ({result['pinning']})",
        "",
        "Three planners act on the same observations every step (module docstring of "
        "`benchmarks/bench_planner_step.py`): *now* (the defaults: course-holding rules, "
        "float64 inference), *rules off* (DESIGN.md's frontiers, float64) and *first wave* "
        "(rules off, float32 inference). Ratios are total times over the same steps. "
        "Issue 15's limit: "
        f"now / first wave <= {result['limit']:.2f}.",
        "",
        "| world | planner | robots | steps | now, mean (median) [ms] "
        "| rules off [ms] | first wave [ms] | rules | float64 | now / first wave "
        "| within limit |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for c in result["cases"]:
        lines.append(
            f"| {c['world']} | {c['planner']} | {c['robots']} | {c['steps']} "
            f"| {c['holding_ms_mean']:.2f} ({c['holding_ms_median']:.2f}) "
            f"| {c['reference_ms_mean']:.2f} ({c['reference_ms_median']:.2f}) "
            f"| {c['first_wave_ms_mean']:.2f} ({c['first_wave_ms_median']:.2f}) "
            f"| {c['rules_ratio']:.3f} | {c['precision_ratio']:.3f} | {c['ratio']:.3f} "
            f"| {'yes' if c['ratio'] <= result['limit'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Measure every case and write the results files."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_planner_step")
    parser.add_argument("--seeds", default="1500-1504", help="validation seeds (default 1500-1504)")
    parser.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    provenance.add_allow_dirty_argument(parser)
    args = parser.parse_args(argv)
    seeds = measured_seeds(parser, args.seeds)
    head = timing_header(parser, args, argv)
    cases = []
    for world, planner, robots in CASES:
        case = measure(world, planner, robots, seeds)
        print(
            f"{world} {planner} {robots} robots: {case['holding_ms_mean']:.2f} vs "
            f"{case['first_wave_ms_mean']:.2f} ms/step (x{case['ratio']:.3f})",
            file=sys.stderr,
        )
        cases.append(case)
    result = {**head, "limit": 1.2, "cases": cases}
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out / "planner_step.json", result)
    atomic_write_text(args.out / "planner_step.md", _markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
