"""Measure the generated worlds, beside the reference generators' figures.

Run::

    python -m benchmarks.world_stats                       # office and maze, seeds 2000-2099,
                                                           # and 20 other blocks for the spread
    python -m benchmarks.world_stats --worlds office --seeds 1000-1099 --out /tmp/stats

It writes ``worlds.md`` and ``worlds.json`` to ``--out`` (default
``benchmarks/results/``), with the command, the commit and the machine. Every statistic
is a mean over the maps with its standard deviation and a 95% confidence interval of the
mean; loop counts also give the share of maps with none. Paths are 8-connected shortest
paths on the true map, in cells (side step 1, diagonal ``sqrt(2)``).

What is measured (office; the maze has the ones that apply to it):

- ``free_fraction``: free cells (hallway, room, door) over all cells.
- ``hallways``, ``hallway_length_cells`` (summed centreline cells) and
  ``hallway_intersections`` (pairs of hallways whose floors cross or meet, which
  includes a line that ends a few cells short of another), from the generator's
  :class:`~mrlsp_env.maps.office.OfficeLayout`. On a connected network, hallway loops
  = intersections - hallways + 1.
- ``hallway_loops``: holes of the hallway cells alone (8-connected pieces of the rest,
  less the one outside), the reference's ``count_loops_in_hallways``.
- ``free_space_loops``: holes of the free space with tables counted as free.
- ``rooms``, ``connecting_rooms`` (rooms with doors onto two hallways), ``doors_per_room``
  and ``tables`` (with ``tables_per_room``), counted on the semantic grid.
- ``start_in_room`` / ``start_in_hallway`` / ``start_in_door`` (and the same for the goal):
  where the generator's start and the goal lie.
- ``start_goal_path_cells`` (generator start to goal) and ``midpoint_goal_path_cells``
  (the robots' start, the midpoint of that path, to the goal).
- ``generation_ms``: seconds per world, generation only.

The reference figures (:data:`REFERENCE`) are quoted, not computed here: they were
measured the same way on the authors' generators, run as published.
"""

from __future__ import annotations

import argparse
import datetime
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import RESULTS_DIR, leaderboard, provenance
from mrlsp_env import grid
from mrlsp_env.io import atomic_write_json, atomic_write_text
from mrlsp_env.maps import WORLD_KINDS, maze, office
from mrlsp_env.maps.world import FREE, Semantic, World
from mrlsp_env.seeds import TEST_SEEDS, parse_seeds

RESULTS = RESULTS_DIR

REFERENCE_SOURCE = (
    "RAIL-group/RAIL-group-software, modules/environments/environments/{generator}, run as"
    " published on seeds 2000-2099 (100 maps), measured the same way (issue 14)"
)
REFERENCE: dict[str, dict[str, Any]] = {
    "office": {
        "generator": "office2.py",
        "figures": {
            "free_fraction": 0.300,
            "hallways": 5.0,
            "hallway_length_cells": 1218.0,
            "hallway_intersections": 4.78,
            "hallway_loops": 0.79,
            "hallway_loops_share_none": 0.43,
            "free_space_loops": 1.84,
            "free_space_loops_share_none": 0.23,
            "rooms": 57.2,
            "connecting_rooms": 1.04,
            "doors_per_room": 1.02,
            "tables": 87.5,
            "tables_per_room": 1.53,
            "start_goal_in_room": 0.73,
            "start_goal_in_hallway": 0.26,
            "midpoint_goal_path_cells": 150.0,
            "midpoint_goal_path_cells_se": 5.0,
        },
    },
    "maze": {
        "generator": "maze.py",
        "figures": {
            "free_fraction": 0.542,
            "midpoint_goal_path_cells": 74.9,
            "midpoint_goal_path_cells_se": 3.9,
        },
    },
}
"""Figures of the reference generators (issue 14's table), quoted with their provenance."""

