"""The planners' goal field searched afresh each step against kept between steps.

Run::

    python -m benchmarks.bench_goal_field

Every step a frontier planner needs each frontier's distance to the goal through unknown
space. :func:`mrlsp_env.subgoals.subgoal_distances` searches it afresh each call;
:class:`mrlsp_env.subgoals.GoalField` keeps the search between an episode's steps. Two
measurements, each side by side in one run (compare the ratios; this machine is shared):

- the search alone: every step's team map of 2-robot optimistic office episodes
  (training seeds 1000-1003), each side playing the whole episode once per repeat, in
  alternation; both must give the same distances bit for bit;
- whole planner steps: two copies of a planner act on the same observations every step
  of validation episodes, one with its kept field and one whose field searches afresh
  (in alternating order, one core, one torch thread); their actions must be equal.

It writes ``benchmarks/results/goal_field.json`` and ``goal_field.md``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import RESULTS_DIR, provenance
from benchmarks.bench_planner_step import measured_seeds, timing_header
from mrlsp_env.io import atomic_write_json, atomic_write_text

#: (world, planner, robots) whose whole steps are timed.
CASES = (
    ("office", "optimistic", 1),
    ("office", "lsa_lsp", 1),
    ("office", "lsa_lsp", 3),
    ("office", "mrlsp", 2),
)


class OneOffField:
    """A stand-in for :class:`~mrlsp_env.subgoals.GoalField` that searches afresh."""

    def frontier_to_goal(self, known: Any, frontiers: Any, goal_cell: Any) -> np.ndarray:
        """``subgoal_distances``' ``frontier_to_goal``."""
        from mrlsp_env import subgoals

        dist = subgoals.subgoal_distances(known, [], frontiers, goal_cell, robots_to_goal=False)
        return dist.frontier_to_goal


def bench_search(repeats: int, steps: int = 160) -> dict[str, Any]:
    """The goal -> frontier search alone over every step of optimistic office episodes.

    The team maps are :func:`benchmarks.bench_grid.explored_maps` after each of the
    first ``steps`` moves (steps without frontiers left out).
    """
    from benchmarks.bench_grid import explored_maps
    from mrlsp_env import grid, subgoals

    seeds = range(1000, 1004)
    maps = explored_maps(range(1, steps + 1), seeds)
    episodes = [
        [
            (m["view"].known, m["frontiers"], m["view"].goal_cell)
            for m in maps
            if m["seed"] == seed and m["frontiers"]
        ]
        for seed in seeds
    ]

    def fresh(sequence):
        return [
            grid.distances_at(known == -1, [goal], np.array([f.point for f in frontiers]))
            for known, frontiers, goal in sequence
        ]

    def kept(sequence):
        field = subgoals.GoalField()
        return [field.frontier_to_goal(known, fs, goal) for known, fs, goal in sequence]

    per_step: dict[str, list[float]] = {"searched each step": [], "kept (GoalField)": []}
    for sequence in episodes:
        a, b = fresh(sequence), kept(sequence)
        assert all(x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True))
        for _ in range(repeats):
            for name, fn in (("searched each step", fresh), ("kept (GoalField)", kept)):
                started = time.perf_counter()
                fn(sequence)
                per_step[name].append(1e3 * (time.perf_counter() - started) / len(sequence))
    medians = {name: statistics.median(v) for name, v in per_step.items()}
    return {
        "seeds": [1000, 1003],
        "steps": sum(len(s) for s in episodes),
        "median_ms_per_step": medians,
        "speedup": medians["searched each step"] / medians["kept (GoalField)"],
    }


def _frontier_agent(agent: Any) -> Any:
    """The frontier agent inside a registry planner (the one that holds the goal field)."""
    if hasattr(agent, "_goal_field"):
        return agent
    for value in getattr(agent, "__dict__", {}).values():
        if hasattr(value, "_goal_field"):
            return value
    raise TypeError(f"{type(agent).__name__} holds no goal field")


