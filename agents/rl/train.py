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
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.rl.evaluation import (
    build_env,
    build_subgoal_env,
    evaluate,
    evaluate_subgoal,
    summarize,
)
from agents.rl.monitor import _monitor_callback, plot_curves
from agents.rl.settings import TrainArgs
from mrlsp_env.io import atomic_write_json

__all__ = ["TrainArgs", "build_env", "evaluate", "main", "train"]


def _view_config(args: TrainArgs) -> Any:
    from agents.rl.observations import ObservationConfig

    if args.level == "subgoal":
        from agents.rl.subgoal import SubgoalConfig

        return SubgoalConfig(top_k=args.top_k, panorama=args.panorama)
    return ObservationConfig(
        crop_cells=args.crop_cells, panorama=args.panorama, progress=args.progress_rule
    )


def make_vec_env(args: TrainArgs) -> Any:
    """The training ``MultiRobotVecEnv`` of ``args``."""
    from agents.rl.vec_env import MultiRobotVecEnv

    subgoal = args.level == "subgoal"
    extra = {"config": _view_config(args)} if subgoal else {}
    fns = [
        functools.partial(
            build_subgoal_env if subgoal else build_env,
            args.world,
            int(n),
            args.small,
            **extra,
            camera=args.panorama,
            world_seeds=args.train_seeds,
            max_cycles=args.max_cycles,
            shaping_coef=args.shaping_coef,
        )
        for n in args.robots
        for _ in range(args.copies)
    ]
    return MultiRobotVecEnv(fns, _view_config(args), workers=args.workers)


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
    from agents.rl.policy import PolicySettings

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
        if args.level == "subgoal":
            from agents.rl.subgoal import _policy_kwargs as policy_kwargs
        else:
            policy_kwargs = settings.policy_kwargs
        model = algo_cls(
            "MultiInputPolicy",
            venv,
            policy_kwargs=policy_kwargs(),
            seed=args.seed,
            device="cpu",
            verbose=0,
            **hyper,
        )
    model.set_logger(configure(str(out), formats))
    imitation = _imitate(args, vec, model) if args.bc_steps and not args.resume else None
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
            "imitation": imitation,
            **args.notes,
        }

    def save(extra: dict[str, Any] | None = None) -> None:
        model.save(model_path)
        ret = venv.ret_rms
        atomic_write_json(
            out / "vecnormalize.json",
            {"mean": float(ret.mean), "var": float(ret.var), "count": float(ret.count)},
        )
        _save(
            args,
            out / "policy.pt",
            model.policy,
            view_config,
            num_actions,
            {**metadata(model.num_timesteps), **(extra or {})},
        )

    selection = _Selection(args, out, view_config, model)

    def checkpoint() -> None:
        save()
        selection.play()

    callback = _monitor_callback(args, vec, checkpoint)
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
    selection.play()  # the last policy is a candidate too
    selection.restore_best()
    plot_curves(
        out / "progress.csv",
        out / "curves.png",
        f"{args.algo}, level {args.level}, on {args.world} "
        f"({model.num_timesteps:,} steps, {train_minutes:.0f} min)",
    )
    summary: dict[str, Any] = {
        "args": args.to_json(),
        "timesteps": int(model.num_timesteps),
        "train_wall_minutes": train_minutes,
        "stopped_early": bool(callback.stopped_early),
        "selected_timesteps": selection.best_timesteps,
    }
    if args.validation_seeds:
        eval_started = time.perf_counter()
        records = _evaluator(args)(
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
    save(
        {
            "wall_minutes": train_minutes,
            "validation": summary.get("eval"),
            "selection": selection.summary(),
        }
    )
    atomic_write_json(out / "args.json", summary)
    if args.export is not None:
        Path(args.export).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(out / "policy.pt", Path(args.export).with_suffix(".tmp"))
        Path(args.export).with_suffix(".tmp").replace(args.export)
        shutil.copyfile(out / "curves.png", Path(args.export).with_suffix(".curves.png"))
    return summary


def _imitate(args: TrainArgs, vec: Any, model: Any) -> dict[str, Any]:
    """The behaviour-cloning warm start (:mod:`agents.rl.imitation`); its record."""
    from agents.rl.imitation import clone, collect

    started = time.perf_counter()
    data = collect(vec, args.bc_steps, int(vec.action_space.n), seed=args.seed)
    collected = time.perf_counter()
    history = clone(model.policy, data, epochs=args.bc_epochs, seed=args.seed)
    for row in history:
        model.logger.record("bc/loss", row["loss"])
        model.logger.record("bc/accuracy", row["accuracy"])
    return {
        "samples": len(data["actions"]),
        "epochs": history,
        "collect_minutes": (collected - started) / 60,
        "train_minutes": (time.perf_counter() - collected) / 60,
    }


def _evaluator(args: TrainArgs) -> Any:
    """The greedy evaluation of the run's level."""
    return evaluate_subgoal if args.level == "subgoal" else evaluate


def _save(
    args: TrainArgs,
    path: Path,
    policy: Any,
    view_config: Any,
    num_actions: int,
    metadata: dict[str, Any],
) -> None:
    """Write a policy file of the run's level."""
    from agents.rl.policy import PolicySettings, save_policy

    masked = args.algo == "maskable_ppo"
    if args.level == "subgoal":
        from agents.rl.subgoal import save_subgoal_policy

        save_subgoal_policy(path, policy, view_config, args.world, metadata, masked)
    else:
        settings = PolicySettings(masked=masked)
        save_policy(path, policy, view_config, settings, num_actions, args.world, metadata)


class _Selection:
    """Checkpoint choice on validation maps (``--select-seeds``).

    Greedy episodes of every team size at each checkpoint; the best by success rate, then
    by mean cost counting failures, is kept in ``best.pt`` and becomes the run's final
    policy. The history is in ``selection.json`` (a resumed run keeps it) and in the log
    as ``eval/*``.
    """

    def __init__(self, args: TrainArgs, out: Path, view_config: Any, model: Any) -> None:
        self.args, self.out, self.view_config, self.model = args, out, view_config, model
        self.path = out / "selection.json"
        self.history: list[dict[str, Any]] = []
        if args.resume and self.path.exists():
            self.history = json.loads(self.path.read_text(encoding="utf-8"))["history"]
        self.best_state: dict[str, Any] | None = None

    @property
    def best(self) -> dict[str, Any] | None:
        chosen = [h for h in self.history if h.get("best")]
        return chosen[-1] if chosen else None

    @property
    def best_timesteps(self) -> int | None:
        return None if self.best is None else int(self.best["timesteps"])

    def play(self) -> None:
        """Play the current policy on the selection maps; keep it if it is the best."""
        args = self.args
        if not args.selection_seeds:
            return
        steps = int(self.model.num_timesteps)
        if self.history and self.history[-1]["timesteps"] == steps:
            return  # already played (the last checkpoint fell on the end)
        records = _evaluator(args)(
            self.model.policy,
            self.view_config,
            args.world,
            args.selection_seeds,
            args.robots,
            args.select_max_cycles,
            args.small,
        )
        entry: dict[str, Any] = {
            "timesteps": steps,
            "success_rate": float(np.mean([r["success"] for r in records])),
            "mean_elapsed_m": float(np.mean([r["elapsed_m"] for r in records])),
            "by_robots": summarize(records),
        }
        best = self.best
        if best is None or (entry["success_rate"], -entry["mean_elapsed_m"]) > (
            best["success_rate"],
            -best["mean_elapsed_m"],
        ):
            import copy

            entry["best"] = True
            self.best_state = copy.deepcopy(self.model.policy.state_dict())
            _save(
                args,
                self.out / "best.pt",
                self.model.policy,
                self.view_config,
                int(self.model.action_space.n),
                {"timesteps": steps, "selection": entry},
            )
        self.history.append(entry)
        self.model.logger.record("eval/success_rate", entry["success_rate"])
        self.model.logger.record("eval/mean_elapsed_m", entry["mean_elapsed_m"])
        atomic_write_json(
            self.path,
            {
                "seeds": args.select_seeds,
                "max_cycles": args.select_max_cycles,
                "history": self.history,
            },
        )

    def summary(self) -> dict[str, Any] | None:
        """The choice, for the policy's metadata (``None`` without ``--select-seeds``)."""
        best = self.best
        if best is None:
            return None
        return {
            "seeds": self.args.select_seeds,
            "max_cycles": self.args.select_max_cycles,
            "chosen_timesteps": int(best["timesteps"]),
            "chosen_success_rate": best["success_rate"],
            "chosen_mean_elapsed_m": best["mean_elapsed_m"],
            "history": [
                {k: h[k] for k in ("timesteps", "success_rate", "mean_elapsed_m")}
                for h in self.history
            ],
        }

    def restore_best(self) -> None:
        """Load the chosen weights into the model's policy (from ``best.pt`` after a resume)."""
        if self.best is None:
            return
        state = self.best_state
        if state is None:
            from agents.rl.policy import load_policy
            from agents.rl.subgoal import load_subgoal_policy

            load = load_subgoal_policy if self.args.level == "subgoal" else load_policy
            state = load(self.out / "best.pt").policy.state_dict()
        # The file stores the shared features extractor once; strict=False lets its
        # aliases (the same modules) take the values through it.
        self.model.policy.load_state_dict(state, strict=False)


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
