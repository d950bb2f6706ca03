"""The settings of an RL training run (:mod:`agents.rl.train`).

:class:`TrainArgs` is one dataclass whose fields are the command's ``--flags``
(``python -m agents.rl.train --help``); import it from :mod:`agents.rl.train`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mrlsp_env.checks import check_int
from mrlsp_env.seeds import parse_seeds, refuse_test_seeds

__all__ = ["WORLDS", "TrainArgs"]

WORLDS = ("office", "maze")


@dataclass(frozen=True)
class TrainArgs:
    """Settings of one training run (each field is a ``--flag`` of the command)."""

    world: str = "maze"
    """World kind: office or maze."""
    level: str = "move"
    """What the policy chooses: move (a motion primitive per robot: the rl planner) or
    subgoal (a frontier per robot, driven by the navigation layer: rl_subgoal)."""
    top_k: int = 8
    """Candidate frontiers a subgoal policy chooses among (level subgoal)."""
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
    bc_steps: int = 0
    """Robot-steps of behaviour cloning of the navigation layer's move before PPO (level
    move, maskable_ppo, progress_rule navigator; 0: none; agents/rl/imitation.py)."""
    bc_epochs: int = 3
    """Epochs of the behaviour cloning."""
    select_seeds: str = ""
    """Validation world seeds on which every checkpoint is played greedily (each team
    size) to choose the policy kept as best.pt and exported ('' : keep the last)."""
    select_max_cycles: int = 600
    """Step limit of the checkpoint-selection episodes."""
    shaping_coef: float = 1.0
    """Weight of the potential-based shaping reward (0: the env's reward only)."""
    panorama: bool = True
    """Give the policy the shrunk panorama (renders the camera)."""
    small: bool = False
    """Train on the small test-size worlds (for tests and examples)."""
    crop_cells: int = 96
    """Side of the egocentric map crop [cells]."""
    progress_rule: str = "navigator"
    """How the goal-progress inputs are measured: navigator (the navigation layer's move
    scores and move) or cells (the grid distance rule of the first policies)."""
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
        if self.level not in ("move", "subgoal"):
            raise ValueError(f"level must be 'move' or 'subgoal', got {self.level!r}")
        if self.progress_rule not in ("navigator", "cells"):
            raise ValueError(
                f"progress_rule must be 'navigator' or 'cells', got {self.progress_rule!r}"
            )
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
            "select_max_cycles",
            "top_k",
        ):
            check_int(name, getattr(self, name), 1)
        check_int("workers", self.workers, 0)
        check_int("bc_steps", self.bc_steps, 0)
        check_int("bc_epochs", self.bc_epochs, 1)
        if self.bc_steps and (
            self.level != "move" or self.algo != "maskable_ppo" or self.progress_rule != "navigator"
        ):
            raise ValueError(
                "bc_steps needs level 'move', algo 'maskable_ppo' and progress_rule "
                f"'navigator' (its teacher is the view's navigator move); got level "
                f"{self.level!r}, algo {self.algo!r}, progress_rule {self.progress_rule!r}"
            )
        for name in ("seeds", "eval_seeds", "select_seeds"):
            text = getattr(self, name)
            if name != "seeds" and not text:
                continue
            refuse_test_seeds(parse_seeds(text), name, "train and validate on other seeds")

    @property
    def train_seeds(self) -> tuple[int, ...]:
        """The training world seeds."""
        return tuple(parse_seeds(self.seeds))

    @property
    def selection_seeds(self) -> tuple[int, ...]:
        """The checkpoint-selection world seeds (empty: keep the last checkpoint)."""
        return tuple(parse_seeds(self.select_seeds)) if self.select_seeds else ()

    @property
    def validation_seeds(self) -> tuple[int, ...]:
        """The evaluation world seeds."""
        return tuple(parse_seeds(self.eval_seeds)) if self.eval_seeds else ()

    def to_json(self) -> dict[str, Any]:
        """The settings as JSON-ready values."""
        data = dataclasses.asdict(self)
        return {k: (str(v) if isinstance(v, Path) else v) for k, v in data.items()}
