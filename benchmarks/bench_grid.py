"""Time the Rust distance field against scipy, stopped searches, and world generation.

Run::

    python -m benchmarks.bench_grid

It writes ``benchmarks/results/grid.json`` and ``benchmarks/results/grid.md`` (with the
command, the commit and the machine). Both timings of a pair run in the same process,
interleaved, so a busy machine slows both alike: compare the ratios.

The reference is ``scipy.sparse.csgraph.dijkstra`` on the explicit 8-connected grid
graph (:mod:`benchmarks.baselines`); it is timed with and without building the graph.
scikit-image's ``MCP_Geometric`` (the authors' choice) is timed too when installed.
"""

from __future__ import annotations

import argparse
import datetime
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy.sparse.csgraph import dijkstra

from benchmarks import RESULTS_DIR, provenance
from benchmarks.baselines import distance_field_scipy, grid_graph
from mrlsp_env import grid
from mrlsp_env.io import atomic_write_json, atomic_write_text
from mrlsp_env.maps import WORLD_KINDS, generate, small_config
from mrlsp_env.maps.world import FREE

RESULTS = RESULTS_DIR
#: Training seeds (never the test maps 2000-2099).
SEEDS = range(1000, 1020)


def _times(fn: Callable[[], object], repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return out


def _interleaved(fns: dict[str, Callable[[], object]], repeats: int) -> dict[str, list[float]]:
    """Time each function ``repeats`` times, alternating between them."""
    for fn in fns.values():  # warm-up: imports, caches
        fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            times[name].extend(_times(fn, 1))
    return times


def _stats(samples: list[float]) -> dict[str, float]:
    return {
        "median_ms": 1e3 * statistics.median(samples),
        "min_ms": 1e3 * min(samples),
        "mean_ms": 1e3 * statistics.fmean(samples),
        "n": len(samples),
    }


def bench_distance_field(repeats: int) -> dict[str, object]:
    """Rust vs scipy on the full-size office grid of a training seed."""
    world = generate("office", SEEDS[0])
    free = world.occupancy == FREE
    sources = np.array([world.start_cell], dtype=np.int64)
    graph = grid_graph(free, sources)
    flat = int(sources[0, 0] * free.shape[1] + sources[0, 1])
    fns: dict[str, Callable[[], object]] = {
        "rust": lambda: grid.distance_field(free, sources),
        "scipy_graph_and_dijkstra": lambda: distance_field_scipy(free, sources),
        "scipy_dijkstra_only": lambda: dijkstra(graph, directed=True, indices=flat),
    }
    try:
        from skimage.graph import MCP_Geometric

        costs = np.where(free, 1.0, np.inf)
        fns["skimage_mcp_geometric"] = lambda: MCP_Geometric(costs).find_costs([tuple(sources[0])])
    except ImportError:
        pass
    rust = grid.distance_field(free, sources)
    ref = distance_field_scipy(free, sources)
    finite = np.isfinite(ref)
    assert np.array_equal(np.isfinite(rust), finite)
    max_error = float(np.abs(rust[finite] - ref[finite]).max())
    times = _interleaved(fns, repeats)
    stats = {name: _stats(samples) for name, samples in times.items()}
    rust_ms = stats["rust"]["median_ms"]
    return {
        "grid_shape": list(free.shape),
        "seed": SEEDS[0],
        "max_abs_difference_cells": max_error,
        "timings": stats,
        "speedup_vs": {
            name: s["median_ms"] / rust_ms for name, s in stats.items() if name != "rust"
        },
    }


def explored_maps(steps: Sequence[int], seeds: Sequence[int]) -> list[dict[str, Any]]:
    """Team maps of 2-robot optimistic office episodes after ``steps`` moves (training seeds)."""
    from agents import make_agent
    from agents.navigation import team_view
    from agents.protocol import TaskInfo
    from mrlsp_env import office_v0, subgoals

    maps = []
    for seed in seeds:
        env = office_v0.parallel_env(num_robots=2)
        observations, _ = env.reset(seed=seed)
        task = TaskInfo.from_env(env)
        planner = make_agent("optimistic")
        planner.reset(task, seed=seed)
        for step in range(1, max(steps) + 1):
            if not env.agents:
                break
            observations, *_ = env.step(planner.act(observations))
            if step in steps and env.agents:
                view = team_view(observations, task)
                frontiers = subgoals.FrontierTracker().update(view.known)
                maps.append({"seed": seed, "step": step, "view": view, "frontiers": frontiers})
    return maps


def bench_stopped_search(repeats: int) -> dict[str, object]:
    """Whole distance fields vs searches stopped once their targets are final.

    The planners' three kinds of search (DESIGN.md section 5) on team maps of partly
    explored office episodes: the goal through unknown space to the frontier points,
    each robot through known space to them, and the goal through optimistic space to
    the robots. Both sides run on one thread and must give identical distances.
    """
    from mrlsp_env import subgoals

    maps = explored_maps((20, 80, 160), range(1000, 1004))
    times: dict[str, dict[str, list[float]]] = {}
    for case in maps:
        view, frontiers = case["view"], case["frontiers"]
        if not frontiers:
            continue
        known = view.known
        points = np.array([f.point for f in frontiers], dtype=np.int64)
        known_space = known == 0
        for f in frontiers:
            known_space[f.cells[:, 0], f.cells[:, 1]] = True
        jobs = {
            "goal -> frontiers (unknown)": (known == -1, [view.goal_cell], points),
            "robots -> frontiers (known)": (known_space, view.cells[:1], points),
            "goal -> robots (optimistic)": (known != 1, [view.goal_cell], view.cells),
        }
        for name, (mask, sources, targets) in jobs.items():
            whole = grid.distance_field(mask, sources)[tuple(np.asarray(targets).T)]
            stopped = grid.distances_at(mask, sources, targets)
            assert np.array_equal(whole, stopped), name
            pair = _interleaved(
                {
                    "whole": lambda m=mask, s=sources: grid.distance_field(m, s),
                    "stopped": lambda m=mask, s=sources, t=targets: grid.distances_at(m, s, t),
                },
                repeats,
            )
            for side, samples in pair.items():
                times.setdefault(name, {}).setdefault(side, []).extend(samples)

        def every(v=view, f=frontiers):
            return subgoals.subgoal_distances(v.known, v.cells, f, v.goal_cell)

        def planners(v=view, f=frontiers):
            return subgoals.subgoal_distances(
                v.known, v.cells, f, v.goal_cell, robots_to_goal=False
            )

        calls = _interleaved(
            {
                "subgoal_distances (all three, one call)": every,
                "subgoal_distances as the planners call it (no goal -> robots)": planners,
            },
            repeats,
        )
        for name, samples in calls.items():
            times.setdefault(name, {}).setdefault("stopped", []).extend(samples)
    return {
        "maps": [f"seed {c['seed']} step {c['step']}" for c in maps],
        "grid_shape": list(maps[0]["view"].known.shape),
        "timings": {
            name: {side: _stats(samples) for side, samples in sides.items()}
            for name, sides in times.items()
        },
    }


def bench_generation(seeds: Sequence[int]) -> dict[str, object]:
    """Seconds per world for each generator, at full size and at the tests' small size."""
    out: dict[str, object] = {}
    for kind in WORLD_KINDS:
        for size, cfg in (("full", None), ("small", small_config(kind))):
            generate(kind, seeds[0], cfg)
            samples = []
            for seed in seeds:
                samples.extend(_times(lambda k=kind, s=seed, c=cfg: generate(k, s, c), 1))
            out[kind if size == "full" else f"{kind} (small)"] = {
                **_stats(samples),
                "max_ms": 1e3 * max(samples),
                "seeds": [seeds[0], seeds[-1]],
            }
    return out


def _git_commit() -> str:
    """The short commit of this code, ``-dirty`` with uncommitted code changes.

    Dirty as :mod:`benchmarks.provenance` counts it: results files are outputs, not code.
    """
    return provenance.short_commit()


def _markdown(result: dict) -> str:
    df = result["distance_field"]
    lines = [
        "# Grid toolkit and world generation benchmark",
        "",
        f"Command: `{result['command']}`  ",
        f"Commit: `{result['commit']}`, date {result['date']}  ",
        f"Machine: {result['machine']}",
        "",
        f"## Distance field on the full office grid ({df['grid_shape'][0]} x {df['grid_shape'][1]},"
        f" seed {df['seed']})",
        "",
        "| implementation | median [ms] | min [ms] | Rust speed-up |",
        "|---|---:|---:|---:|",
    ]
    for name, s in df["timings"].items():
        speedup = df["speedup_vs"].get(name)
        lines.append(
            f"| {name} | {s['median_ms']:.2f} | {s['min_ms']:.2f} | "
            f"{'1.0 (this)' if speedup is None else f'{speedup:.1f}x'} |"
        )
    lines += [
        "",
        f"Largest difference between Rust and scipy: {df['max_abs_difference_cells']:.2e} cells.",
    ]
    stopped = result.get("stopped_search")
    if stopped:
        lines += [
            "",
            "## Whole fields vs searches stopped at their targets (office, 2 robots)",
            "",
            f"Team maps of optimistic episodes ({', '.join(stopped['maps'])}), grid"
            f" {stopped['grid_shape'][0]} x {stopped['grid_shape'][1]}; both give identical"
            " distances at the targets (checked). Medians over maps and repeats.",
            "",
            "| search | whole field [ms] | stopped [ms] | speed-up |",
            "|---|---:|---:|---:|",
        ]
        for name, sides in stopped["timings"].items():
            whole = sides.get("whole")
            fast = sides["stopped"]["median_ms"]
            cell = f"{whole['median_ms']:.2f}" if whole else "—"
            ratio = f"{whole['median_ms'] / fast:.1f}x" if whole else "—"
            lines.append(f"| {name} | {cell} | {fast:.2f} | {ratio} |")
    lines += [
        "",
        "## World generation (milliseconds per world; small: the size the tests use)",
        "",
        "| world | median [ms] | mean [ms] | max [ms] | seeds |",
        "|---|---:|---:|---:|---|",
    ]
    for kind, s in result["generation"].items():
        lines.append(
            f"| {kind} | {s['median_ms']:.1f} | {s['mean_ms']:.1f} | {s['max_ms']:.1f} |"
            f" {s['seeds'][0]}-{s['seeds'][1]} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and write its results; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=20, help="timings per implementation")
    parser.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    provenance.add_allow_dirty_argument(parser)
    args = parser.parse_args(argv)
    source = provenance.check_or_exit(parser, args.out, args.allow_dirty)
    result = {
        "command": "python -m benchmarks.bench_grid"
        + "".join(f" {a}" for a in (argv or sys.argv[1:])),
        "commit": _git_commit(),
        "provenance": source,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": provenance.machine("numpy", "scipy"),
        "distance_field": bench_distance_field(args.repeats),
        "stopped_search": bench_stopped_search(args.repeats),
        "generation": bench_generation(list(SEEDS)),
    }
    atomic_write_json(args.out / "grid.json", result)
    atomic_write_text(args.out / "grid.md", _markdown(result))
    sys.stdout.write(_markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
