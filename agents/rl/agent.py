"""``RLAgent``: a trained RL policy as a planner of the benchmark runner.

Every robot runs the same policy (parameter sharing) on its own
:class:`~agents.rl.observations.RobotView` observation and takes the most likely
legal move, so decisions are deterministic. The shipped policy of the task's world
(``agents/rl/weights/<world>.pt``) is used unless ``policy`` names a file.

Example:
    >>> from agents import make_agent
    >>> make_agent("rl").name
    'rl'
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from agents.protocol import TaskInfo
from agents.rl.observations import RobotView
from mrlsp_env.maps.world import World

__all__ = ["WEIGHTS_DIR", "RLAgent", "shipped_policy"]

WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"


def shipped_policy(world_kind: str) -> Path:
    """Path of the shipped policy of ``world_kind``; ``ValueError`` if there is none."""
    path = WEIGHTS_DIR / f"{world_kind}.pt"
    if not path.exists():
        shipped = sorted(p.stem for p in WEIGHTS_DIR.glob("*.pt"))
        raise ValueError(
            f"no shipped RL policy for world {world_kind!r}; shipped: {shipped}. Train one "
            "with `python -m agents.rl.train` and pass RLAgent(policy=PATH)"
        )
    return path


class RLAgent:
    """A trained PPO / ``MaskablePPO`` policy driving every robot.

    Args:
        policy: A policy file written by ``python -m agents.rl.train``; by default the
            shipped one of the task's world.
        torch_threads: Threads torch may use (1 keeps parallel episodes apart).
    """

    name = "rl"
    uses_true_world = False

    def __init__(self, policy: str | os.PathLike[str] | None = None, torch_threads: int = 1):
        """Remember the settings; the policy loads on the first ``reset``."""
        self.policy_path = None if policy is None else Path(policy)
        self.torch_threads = int(torch_threads)
        self._loaded: dict[Path, Any] = {}
        self._file: Any = None
        self._view: RobotView | None = None
        self._agents: tuple[str, ...] = ()

    @property
    def needs_camera(self) -> bool:
        """Whether the policy looks at the panorama (true for the shipped ones)."""
        if self._file is not None:
            return bool(self._file.observation.panorama)
        return True

    @property
    def stats(self) -> dict[str, float]:
        """No episode statistics."""
        return {}

    def _policy_for(self, task: TaskInfo) -> Any:
        from agents.rl.policy import load_policy

        path = self.policy_path
        if path is None:
            if task.world_kind is None:
                raise ValueError("the task names no world_kind; pass RLAgent(policy=PATH)")
            path = shipped_policy(task.world_kind)
        if path not in self._loaded:
            self._loaded[path] = load_policy(path)
        return self._loaded[path]

    def reset(self, task: TaskInfo, world: World | None = None, seed: int | None = None) -> None:
        """Load the policy (once) and build the robots' observation view."""
        import torch

        torch.set_num_threads(self.torch_threads)
        file = self._policy_for(task)
        if file.num_actions != task.num_headings + 1:
            raise ValueError(
                f"the policy has {file.num_actions} actions but the task has "
                f"{task.num_headings + 1} (num_headings + stay)"
            )
        self._file = file
        self._agents = task.agents
        self._view = None  # built from the first observation (camera size)
        self._task = task

    def act(self, observations: dict[str, dict]) -> dict[str, int]:
        """One action per robot: the policy's most likely legal move."""
        from agents.rl.policy import masked_greedy

        if self._file is None:
            raise RuntimeError("call reset() before act()")
        if not observations:
            return {}
        if self._view is None:
            first = next(iter(observations.values()))
            camera = first["panorama"].shape[:2] if "panorama" in first else None
            self._view = RobotView(
                self._file.observation,
                self._task.resolution_m,
                self._task.num_headings + 1,
                camera if self._file.observation.panorama else None,
                self._task.step_cells,
            )
        agents = list(observations)
        processed = self._view.process(observations)
        batch = {k: np.stack([processed[a][k] for a in agents]) for k in processed[agents[0]]}
        masks = np.stack([np.asarray(observations[a]["action_mask"], bool) for a in agents])
        actions = masked_greedy(self._file.policy, batch, masks)
        return {a: int(x) for a, x in zip(agents, actions, strict=True)}