def bench_steps(world: str, planner: str, robots: int, seeds: Sequence[int]) -> dict[str, Any]:
    """Whole ``act`` calls with the kept field and with one that searches afresh."""
    from agents.protocol import TaskInfo
    from agents.registry import make_agent
    from mrlsp_env import make

    times: dict[str, list[float]] = {"kept": [], "one-off": []}
    for seed in seeds:
        env = make(world, num_robots=robots, camera=True)
        observations, _ = env.reset(seed=seed)
        task = TaskInfo.from_env(env)
        agents = {name: make_agent(planner) for name in times}
        for agent in agents.values():
            agent.reset(task, seed=seed)
        _frontier_agent(agents["one-off"])._goal_field = OneOffField()
        step = 0
        while env.agents:
            actions = {}
            for name in list(agents)[:: 1 if step % 2 == 0 else -1]:
                started = time.perf_counter()
                actions[name] = agents[name].act(observations)
                times[name].append(1e3 * (time.perf_counter() - started))
            if actions["kept"] != actions["one-off"]:
                raise AssertionError(f"{planner} seed {seed} step {step}: the actions differ")
            observations, *_ = env.step(actions["kept"])
            step += 1
    return {
        "world": world,
        "planner": planner,
        "robots": robots,
        "seeds": list(seeds),
        "steps": len(times["kept"]),
        "kept_ms_mean": statistics.fmean(times["kept"]),
        "one_off_ms_mean": statistics.fmean(times["one-off"]),
        "ratio": sum(times["kept"]) / sum(times["one-off"]),
    }


def _markdown(result: dict[str, Any]) -> str:
    search = result["search"]
    lines = [
        "# The goal field searched each step vs kept between steps",
        "",
        f"Command: `{result['command']}`  ",
        f"Commit: `{result['commit']}`, date {result['date']}  ",
        f"Machine: {result['machine']} ({result['pinning']})",
        "",
        "Module docstring of `benchmarks/bench_goal_field.py` for the method. Both sides of"
        " each row ran side by side in one run: compare the ratios, not the absolute times"
        " across files.",
        "",
        "## The search alone (office, 2 robots, optimistic episodes)",
        "",
        f"Every step of seeds {search['seeds'][0]}-{search['seeds'][1]} ({search['steps']}"
        " steps with frontiers): goal -> frontier points through unknown space, identical"
        " bit for bit (checked). Median time per step over episodes and repeats.",
        "",
        "| search | median [ms/step] |",
        "|---|---:|",
    ]
    for name, value in search["median_ms_per_step"].items():
        lines.append(f"| {name} | {value:.2f} |")
    lines += [
        "",
        f"Speed-up of the kept field: {search['speedup']:.1f}x.",
        "",
        "## Whole planner steps (same observations, same actions checked)",
        "",
        "| world | planner | robots | seeds | steps | kept [ms/step] | afresh [ms/step] |"
        " kept / afresh |",
        "|---|---|---:|---|---:|---:|---:|---:|",
    ]
    for c in result["cases"]:
        lines.append(
            f"| {c['world']} | {c['planner']} | {c['robots']} | {c['seeds'][0]}-{c['seeds'][-1]}"
            f" | {c['steps']} | {c['kept_ms_mean']:.2f} | {c['one_off_ms_mean']:.2f} |"
            f" {c['ratio']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Measure and write the results files."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.bench_goal_field")
    parser.add_argument("--seeds", default="1500-1502", help="validation seeds of the steps")
    parser.add_argument("--repeats", type=int, default=5, help="passes per side (search alone)")
    parser.add_argument("--out", type=Path, default=RESULTS_DIR, help="results folder")
    provenance.add_allow_dirty_argument(parser)
    args = parser.parse_args(argv)
    seeds = measured_seeds(parser, args.seeds)
    if args.repeats < 1:
        parser.error(f"--repeats must be at least 1, got {args.repeats}")
    head = timing_header(parser, args, argv)
    result: dict[str, Any] = {**head, "search": bench_search(args.repeats), "cases": []}
    for world, planner, robots in CASES:
        case = bench_steps(world, planner, robots, seeds)
        print(f"{world} {planner} {robots}: kept / afresh {case['ratio']:.3f}", file=sys.stderr)
        result["cases"].append(case)
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out / "goal_field.json", result)
    atomic_write_text(args.out / "goal_field.md", _markdown(result))
    sys.stdout.write(_markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