REFERENCE_BLOCKS_SOURCE = (
    "RAIL-group/RAIL-group-software (commit 458ef87), office2.py through"
    " environments.generate.map_and_poses(map_type='office2'), with inflation_radius_m 0.4"
    " (the default of lsp.utils.command_line.get_parser, which the reference's experiment"
    " scripts use), run outside this project on seeds 1000-3099 (2,100 maps, none failed;"
    " under shapely 2, cascaded_union is unary_union and the wall-polygon step is skipped:"
    " it draws no random numbers and no grid or pose depends on it); the true grid is its"
    " occ_grid, paths measured as here, the midpoint by this project's rule."
    " On 2000-2099 it gives 149 +- 5.1 cells, the quoted 150 +- 5"
)
REFERENCE_BLOCKS: dict[str, dict[tuple[int, int], dict[str, float]]] = {
    "office": {
        (1000, 1099): {"free_fraction": 0.302, "midpoint_goal_path_cells": 142.0},
        (1100, 1199): {"free_fraction": 0.295, "midpoint_goal_path_cells": 145.2},
        (1200, 1299): {"free_fraction": 0.299, "midpoint_goal_path_cells": 138.1},
        (1300, 1399): {"free_fraction": 0.302, "midpoint_goal_path_cells": 145.5},
        (1400, 1499): {"free_fraction": 0.294, "midpoint_goal_path_cells": 144.9},
        (1500, 1599): {"free_fraction": 0.290, "midpoint_goal_path_cells": 142.9},
        (1600, 1699): {"free_fraction": 0.289, "midpoint_goal_path_cells": 142.7},
        (1700, 1799): {"free_fraction": 0.300, "midpoint_goal_path_cells": 141.9},
        (1800, 1899): {"free_fraction": 0.304, "midpoint_goal_path_cells": 141.7},
        (1900, 1999): {"free_fraction": 0.289, "midpoint_goal_path_cells": 137.8},
        (2000, 2099): {"free_fraction": 0.300, "midpoint_goal_path_cells": 149.0},
        (2100, 2199): {"free_fraction": 0.300, "midpoint_goal_path_cells": 149.4},
        (2200, 2299): {"free_fraction": 0.292, "midpoint_goal_path_cells": 149.3},
        (2300, 2399): {"free_fraction": 0.305, "midpoint_goal_path_cells": 153.3},
        (2400, 2499): {"free_fraction": 0.303, "midpoint_goal_path_cells": 141.7},
        (2500, 2599): {"free_fraction": 0.299, "midpoint_goal_path_cells": 142.5},
        (2600, 2699): {"free_fraction": 0.301, "midpoint_goal_path_cells": 144.9},
        (2700, 2799): {"free_fraction": 0.310, "midpoint_goal_path_cells": 154.2},
        (2800, 2899): {"free_fraction": 0.299, "midpoint_goal_path_cells": 146.4},
        (2900, 2999): {"free_fraction": 0.311, "midpoint_goal_path_cells": 137.7},
        (3000, 3099): {"free_fraction": 0.305, "midpoint_goal_path_cells": 145.1},
        (1000, 3099): {
            "maps": 2100,
            "free_fraction": 0.299,
            "midpoint_goal_path_cells": 144.6,
            "midpoint_goal_path_cells_se": 1.18,
        },
    },
}
"""The reference generator's own 100-map block means (its maps, not ours), quoted with
their provenance: how far one block's mean strays there. Its mean over 2,100 maps sits
below the band 145-155 that issue 14 sets for our test block, and 9 of its 21 blocks
fall inside that band."""

_ORDER = {
    "office": (
        "free_fraction",
        "hallways",
        "hallway_length_cells",
        "hallway_intersections",
        "hallway_loops",
        "free_space_loops",
        "rooms",
        "connecting_rooms",
        "doors_per_room",
        "tables",
        "tables_per_room",
        "start_goal_in_room",
        "start_goal_in_hallway",
        "start_goal_in_door",
        "start_goal_path_cells",
        "midpoint_goal_path_cells",
        "generation_ms",
    ),
    "maze": (
        "free_fraction",
        "free_space_loops",
        "start_goal_path_cells",
        "midpoint_goal_path_cells",
        "generation_ms",
    ),
}
_LOOPS = ("hallway_loops", "free_space_loops")


def holes(mask: np.ndarray) -> int:
    """Number of holes in ``mask``: 8-connected pieces of the rest not joined to the outside.

    The grid is padded with a ring of "rest" first, so everything touching the edge is
    the outside piece.
    """
    rest = np.pad(~mask.astype(bool), 1, constant_values=True)
    _, count = grid.connected_components(rest, connectivity=8)
    return int(count) - 1


