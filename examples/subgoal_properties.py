"""Show what the learned estimator says about each subgoal the robot sees.

Drives the optimistic planner for ``--steps`` steps on a training map, then evaluates
every current frontier with the shipped network of that world (or ``--weights``) from
the robot's panorama, and saves one figure: the panorama on top, the team's map below
with each subgoal marked and labelled with the network's ``P_S``, ``R_S`` and ``R_E``
(metres), and the frontier's true label (from the true map) for comparison.

Run::

    python examples/subgoal_properties.py --world office --seed 1500 --steps 40 \
        --out subgoals_office.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from agents import OptimisticAgent, TaskInfo  # noqa: E402
from agents.learning.estimator import SubgoalEstimator  # noqa: E402
from agents.learning.features import subgoal_inputs  # noqa: E402
from agents.learning.labels import subgoal_labels  # noqa: E402
from agents.navigation import team_view  # noqa: E402
from mrlsp_env import make, subgoals  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--world", choices=["office", "maze"], default="office")
    parser.add_argument("--seed", type=int, default=1500, help="a training-map seed")
    parser.add_argument("--steps", type=int, default=40, help="optimistic steps first")
    parser.add_argument("--weights", default=None, help="checkpoint (default: shipped)")
    parser.add_argument("--small", action="store_true", help="small world (fast)")
    parser.add_argument("--out", type=Path, default=Path("subgoal_properties.png"))
    args = parser.parse_args()

    env = make(args.world, small=args.small, num_robots=1, camera=True)
    observations, _ = env.reset(seed=args.seed)
    task = TaskInfo.from_env(env)
    planner = OptimisticAgent()
    planner.reset(task)
    for _ in range(args.steps):
        if not env.agents:
            break
        observations, *_ = env.step(planner.act(observations))
    if not env.agents:
        raise SystemExit("the episode ended before --steps; choose fewer steps")

    view = team_view(observations, task)
    frontiers = subgoals.extract_frontiers(view.known)
    dist = subgoals.subgoal_distances(view.known, view.cells, frontiers, view.goal_cell)
    keep = [
        k
        for k in range(len(frontiers))
        if np.isfinite(dist.frontier_to_goal[k]) and np.isfinite(dist.robot_to_frontier[0, k])
    ]
    frontiers = [frontiers[k] for k in keep]
    to_goal = np.asarray(dist.frontier_to_goal)[keep]
    estimator = SubgoalEstimator.load(args.weights or args.world)
    panorama = observations[task.agents[0]]["panorama"]
    points = np.array([f.point for f in frontiers], dtype=np.int64).reshape(-1, 2)
    images, positions = subgoal_inputs(panorama, view.positions[0], points, view.goal_cell)
    prob, success, exploration = estimator.estimate(images, positions)
    truth = subgoal_labels(
        env.world.occupancy, view.known, frontiers, view.cells[0], view.goal_cell, to_goal
    )
    res = task.resolution_m

    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(10, 9), gridspec_kw={"height_ratios": [1, 3]}, constrained_layout=True
    )
    top.imshow(panorama, aspect="auto")
    top.set_title("panorama (world bearings; column 0 looks along +x)")
    top.axis("off")
    shown = np.full((*view.known.shape, 3), 0.55)
    shown[view.known == 0] = 1.0
    shown[view.known == 1] = 0.1
    bottom.imshow(shown, interpolation="nearest")
    for k, f in enumerate(frontiers):
        cells = np.asarray(f.cells)
        colour = plt.cm.RdYlGn(prob[k])
        bottom.scatter(cells[:, 1], cells[:, 0], s=4, color=colour)
        label = (
            f"P={prob[k]:.2f} (true {int(truth.prob_feasible[k])})\n"
            f"R_S={success[k] * res:.0f} m  R_E={exploration[k] * res:.0f} m"
        )
        bottom.annotate(
            label,
            (f.point[1], f.point[0]),
            fontsize=7,
            color="black",
            bbox={"boxstyle": "round", "fc": colour, "alpha": 0.6},
        )
    row, col = view.cells[0]
    bottom.plot(col, row, "bo", markersize=8, label="robot", zorder=5)
    bottom.plot(view.goal_cell[1], view.goal_cell[0], "r*", markersize=14, label="goal", zorder=5)
    bottom.legend(loc="lower right")
    bottom.set_title(
        f"{args.world} seed {args.seed}, step {args.steps}: learned subgoal properties"
    )
    bottom.axis("off")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"{len(frontiers)} subgoals; saved {args.out}")
    for k, f in enumerate(frontiers):
        print(
            f"  subgoal at {f.point}: P_S {prob[k]:.2f} (true {int(truth.prob_feasible[k])}), "
            f"R_S {success[k] * res:.1f} m, R_E {exploration[k] * res:.1f} m"
        )


if __name__ == "__main__":
    main()
