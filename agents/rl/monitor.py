"""What an RL training run (:mod:`agents.rl.train`) reports while and after it trains.

:func:`_monitor_callback` is the SB3 callback of the run (progress bar, episode
statistics, checkpoints, the wall-time limit); :func:`plot_curves` draws the learning
curves of its ``progress.csv``.
"""

from __future__ import annotations

import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from agents.rl.settings import TrainArgs
from mrlsp_env.io import atomic_write_bytes
from mrlsp_env.progress import progress_bar

__all__ = ["plot_curves"]


def _monitor_callback(args: TrainArgs, vec: Any, model_save: Any) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    # The first slot of each copy counts the copy's episode.
    firsts = [int(x) for x in np.cumsum([0, *vec.copy_slots])[:-1]]
    step_m = None

    class TrainMonitor(BaseCallback):
        """Progress bar, episode statistics, checkpoints and the wall-time limit."""

        def _on_training_start(self) -> None:
            self.started = time.perf_counter()
            self.bar = progress_bar(
                args.total_timesteps,
                f"PPO {args.world}",
                "step",
                args.progress,
                initial=self.model.num_timesteps,
            )
            self.episodes: deque[tuple[bool, float, int]] = deque(maxlen=100)
            self.next_checkpoint = self.model.num_timesteps + args.checkpoint_every
            self.stopped_early = False

        def _on_step(self) -> bool:
            nonlocal step_m
            dones, infos = self.locals["dones"], self.locals["infos"]
            for slot in firsts:
                if dones[slot]:
                    info = infos[slot]
                    if step_m is None:
                        step_m = float(vec.get_attr("cfg", [slot])[0].step_cells) * float(
                            vec.get_attr("world_config", [slot])[0].resolution_m
                        )
                    cost = info.get("cost_m") if info.get("success") else None
                    elapsed = float(cost) if cost is not None else info["steps"] * step_m
                    self.episodes.append((bool(info.get("success")), elapsed, int(info["steps"])))
            self.bar.update(self.training_env.num_envs)
            if self.model.num_timesteps >= self.next_checkpoint:
                model_save()
                self.next_checkpoint += args.checkpoint_every
            minutes = (time.perf_counter() - self.started) / 60
            if args.max_minutes and minutes >= args.max_minutes:
                self.stopped_early = True
                return False
            return True

        def _on_rollout_end(self) -> None:
            if self.episodes:
                success = [s for s, _, _ in self.episodes]
                self.logger.record("rollout/success_rate", float(np.mean(success)))
                self.logger.record(
                    "rollout/ep_cost_m", float(np.mean([c for _, c, _ in self.episodes]))
                )
                self.logger.record("rollout/team_episodes", len(self.episodes))
            self.logger.record("time/wall_minutes", (time.perf_counter() - self.started) / 60)

        def _on_training_end(self) -> None:
            self.bar.close()

    return TrainMonitor()


def plot_curves(progress_csv: Path, path: Path, title: str) -> Path:
    """Learning curves (return, success rate, cost per episode) as a PNG."""
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(progress_csv, encoding="utf-8") as f:
        rows = list(csv.DictReader(f))

    def column(name: str) -> tuple[list[float], list[float]]:
        xs, ys = [], []
        for row in rows:
            if row.get(name) not in (None, "") and row.get("time/total_timesteps"):
                xs.append(float(row["time/total_timesteps"]))
                ys.append(float(row[name]))
        return xs, ys

    panels = [
        ("rollout/ep_rew_mean", "episode return (shaped)"),
        ("rollout/success_rate", "success rate (last 100 team episodes)"),
        ("rollout/ep_cost_m", "cost per episode [m] (failures at the limit)"),
    ]
    if column("eval/success_rate")[0]:
        panels.append(("eval/success_rate", "greedy success, selection maps"))
    fig, axes = plt.subplots(1, len(panels), figsize=(3.5 * len(panels) + 3.5, 3.6))
    for ax, (name, label) in zip(axes, panels, strict=True):
        xs, ys = column(name)
        ax.plot(xs, ys, color="tab:blue", marker="o" if name.startswith("eval/") else None)
        ax.set_xlabel("environment steps (robot slots)")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    plt.close(fig)
    return atomic_write_bytes(path, buffer.getvalue())
