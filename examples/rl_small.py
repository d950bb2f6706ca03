"""Train MaskablePPO for a few thousand steps on a small world, then compare it with a
random policy on validation maps.

Run::

    python examples/rl_small.py --world maze --timesteps 20000 --out runs/rl_small

It uses the same command-line trainer as the shipped policies (``agents.rl.train``) on
the small test-size worlds (one env copy each of 1, 2 and 3 robots, parameter sharing),
then plays the trained policy and a uniformly random legal-move policy on validation
seeds 1500-1509 and prints success rate and mean cost per team size. A few thousand
steps take a minute or two on two cores; the learning curves are in ``OUT/curves.png``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from agents.rl.policy import load_policy
from agents.rl.train import TrainArgs, build_env, evaluate, summarize, train


def random_baseline(world: str, seeds: list[int], robots: list[int], max_cycles: int) -> list:
    """Uniformly random legal moves, seeded: the floor a trained policy must beat."""
    rng = np.random.default_rng(0)
    records = []
    for n in robots:
        env = build_env(world, n, small=True, camera=False, max_cycles=max_cycles)
        step_m = env.cfg.step_cells * env.world_config.resolution_m
        for seed in seeds:
            obs, _ = env.reset(seed=seed)
            infos = {}
            while env.agents:
                actions = {
                    a: int(rng.choice(np.flatnonzero(o["action_mask"]))) for a, o in obs.items()
                }
                obs, _, _, _, infos = env.step(actions)
            last = infos["robot_0"]
            records.append(
                {
                    "robots": n,
                    "seed": seed,
                    "success": last["success"],
                    "cost_m": last["cost_m"] if last["success"] else None,
                    "elapsed_m": last["cost_m"] if last["success"] else last["steps"] * step_m,
                    "steps": last["steps"],
                }
            )
    return records


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--world", choices=["office", "maze"], default="maze")
    parser.add_argument("--timesteps", type=int, default=20_000)
    parser.add_argument("--max-cycles", type=int, default=150, help="episode step limit")
    parser.add_argument("--workers", type=int, default=0, help="env subprocesses")
    parser.add_argument("--episodes", type=int, default=10, help="validation maps")
    parser.add_argument("--out", type=Path, default=Path("runs/rl_small"))
    args = parser.parse_args()

    train_args = TrainArgs(
        world=args.world,
        small=True,
        total_timesteps=args.timesteps,
        n_steps=128,
        batch_size=128,
        workers=args.workers,
        panorama=False,
        crop_cells=32,
        max_cycles=args.max_cycles,
        eval_seeds="",
        out=args.out,
    )
    summary = train(train_args)
    print(f"trained {summary['timesteps']} steps in {summary['train_wall_minutes']:.1f} min")
    seeds = list(range(1500, 1500 + args.episodes))
    policy = load_policy(args.out / "policy.pt")
    trained = summarize(
        evaluate(
            policy.policy,
            policy.observation,
            args.world,
            seeds,
            [1, 2, 3],
            args.max_cycles,
            small=True,
        )
    )
    random = summarize(random_baseline(args.world, seeds, [1, 2, 3], args.max_cycles))
    print(f"{'robots':>6} {'policy':>8} {'success':>8} {'cost on successes [m]':>22}")
    for n in ("1", "2", "3"):
        for name, table in (("ppo", trained), ("random", random)):
            row = table[n]
            cost = "-" if row["mean_cost_m"] is None else f"{row['mean_cost_m']:.1f}"
            print(f"{n:>6} {name:>8} {row['success_rate']:>8.0%} {cost:>22}")
    print(f"learning curves: {args.out / 'curves.png'}")


if __name__ == "__main__":
    main()
