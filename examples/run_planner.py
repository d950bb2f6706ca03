"""Run a planner on one world, save the episode as a video, and print its cost.

Run::

    python examples/run_planner.py --planner optimistic --world office --robots 2 \
        --out optimistic_office.mp4

The world is small by default (a few seconds); ``--full`` plays the full-size reference
world. Planners come from the registry (``agents.PLANNERS``); the true world goes only
to planners that declare ``uses_true_world`` (the known-map oracle).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from agents import PLANNERS, TaskInfo, make_agent
from mrlsp_env import make
from mrlsp_env.video import record_episode


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--planner", choices=sorted(PLANNERS), default="optimistic")
    parser.add_argument("--world", choices=["office", "maze"], default="office")
    parser.add_argument("--robots", type=int, default=2, help="team size (1 to 8)")
    parser.add_argument("--seed", type=int, default=1000, help="a training-map seed")
    parser.add_argument("--full", action="store_true", help="full-size world")
    parser.add_argument("--camera", action="store_true", help="render the panoramas too")
    parser.add_argument("--fps", type=float, default=10)
    parser.add_argument("--out", type=Path, default=Path("planner.mp4"))
    args = parser.parse_args()

    env = make(
        args.world,
        small=not args.full,  # the small maze's goal radius is 1 step (mrlsp_env.worlds)
        render_mode="rgb_array",
        num_robots=args.robots,
        camera=args.camera,
        camera_height_px=32,
        camera_width_px=128,
    )
    agent = make_agent(args.planner)
    task = TaskInfo.from_env(env)

    def policy(observations, env):
        if env.sim_state.steps == 0:  # a new episode: reset the planner on it
            world = env.world if agent.uses_true_world else None
            agent.reset(task, world=world, seed=args.seed)
        return agent.act(observations)

    summary = record_episode(env, args.out, policy=policy, seed=args.seed, fps=args.fps)
    env.close()
    info = next(iter(summary["infos"].values()), {})
    outcome = f"cost {info['cost_m']:.1f} m" if info.get("success") else "failed (no cost)"
    print(
        f"{args.planner} on {args.world} seed {args.seed}, {args.robots} robots: {outcome}, "
        f"{summary['steps']} steps, team distance {info.get('team_distance_m', 0.0):.1f} m"
    )
    print(f"video: {summary['path']} ({summary['frames']} frames)")


if __name__ == "__main__":
    main()