def floors_meet(a: Sequence[int], b: Sequence[int], width: int) -> bool:
    """Whether two hallways' floors touch or overlap (8-connected).

    ``a`` and ``b`` are inclusive ``(row0, row1, col0, col1)`` centreline boxes; each floor
    is its centreline dilated by ``width // 2`` cells.
    """
    gap = max(0, a[0] - b[1], b[0] - a[1], a[2] - b[3], b[2] - a[3])
    return gap <= 2 * (width // 2) + 1


def _doors_per_room(semantic: np.ndarray) -> tuple[int, int, float]:
    """``(rooms, rooms with 2+ doors, doors per room)`` from the semantic grid."""
    room_labels, rooms = grid.connected_components(semantic == Semantic.ROOM, connectivity=4)
    door_labels, _ = grid.connected_components(semantic == Semantic.DOOR, connectivity=4)
    pairs: set[tuple[int, int]] = set()
    # A door cell's 4-neighbours that are room cells name the rooms it opens into.
    for d_row, d_col in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        shifted = np.roll(room_labels, (-d_row, -d_col), axis=(0, 1))
        both = (door_labels > 0) & (shifted > 0)
        pairs.update(zip(door_labels[both].tolist(), shifted[both].tolist(), strict=True))
    per_room = np.zeros(int(rooms) + 1, dtype=np.int64)
    for _, room in pairs:
        per_room[room] += 1
    rooms = int(rooms)
    connecting = int((per_room[1:] >= 2).sum())
    return rooms, connecting, (float(per_room[1:].sum()) / rooms if rooms else 0.0)


def _path_cells(world: World) -> tuple[float, float]:
    """``(generator start to goal, start to goal)`` shortest-path lengths [cells]."""
    dist = grid.distance_field(world.occupancy == FREE, [world.goal_cell])
    gen = world.cell_of(world.generator_start)
    return float(dist[gen]), float(dist[world.start_cell])


def measure(world: World, layout: office.OfficeLayout | None = None) -> dict[str, float]:
    """Return the statistics of one world (module docstring); ``layout`` for an office."""
    sem = world.semantic
    free = world.occupancy == FREE
    out: dict[str, float] = {"free_fraction": float(free.mean())}
    out["start_goal_path_cells"], out["midpoint_goal_path_cells"] = _path_cells(world)
    out["free_space_loops"] = float(holes(free | (sem == Semantic.CLUTTER)))
    if world.kind != "office":
        return out
    if layout is None:
        raise ValueError("measure: an office needs its layout (office.generate_with_layout)")
    lines = layout.hallways
    out["hallways"] = float(len(lines))
    out["hallway_length_cells"] = float(sum(r1 - r0 + c1 - c0 + 1 for r0, r1, c0, c1 in lines))
    width = world.params.hallway_width_cells
    out["hallway_intersections"] = float(
        sum(floors_meet(a, b, width) for i, a in enumerate(lines) for b in lines[i + 1 :])
    )
    out["hallway_loops"] = float(holes(sem == Semantic.HALLWAY))
    rooms, connecting, doors = _doors_per_room(sem)
    _, tables = grid.connected_components(sem == Semantic.CLUTTER, connectivity=8)
    out.update(
        rooms=float(rooms),
        connecting_rooms=float(connecting),
        doors_per_room=doors,
        tables=float(tables),
        tables_per_room=float(tables) / rooms if rooms else 0.0,
    )
    places = [sem[world.cell_of(world.generator_start)], sem[world.goal_cell]]
    for name, cls in (
        ("room", Semantic.ROOM),
        ("hallway", Semantic.HALLWAY),
        ("door", Semantic.DOOR),
    ):
        out[f"start_goal_in_{name}"] = sum(p == cls for p in places) / len(places)
    return out


BLOCK = 100
"""Seeds per block in the block table (``--blocks``)."""
DEFAULT_BLOCKS = (*range(1000, 2000), *range(2100, 3100))
"""The block table's default seeds: every block of 100 from 1000 to 3099 but the test maps'
(training 1000-1499, validation 1500-1599, and maps nobody trains or tunes on)."""
BLOCK_STATS = (
    "free_fraction",
    "hallway_intersections",
    "hallway_loops",
    "free_space_loops",
    "midpoint_goal_path_cells",
)
"""Statistics of the block table."""


def measure_blocks(kind: str, seeds: Sequence[int]) -> tuple[list[dict[str, Any]], dict]:
    """Means of :data:`BLOCK_STATS` per block of :data:`BLOCK` seeds, and pooled over all.

    Returns:
        ``(blocks, pooled)``: one ``{"seeds", "means"}`` per block, and per statistic
        the pooled mean and its standard error (with ``maps``).
    """
    blocks, rows = [], []
    for start in range(0, len(seeds), BLOCK):
        part = list(seeds[start : start + BLOCK])
        measured = measure_worlds(kind, part)
        means = {n: s["mean"] for n, s in measured["stats"].items() if n in BLOCK_STATS}
        blocks.append({"seeds": [part[0], part[-1]], "means": means})
        rows += measured["per_map"]
    pooled: dict[str, Any] = {"maps": len(rows)}
    for name in blocks[0]["means"]:
        values = np.asarray([r[name] for r in rows], dtype=np.float64)
        pooled[name] = {
            "mean": float(values.mean()),
            "se": float(values.std(ddof=1) / math.sqrt(values.size)) if values.size > 1 else 0.0,
        }
    return blocks, pooled


def _summary(values: Sequence[float]) -> dict[str, float]:
    arr = np.asarray(values, dtype=np.float64)
    sd = float(arr.std(ddof=1)) if arr.size > 1 else 0.0
    return {
        "mean": float(arr.mean()),
        "sd": sd,
        "ci95": 1.96 * sd / math.sqrt(arr.size),
        "min": float(arr.min()),
        "max": float(arr.max()),
        "share_none": float((arr == 0).mean()),
    }


def measure_worlds(kind: str, seeds: Sequence[int]) -> dict[str, Any]:
    """Generate ``kind`` at full size for each seed and summarise every statistic."""
    if kind not in WORLD_KINDS:
        raise ValueError(f"world kind must be one of {WORLD_KINDS}, got {kind!r}")
    rows: list[dict[str, float]] = []
    for seed in seeds:
        t0 = time.perf_counter()
        if kind == "office":
            world, layout = office.generate_with_layout(seed)
        else:
            world, layout = maze.generate(seed), None
        elapsed = time.perf_counter() - t0
        row = measure(world, layout)
        row["generation_ms"] = 1e3 * elapsed
        rows.append(row)
    return {
        "seeds": [int(seeds[0]), int(seeds[-1])],
        "maps": len(rows),
        "stats": {name: _summary([r[name] for r in rows]) for name in _ORDER[kind]},
        "per_map": [{"seed": int(s), **r} for s, r in zip(seeds, rows, strict=True)],
    }


def _fmt(value: float) -> str:
    if abs(value) >= 100:
        return f"{value:.0f}"
    if abs(value) >= 10:
        return f"{value:.1f}"
    return f"{value:.3f}" if abs(value) < 1 else f"{value:.2f}"


def _range_row(means: Sequence[dict[str, float]], names: Sequence[str]) -> str:
    """The block table's last row: the lowest and highest block mean of each statistic."""
    cells = [f"{_fmt(min(m[n] for m in means))} to {_fmt(max(m[n] for m in means))}" for n in names]
    return f"| range of the {len(means)} block means | " + " | ".join(cells) + " |"


def _reference_blocks(kind: str) -> list[str]:
    """Markdown lines of :data:`REFERENCE_BLOCKS` for ``kind`` (none if there are none)."""
    blocks = REFERENCE_BLOCKS.get(kind)
    if not blocks:
        return []
    names = [n for n in BLOCK_STATS if n in next(iter(blocks.values()))]
    lines = [
        "",
        "The reference generator's own blocks (its maps, quoted):",
        "",
        "| seeds | " + " | ".join(names) + " |",
        "|---" + "|---:" * len(names) + "|",
    ]
    for (first, last), figures in blocks.items():
        cells = []
        for n in names:
            cell = _fmt(figures[n])
            if f"{n}_se" in figures:
                cell += f" +- {_fmt(figures[f'{n}_se'])}"
            cells.append(cell)
        label = f"{first}-{last}"
        if "maps" in figures:
            label = f"all {figures['maps']} maps, {label} (mean +- SE)"
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    means = [f for f in blocks.values() if "maps" not in f]
    lines.append(_range_row(means, names))
    lines += ["", f"Reference blocks: {REFERENCE_BLOCKS_SOURCE}."]
    return lines


def _markdown(result: dict[str, Any]) -> str:
    lines = [
        "# Generated worlds, measured",
        "",
        f"Command: `{result['command']}`  ",
        f"Commit: `{result['commit']}`, date {result['date']}  ",
        f"Machine: {result['machine']}",
        "",
        "Means over the maps, with the standard deviation, the 95% confidence interval of the"
        " mean, the range, and for loop counts the share of maps with none. Paths are"
        " 8-connected shortest paths on the true map, in cells. What each row counts:"
        " `python -m benchmarks.world_stats --help` and the module docstring.",
    ]
    for kind, res in result["worlds"].items():
        ref = REFERENCE[kind]
        figures = ref["figures"]
        lines += [
            "",
            f"## {kind} (seeds {res['seeds'][0]}-{res['seeds'][1]}, {res['maps']} maps)",
            "",
            "| statistic | mean | sd | 95% CI | min | max | maps with none |"
            f" reference {ref['generator']} |",
            "|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for name, s in res["stats"].items():
            none = f"{100 * s['share_none']:.0f}%" if name in _LOOPS else ""
            quoted = figures.get(name)
            ref_cell = "" if quoted is None else _fmt(quoted)
            if name in _LOOPS and f"{name}_share_none" in figures:
                ref_cell += f" ({100 * figures[f'{name}_share_none']:.0f}% none)"
            if f"{name}_se" in figures:
                ref_cell += f" (SE {_fmt(figures[f'{name}_se'])})"
            if name == "start_goal_in_room" and "start_goal_in_room" in figures:
                ref_cell = _fmt(figures["start_goal_in_room"])
            lines.append(
                f"| {name} | {_fmt(s['mean'])} | {_fmt(s['sd'])} | +- {_fmt(s['ci95'])} |"
                f" {_fmt(s['min'])} | {_fmt(s['max'])} | {none} | {ref_cell} |"
            )
        lines += ["", f"Reference: {REFERENCE_SOURCE.format(generator=ref['generator'])}."]
        blocks = result.get("blocks", {}).get(kind)
        if blocks:
            names = [n for n in BLOCK_STATS if n in blocks[0]["means"]]
            lines += [
                "",
                f"### How much a 100-map mean varies: {kind}, blocks of {BLOCK} seeds",
                "",
                "The same statistics over other seed blocks (no test map among them) show"
                " how far the mean of one block of 100 maps, such as the test maps above,"
                " strays by chance.",
                "",
                "| seeds | " + " | ".join(names) + " |",
                "|---" + "|---:" * len(names) + "|",
            ]
            for b in blocks:
                cells = " | ".join(_fmt(b["means"][n]) for n in names)
                lines.append(f"| {b['seeds'][0]}-{b['seeds'][1]} | {cells} |")
            pooled = result["blocks_pooled"][kind]
            cells = " | ".join(
                f"{_fmt(pooled[n]['mean'])} +- {_fmt(pooled[n]['se'])}" for n in names
            )
            lines.append(f"| all {pooled['maps']} maps (mean +- SE) | {cells} |")
            lines.append(_range_row([b["means"] for b in blocks], names))
            lines += _reference_blocks(kind)
    lines += [
        "",
        "The paper's known-map maze mean (130.55 cells) cannot come from maps like these: the"
        " reference maze generator's own midpoint-to-goal mean is about 75 cells, and no unit"
        " or resolution factor explains both it and the office figure. The leaderboard's"
        " paper ratios for the maze rest on that number.",
    ]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Measure the worlds and write ``worlds.md`` and ``worlds.json``; returns the exit code."""
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks.world_stats", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "--worlds", nargs="+", choices=WORLD_KINDS, default=list(WORLD_KINDS), help="worlds"
    )
    parser.add_argument(
        "--seeds", type=parse_seeds, default=list(TEST_SEEDS), help="e.g. 2000-2099"
    )
    parser.add_argument(
        "--blocks",
        type=lambda text: parse_seeds(text) if text.strip() else [],
        default=list(DEFAULT_BLOCKS),
        help="seeds measured in blocks of 100 to show the spread of a 100-map mean"
        " (default 1000-1999 and 2100-3099: every block but the test maps'; '' for none)",
    )
    parser.add_argument("--out", type=Path, default=RESULTS, help="results folder")
    provenance.add_allow_dirty_argument(parser)
    args = parser.parse_args(argv)
    source = provenance.check_or_exit(parser, args.out, args.allow_dirty)
    result = {
        "command": "python -m benchmarks.world_stats"
        + "".join(f" {a}" for a in (sys.argv[1:] if argv is None else argv)),
        "commit": leaderboard._git_commit(),
        "provenance": source,
        "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "machine": leaderboard.machine(),
        "reference": {
            kind: {"source": REFERENCE_SOURCE.format(generator=ref["generator"]), **ref}
            for kind, ref in REFERENCE.items()
        },
        "reference_blocks": {
            "source": REFERENCE_BLOCKS_SOURCE,
            **{
                kind: [{"seeds": list(k), **v} for k, v in blocks.items()]
                for kind, blocks in REFERENCE_BLOCKS.items()
            },
        },
        "worlds": {kind: measure_worlds(kind, args.seeds) for kind in args.worlds},
    }
    if args.blocks:
        measured = {kind: measure_blocks(kind, args.blocks) for kind in args.worlds}
        result["blocks"] = {kind: m[0] for kind, m in measured.items()}
        result["blocks_pooled"] = {kind: m[1] for kind, m in measured.items()}
    atomic_write_json(args.out / "worlds.json", result)
    atomic_write_text(args.out / "worlds.md", _markdown(result))
    sys.stdout.write(_markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
