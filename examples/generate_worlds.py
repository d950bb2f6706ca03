"""Generate an office and a guided maze, print what they hold, and save their pictures.

Run::

    python examples/generate_worlds.py --out worlds_example
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from mrlsp_env import grid
from mrlsp_env.maps import FREE, maze, office
from mrlsp_env.render import save_png, world_image


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("worlds_example"))
    parser.add_argument("--seed", type=int, default=1000, help="a training-map seed")
    parser.add_argument("--small", action="store_true", help="small test-size worlds")
    args = parser.parse_args()

    worlds = [
        office.generate(args.seed, office.OfficeConfig.small() if args.small else None),
        maze.generate(args.seed, maze.MazeConfig.small() if args.small else None),
    ]
    for world in worlds:
        # Path length from the start to the goal on the true map, in metres.
        dist = grid.distance_field(world.occupancy == FREE, [world.start_cell])
        length_m = dist[world.goal_cell] * world.resolution_m
        rows, cols = world.shape
        print(
            f"{world.kind:6s} seed {world.seed}: {rows} x {cols} cells at {world.resolution_m} m, "
            f"{np.mean(world.occupancy == FREE):.0%} free, start ({world.start.x:.1f}, "
            f"{world.start.y:.1f}) m, goal ({world.goal.x:.1f}, {world.goal.y:.1f}) m, "
            f"shortest path {length_m:.1f} m"
        )
        path = save_png(
            world_image(world, scale=4 if args.small else 2),
            args.out / f"{world.kind}_{world.seed}.png",
        )
        print(f"       picture: {path}")


if __name__ == "__main__":
    main()
