r"""Train the RL baseline: PPO / ``MaskablePPO`` with parameter sharing over robots.

Run::

    python -m agents.rl.train --world maze --total-timesteps 300000 \
        --out runs/rl_maze --export agents/rl/weights/maze.pt

One policy drives every robot. The vectorised env (:class:`~agents.rl.vec_env.MultiRobotVecEnv`)
holds ``--copies`` env copies of each team size in ``--robots`` (by default one copy each
of 1, 2 and 3 robots: 6 slots), drawing worlds from the training seeds (1000-1499 by
default; the test maps 2000-2099 are refused). The reward is the env's (minus elapsed
time [m]) plus potential-based shaping (``--shaping-coef``: the change of the closest
robot's optimistic distance to the goal through the team map, which keeps the optimal
policy), normalised by a running return scale (``VecNormalize``, rewards only).
Episodes are cut at ``--max-cycles`` steps while training; SB3 bootstraps them through
``TimeLimit.truncated``.

Arguments are the fields of :class:`TrainArgs` (CleanRL style: one dataclass, every
field a ``--flag``). The run writes to ``--out``:

- ``progress.csv`` (SB3's CSV log; TensorBoard events too when ``tensorboard`` is
  installed): episode return, length, success rate and cost per rollout, losses;
- ``model.zip`` (the full SB3 model, saved every ``--checkpoint-every`` steps and at the
  end; ``--resume`` continues from it), ``policy.pt`` (weights only, what
  :class:`~agents.rl.agent.RLAgent` loads), ``curves.png``, ``eval.json`` (the final
  policy on ``--eval-seeds``, validation maps, each team size) and ``args.json``.

``--export PATH`` copies ``policy.pt`` there at the end (how the shipped policies are made;
see ``agents/rl/weights/README.md``). ``--max-minutes`` stops training early, cleanly,
with everything saved. Same arguments and seed give the same policy.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import shutil
import sys
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.learning._progress import progress_bar
from mrlsp_env.io import atomic_write_bytes, atomic_write_json
from mrlsp_env.seeds import parse_seeds, refuse_test_seeds

__all__ = ["TrainArgs", "build_env", "evaluate", "main", "train"]

WORLDS = ("office", "maze")


@dataclass(frozen=True)
class TrainArgs:
    """Settings of one training run (each field is a ``--flag`` of the command)."""

    world: str = "maze"
    """World kind: office or maze."""
    algo: str = "maskable_ppo"
    """maskable_ppo (sb3-contrib, illegal moves masked) or ppo (plain SB3 PPO)."""
    total_timesteps: int = 200_000
    """Environment steps to train for, counted per robot slot."""
    robots: tuple[int, ...] = (1, 2, 3)
    """Team sizes of the env copies (one policy for all)."""
    copies: int = 1
    """Env copies of each team size."""
    workers: int = 2
    """Subprocesses that step the env copies (0: in this process)."""
    seeds: str = "1000-1499"
    """Training world seeds (test maps 2000-2099 are refused)."""
    eval_seeds: str = "1500-1509"
    """Validation world seeds for the final evaluation ('' to skip)."""
    max_cycles: int = 400
    """Step limit of training episodes."""
    eval_max_cycles: int = 1000
    """Step limit of evaluation episodes."""
    shaping_coef: float = 1.0
    """Weight of the potential-based shaping reward (0: the env's reward only)."""
    panorama: bool = True
    """Give the policy the shrunk panorama (renders the camera)."""
    small: bool = False
    """Train on the small test-size worlds (for tests and examples)."""
    crop_cells: int = 96
    """Side of the egocentric map crop [cells]."""
    learning_rate: float = 3e-4
    """Adam learning rate."""
    n_steps: int = 256
    """Steps per slot in each rollout."""
    batch_size: int = 256
    """Minibatch size."""
    n_epochs: int = 4
    """Optimisation epochs per rollout."""
    gamma: float = 0.99
    """Discount factor."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO clip range."""
    ent_coef: float = 0.01
    """Entropy bonus."""
    vf_coef: float = 0.5
    """Value loss weight."""
    seed: int = 0
    """Seed of the policy, the env copies and the world draws."""
    torch_threads: int = 1
    """Threads torch may use."""
    out: Path = Path("runs/rl")
    """Output folder."""
    export: Path | None = None
    """Copy the final policy.pt here (e.g. agents/rl/weights/maze.pt)."""
    checkpoint_every: int = 50_000
    """Save model.zip and policy.pt every this many steps."""
    max_minutes: float = 0.0
    """Stop training after this many minutes of wall time (0: no limit)."""
    resume: bool = False
    """Continue from OUT/model.zip."""
    progress: bool = True
    """Show a progress bar (on terminals)."""
    notes: dict[str, Any] = field(default_factory=dict)
    """Free-form metadata stored with the policy (not a flag)."""

    def __post_init__(self) -> None:
        """Check the fields that can be wrong in ways SB3 would report badly."""
        if self.world not in WORLDS:
            raise ValueError(f"world must be one of {list(WORLDS)}, got {self.world!r}")
        if self.algo not in ("maskable_ppo", "ppo"):
            raise ValueError(f"algo must be 'maskable_ppo' or 'ppo', got {self.algo!r}")
        if not self.robots or any(not 1 <= int(n) <= 8 for n in self.robots):
            raise ValueError(f"robots must be team sizes from 1 to 8, got {list(self.robots)}")
        for name in (
            "total_timesteps",
            "copies",
            "max_cycles",
            "eval_max_cycles",
            "n_steps",
            "batch_size",
            "n_epochs",
            "torch_threads",
            "checkpoint_every",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        if self.workers < 0:
            raise ValueError(f"workers must be >= 0, got {self.workers}")
        for name in ("seeds", "eval_seeds"):
            text = getattr(self, name)
            if name == "eval_seeds" and not text:
                continue
            refuse_test_seeds(parse_seeds(text), name, "train and validate on other seeds")

    @property
    def train_seeds(self) -> tuple[int, ...]:
        """The training world seeds."""
        return tuple(parse_seeds(self.seeds))

    @property
    def validation_seeds(self) -> tuple[int, ...]:
        """The evaluation world seeds."""
        return tuple(parse_seeds(self.eval_seeds)) if self.eval_seeds else ()

    def to_json(self) -> dict[str, Any]:
        """The settings as JSON-ready values."""
        data = dataclasses.asdict(self)
        return {k: (str(v) if isinstance(v, Path) else v) for k, v in data.items()}


def build_env(world: str, num_robots: int, small: bool, **kwargs: Any) -> Any:
    """One ``ParallelEnv`` of the training setup (a picklable factory via ``partial``)."""
    from mrlsp_env import make

    return make(world, small=small, num_robots=num_robots, camera_threads=1, **kwargs)


def _view_config(args: TrainArgs) -> Any:
    from agents.rl.observations import ObservationConfig

    return ObservationConfig(crop_cells=args.crop_cells, panorama=args.panorama)


def make_vec_env(args: TrainArgs) -> Any:
    """The training ``MultiRobotVecEnv`` of ``args``."""
    from agents.rl.vec_env import MultiRobotVecEnv

    fns = [
        functools.partial(
            build_env,
            args.world,
            int(n),
            args.small,
            camera=args.panorama,
            world_seeds=args.train_seeds,
            max_cycles=args.max_cycles,
            shaping_coef=args.shaping_coef,
        )
        for n in args.robots
        for _ in range(args.copies)
    ]
    return MultiRobotVecEnv(fns, _view_config(args), workers=args.workers)


def evaluate(
    policy: Any,
    view_config: Any,
    world: str,
    seeds: Sequence[int],
    robots: Sequence[int],
    max_cycles: int,
    small: bool = False,
) -> list[dict[str, Any]]:
    """Play one greedy episode per (team size, seed); return one record each.

    Records hold ``robots``, ``seed``, ``success``, ``cost_m`` (``None`` unless success),
    ``elapsed_m`` (cost counting a failure at the step it ended) and ``steps``.
    """
    from agents.rl.observations import RobotView
    from agents.rl.policy import masked_greedy

    records = []
    for n in robots:
        env = build_env(world, int(n), small, camera=view_config.panorama, max_cycles=max_cycles)
        view = RobotView.from_env(env, view_config)
        step_m = env.cfg.step_cells * float(env.world_config.resolution_m)
        for seed in seeds:
            obs, _ = env.reset(seed=int(seed))
            agents = list(env.possible_agents)
            infos: dict[str, Any] = {}
            while env.agents:
                processed = view.process(obs)
                batch = {
                    k: np.stack([processed[a][k] for a in agents]) for k in processed[agents[0]]
                }
                masks = np.stack([obs[a]["action_mask"].astype(bool) for a in agents])
                actions = masked_greedy(policy, batch, masks)
                obs, _, _, _, infos = env.step(
                    {a: int(x) for a, x in zip(agents, actions, strict=True)}
                )
            last = infos[agents[0]]
            cost = last["cost_m"] if last["success"] else None  # inf until known
            records.append(
                {
                    "robots": int(n),
                    "seed": int(seed),
                    "success": bool(last["success"]),
                    "cost_m": cost,
                    "elapsed_m": float(cost) if cost is not None else last["steps"] * step_m,
                    "steps": int(last["steps"]),
                }
            )
        env.close()
    return records


def summarize(records: Sequence[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Success rate and mean costs per team size of :func:`evaluate` records."""
    out = {}
    for n in sorted({r["robots"] for r in records}):
        rows = [r for r in records if r["robots"] == n]
        costs = [r["cost_m"] for r in rows if r["success"]]
        out[str(n)] = {
            "episodes": len(rows),
            "success_rate": len(costs) / len(rows),
            "mean_cost_m": float(np.mean(costs)) if costs else None,
            "mean_elapsed_m": float(np.mean([r["elapsed_m"] for r in rows])),
        }
    return out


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
    fig, axes = plt.subplots(1, len(panels), figsize=(14, 3.6))
    for ax, (name, label) in zip(axes, panels, strict=True):
        xs, ys = column(name)
        ax.plot(xs, ys, color="tab:blue")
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


WORLDS_FILE = "worlds.json"


def check_run_worlds(out: Path, world: str, resume: bool) -> None:
    """Record a new run's world and generator version, or check a resumed run's.

    Raises:
        ValueError: ``resume`` and the run in ``out`` was trained on another world or on
            worlds of another generator version (runs without the record count as
            version 1); nothing is loaded.
    """
    from mrlsp_env.io import atomic_write_json
    from mrlsp_env.maps import generator_version, version_mismatch

    path = out / WORLDS_FILE
    if not resume:
        atomic_write_json(path, {"world": world, "world_version": generator_version(world)})
        return
    stored = json.loads(path.read_text(encoding="utf-8")) if path.exists() else {}
    if stored.get("world", world) != world:
        raise ValueError(
            f"--resume: {out} was trained on {stored['world']} worlds, but this run would"
            f" train on {world} worlds; start a new run in another --out"
        )
    why = version_mismatch(world, stored.get("world_version"))
    if why:
        raise ValueError(f"--resume: {out} was {why}, so start a new run in another --out")


def train(args: TrainArgs) -> dict[str, Any]:
    """Run the training of ``args``; return the summary written to ``args.json``."""
    try:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.logger import configure
        from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    except ImportError as err:
        raise RuntimeError(
            f"RL training needs Stable-Baselines3 ({err}), a dependency of mrlsp-env; "
            "reinstall it with pip install -e ."
        ) from err
    from agents.rl.policy import PolicySettings, save_policy

    torch.set_num_threads(args.torch_threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    check_run_worlds(out, args.world, args.resume)
    settings = PolicySettings(masked=args.algo == "maskable_ppo")
    if settings.masked:
        from sb3_contrib import MaskablePPO as algo_cls
    else:
        algo_cls = PPO
    vec = make_vec_env(args)
    venv = VecNormalize(VecMonitor(vec), norm_obs=False, norm_reward=True, gamma=args.gamma)
    formats = ["csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        pass
    model_path = out / "model.zip"
    hyper = {
        "learning_rate": args.learning_rate,
        "n_steps": args.n_steps,
        "batch_size": args.batch_size,
        "n_epochs": args.n_epochs,
        "gamma": args.gamma,
        "gae_lambda": args.gae_lambda,
        "clip_range": args.clip_range,
        "ent_coef": args.ent_coef,
        "vf_coef": args.vf_coef,
    }
    if args.resume:
        if not model_path.exists():
            raise FileNotFoundError(f"--resume: {model_path} does not exist")
        model = algo_cls.load(model_path, env=venv, device="cpu")
        stats = out / "vecnormalize.json"
        if stats.exists():
            data = json.loads(stats.read_text())
            venv.ret_rms.mean, venv.ret_rms.var = np.float64(data["mean"]), np.float64(data["var"])
            venv.ret_rms.count = float(data["count"])
    else:
        model = algo_cls(
            "MultiInputPolicy",
            venv,
            policy_kwargs=settings.policy_kwargs(),
            seed=args.seed,
            device="cpu",
            verbose=0,
            **hyper,
        )
    model.set_logger(configure(str(out), formats))
    view_config = _view_config(args)
    num_actions = int(vec.action_space.n)
    started = time.perf_counter()

    def metadata(steps: int) -> dict[str, Any]:
        return {
            "algo": args.algo,
            "world": args.world,
            "timesteps": int(steps),
            "train_seeds": args.seeds,
            "robots": list(args.robots),
            "hyperparameters": hyper,
            "shaping_coef": args.shaping_coef,
            "max_cycles": args.max_cycles,
            "seed": args.seed,
            "wall_minutes": (time.perf_counter() - started) / 60,
            "command": "python -m agents.rl.train " + " ".join(sys.argv[1:]),
            **args.notes,
        }

    def save(extra: dict[str, Any] | None = None) -> None:
        model.save(model_path)
        ret = venv.ret_rms
        atomic_write_json(
            out / "vecnormalize.json",
            {"mean": float(ret.mean), "var": float(ret.var), "count": float(ret.count)},
        )
        save_policy(
            out / "policy.pt",
            model.policy,
            view_config,
            settings,
            num_actions,
            args.world,
            {**metadata(model.num_timesteps), **(extra or {})},
        )

    callback = _monitor_callback(args, vec, save)
    try:
        model.learn(
            total_timesteps=args.total_timesteps,
            callback=callback,
            reset_num_timesteps=not args.resume,
        )
    finally:
        venv.close()
    train_minutes = (time.perf_counter() - started) / 60
    save()
    plot_curves(
        out / "progress.csv",
        out / "curves.png",
        f"{args.algo} on {args.world} ({model.num_timesteps:,} steps, {train_minutes:.0f} min)",
    )
    summary: dict[str, Any] = {
        "args": args.to_json(),
        "timesteps": int(model.num_timesteps),
        "train_wall_minutes": train_minutes,
        "stopped_early": bool(callback.stopped_early),
    }
    if args.validation_seeds:
        eval_started = time.perf_counter()
        records = evaluate(
            model.policy,
            view_config,
            args.world,
            args.validation_seeds,
            args.robots,
            args.eval_max_cycles,
            args.small,
        )
        summary["eval"] = {
            "seeds": args.eval_seeds,
            "max_cycles": args.eval_max_cycles,
            "by_robots": summarize(records),
            "wall_minutes": (time.perf_counter() - eval_started) / 60,
        }
        atomic_write_json(out / "eval.json", {"summary": summary["eval"], "episodes": records})
    save({"wall_minutes": train_minutes, "validation": summary.get("eval")})
    atomic_write_json(out / "args.json", summary)
    if args.export is not None:
        Path(args.export).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out / "policy.pt", Path(args.export).with_suffix(".tmp"))
        Path(args.export).with_suffix(".tmp").replace(args.export)
        shutil.copyfile(out / "curves.png", Path(args.export).with_suffix(".curves.png"))
    return summary


# ---- command line ----------------------------------------------------------------------


def _field_docs() -> dict[str, str]:
    import ast
    import inspect

    tree = ast.parse(inspect.getsource(TrainArgs))
    body = tree.body[0].body  # type: ignore[attr-defined]
    docs = {}
    for node, after in zip(body, body[1:], strict=False):
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and isinstance(after, ast.Expr)
            and isinstance(after.value, ast.Constant)
        ):
            docs[node.target.id] = " ".join(str(after.value.value).split())
    return docs


def build_parser() -> argparse.ArgumentParser:
    """An ``argparse`` parser with one flag per :class:`TrainArgs` field."""
    parser = argparse.ArgumentParser(
        prog="python -m agents.rl.train", description=__doc__.split("\n")[0], allow_abbrev=False
    )
    docs = _field_docs()
    for f in dataclasses.fields(TrainArgs):
        if f.name == "notes":
            continue
        flag = "--" + f.name.replace("_", "-")
        default = f.default
        if f.type in ("bool",) or isinstance(default, bool):
            parser.add_argument(
                flag, action=argparse.BooleanOptionalAction, default=default, help=docs.get(f.name)
            )
        elif f.name == "robots":
            parser.add_argument(
                flag, nargs="+", type=int, default=list(default), help=docs.get(f.name)
            )
        elif f.name in ("out", "export"):
            parser.add_argument(flag, type=Path, default=default, help=docs.get(f.name))
        else:
            parser.add_argument(flag, type=type(default), default=default, help=docs.get(f.name))
    return parser


def parse_args(argv: Sequence[str] | None = None) -> TrainArgs:
    """Parse the command line into :class:`TrainArgs` (usage error if bad)."""
    parser = build_parser()
    values = vars(parser.parse_args(argv))
    values["robots"] = tuple(values["robots"])
    try:
        return TrainArgs(**values)
    except ValueError as err:
        parser.error(str(err))
        raise  # unreachable


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point."""
    args = parse_args(argv)
    try:
        summary = train(args)
    except (RuntimeError, FileNotFoundError) as err:
        build_parser().exit(2, f"agents.rl.train: error: {err}\n")
    sys.stdout.write(json.dumps({k: summary[k] for k in summary if k != "args"}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
