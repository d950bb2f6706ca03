"""A multi-robot MR-LSP episode as a video, each robot's assigned subgoal drawn.

Run::

    python examples/mrlsp_video.py --world office --robots 2 --seed 1500 --out mrlsp.mp4

Each frame is the env's ``rgb_array`` render (true map, team map, trails, panoramas) with
the cells of the subgoal MR-LSP assigned to each robot outlined in that robot's colour
and a line from the robot to the subgoal. ``--planner lsa_lsp`` shows the LSA-LSP
baseline instead. Uses the shipped weights of the world; ``--small`` plays a small world.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from agents import TaskInfo, make_agent
from mrlsp_env import make, subgoals
from mrlsp_env.envs.rendering import frame_layout, robot_rgb
from mrlsp_env.video import save_video


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--world", choices=["office", "maze"], default="office")
    parser.add_argument("--planner", choices=["mrlsp", "lsa_lsp"], default="mrlsp")
    parser.add_argument("--robots", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1500, help="a non-test map seed")
    parser.add_argument("--samples", type=int, default=15000, help="MR-LSP samples per step")
    parser.add_argument("--small", action="store_true", help="small world (fast)")
    parser.add_argument("--max-steps", type=int, default=2500)
    parser.add_argument("--fps", type=float, default=10)
    parser.add_argument("--out", type=Path, default=Path("mrlsp.mp4"))
    args = parser.parse_args()

    env = make(
        args.world, small=args.small, num_robots=args.robots, camera=True, render_mode="rgb_array"
    )
    options = {"samples": args.samples} if args.planner == "mrlsp" else {}
    agent = make_agent(args.planner, weights=args.world, **options)
    observations, _ = env.reset(seed=args.seed)
    task = TaskInfo.from_env(env)
    agent.reset(task, seed=args.seed)
    tracker = subgoals.FrontierTracker()

    def frames():
        nonlocal observations
        steps = 0
        yield env.render()
        while env.agents and steps < args.max_steps:
            actions = agent.act(observations)
            frame = env.render().copy()
            known = observations[task.agents[0]]["map"]
            cells_by_id = {int(f.id): f.cells for f in tracker.update(known)}
            layout = frame_layout(
                known.shape,
                task.num_robots,
                observations[task.agents[0]]["panorama"].shape[:2],
            )
            for i, name in enumerate(task.agents):
                target = agent.last_assignment.get(name)
                if target is None or target not in cells_by_id:
                    continue
                colour = tuple(int(c) for c in robot_rgb(i))
                for row, col in cells_by_id[target]:
                    x, y = layout.pixel(row, col)
                    cv2.circle(frame, (int(x), int(y)), 2, colour, -1)
                x, y = observations[name]["pose"][:2] / task.resolution_m
                centre = np.asarray(cells_by_id[target]).mean(axis=0)
                start = tuple(int(v) for v in layout.pixel(y, x))
                end = tuple(int(v) for v in layout.pixel(centre[0], centre[1]))
                cv2.line(frame, start, end, colour, 1, cv2.LINE_AA)
            yield frame
            observations, _, _, _, infos = env.step(actions)
            steps += 1
        yield env.render()
        last = infos[task.agents[0]]
        print(f"success {last['success']}, cost {last['cost_m']} m, {steps} steps")

    path = save_video(frames(), args.out, fps=args.fps)
    print(f"saved {path}")


if __name__ == "__main__":
    main()
