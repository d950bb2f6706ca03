"""Play one episode with random legal actions and save it as a video.

Run::

    python examples/random_policy_video.py --world maze --robots 3 --out random_maze.mp4

The world is small by default (a few seconds); ``--full`` plays the full-size reference
world with the default 128 x 512 camera. A ``.gif`` output works too.
"""

from __future__ import annotations

import argparse
import functools
from pathlib import Path

from mrlsp_env import make
from mrlsp_env.video import record_episode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--world", choices=["office", "maze"], default="office")
    parser.add_argument("--robots", type=int, default=2, help="team size (1 to 8)")
    parser.add_argument("--seed", type=int, default=1000, help="a training-map seed")
    parser.add_argument("--full", action="store_true", help="full-size world and camera")
    parser.add_argument("--max-steps", type=int, default=300, help="stop after this many steps")
    parser.add_argument("--fps", type=float, default=10)
    parser.add_argument("--out", type=Path, default=Path("random_policy.mp4"))
    args = parser.parse_args()

    settings = {} if args.full else {"camera_height_px": 32, "camera_width_px": 128}
    env_fn = functools.partial(
        make, args.world, small=not args.full, num_robots=args.robots, **settings
    )
    summary = record_episode(
        env_fn, args.out, seed=args.seed, max_steps=args.max_steps, fps=args.fps
    )
    info = next(iter(summary["infos"].values()), {})
    outcome = "reached the goal" if info.get("success") else "did not reach the goal"
    print(
        f"{args.world} seed {args.seed}, {args.robots} robots: {summary['steps']} steps, "
        f"the team {outcome}; team distance {info.get('team_distance_m', 0.0):.1f} m"
    )
    print(f"video: {summary['path']} ({summary['frames']} frames)")


if __name__ == "__main__":
    main()
