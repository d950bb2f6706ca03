"""Generate worlds and write their top-down pictures: ``python -m mrlsp_env.maps``.

Also installed as the ``mrlsp-worlds`` console script. Example::

    mrlsp-worlds --world office maze --seeds 2000-2003 --out worlds

writes ``worlds/office_2000.png`` ... and ``worlds/index.json`` with one summary per
world (shape, start, goal, start-to-goal path length in metres, fingerprint).
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mrlsp_env import grid
from mrlsp_env.io import atomic_write_json
from mrlsp_env.maps import WORLD_KINDS, generate, small_config
from mrlsp_env.maps.world import FREE, World
from mrlsp_env.render import save_png, world_image
from mrlsp_env.seeds import parse_seeds

log = logging.getLogger("mrlsp_env.maps")


def summarise(world: World) -> dict[str, object]:
    """Return a JSON-ready summary of ``world``."""
    dist = grid.distance_field(world.occupancy == FREE, [world.start_cell])
    return {
        "kind": world.kind,
        "seed": world.seed,
        "shape": list(world.shape),
        "resolution_m": world.resolution_m,
        "start_xy_m": [world.start.x, world.start.y],
        "goal_xy_m": [world.goal.x, world.goal.y],
        "start_to_goal_m": float(dist[world.goal_cell] * world.resolution_m),
        "free_fraction": float(np.mean(world.occupancy == FREE)),
        "fingerprint": world.fingerprint(),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point; returns the process exit code."""
    parser = argparse.ArgumentParser(prog="mrlsp-worlds", description=__doc__.split("\n")[0])
    parser.add_argument("--world", nargs="+", choices=WORLD_KINDS, default=list(WORLD_KINDS))
    parser.add_argument(
        "--seeds", default="2000-2003", help="e.g. 2000-2099 or 1,2,5 (default: %(default)s)"
    )
    parser.add_argument(
        "--out", type=Path, default=Path("worlds"), help="output folder (default: %(default)s)"
    )
    parser.add_argument(
        "--scale", type=int, default=2, help="pixels per cell (default: %(default)s)"
    )
    parser.add_argument("--small", action="store_true", help="use the small test-size configs")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as err:
        parser.error(str(err))
    if args.scale < 1:
        parser.error(f"--scale must be a positive integer, got {args.scale}")
    jobs = [(kind, seed) for kind in args.world for seed in seeds]
    summaries = []
    started = time.perf_counter()
    for kind, seed in tqdm(jobs, desc="worlds", unit="world", disable=not sys.stderr.isatty()):
        cfg = small_config(kind) if args.small else None
        world = generate(kind, seed, cfg)
        path = save_png(world_image(world, scale=args.scale), args.out / f"{kind}_{seed}.png")
        summary = summarise(world)
        summary["picture"] = path.name
        summaries.append(summary)
    atomic_write_json(args.out / "index.json", {"worlds": summaries})
    log.info(
        "wrote %d pictures and index.json to %s in %.1f s",
        len(summaries),
        args.out,
        time.perf_counter() - started,
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
