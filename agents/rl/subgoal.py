"""The subgoal-level RL planner (``rl_subgoal``): a learned policy chooses frontiers.

The same abstraction as the model-based planners (DESIGN.md section 6), with a learned
policy in place of their search: every step, each robot chooses one of the current
frontiers and the shared navigation layer drives it there. It is a
:class:`~agents.frontier_agent.FrontierAgent` whose assignment rule asks the policy, so
the goal, unreachable-frontier and blocking rules are the other planners' own.

What a robot sees (:class:`SubgoalView`): its **top-K** candidate frontiers, ranked by
``d_i(s) + d_goal(s)`` (robot to frontier through known free space, plus frontier to goal
through unknown space: the optimistic planner's cost; ties by frontier id), each a row of
:data:`FEATURES`: the two distances and their sum, the sum's excess over the best
candidate's, the rank, the frontier's size, whether it is the robot's current target
(frontier ids are stable, :class:`mrlsp_env.subgoals.FrontierTracker`), how many
teammates target it, how much closer the nearest teammate is, and (``panorama=True``)
the mean colour of the robot's panorama toward it. The robot's index and the team size
break the symmetry of robots that start together. Rows past the candidates are zeros
and masked.

The policy is trained by :mod:`agents.rl.train` (``--level subgoal``) through
:class:`SubgoalParallelEnv`, a PettingZoo ``ParallelEnv`` whose actions are these
choices, with the same parameter-sharing ``VecEnv`` adapter as the flat policy. A step
whose decision is forced (the goal is seen, or no frontier is a candidate) is played
without asking the policy, its reward added to the next decision's. When a chosen
frontier turns out to be blocked, the step's re-assignment without it uses the
optimistic rule.

It does not use the learned estimates P_S, R_S and R_E.

Example:
    >>> SubgoalAgent().name
    'rl_subgoal'
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from agents.frontier_agent import AssignmentProblem, FrontierAgent, FrontierPlanner
from agents.optimistic import optimistic_rule
from agents.protocol import TaskInfo
from agents.rl.observations import robot_index
from mrlsp_env.checks import check_int

__all__ = [
    "FEATURES",
    "SubgoalAgent",
    "SubgoalConfig",
    "SubgoalParallelEnv",
    "SubgoalRule",
    "SubgoalView",
    "shipped_subgoal_policy",
]

#: The columns of a candidate's row, in order (distances in units of ``scale_cells``).
FEATURES: tuple[str, ...] = (
    "to_frontier",
    "to_goal",
    "total",
    "excess",
    "rank",
    "size",
    "mine",
    "teammates_on_it",
    "teammate_closer",
    "robot_index",
    "team_size",
    "red",
    "green",
    "blue",
)
_WEIGHTS_DIR = Path(__file__).resolve().parent / "weights"


@dataclass(frozen=True)
class SubgoalConfig:
    """What a robot of the subgoal policy sees.

    Attributes:
        top_k: Candidates offered (the action space's size).
        scale_cells: Scale of the distances [cells].
        panorama: Add the mean panorama colour toward each candidate (the env must
            have ``camera=True``); without it those columns are zeros.
        window: Half-width of the panorama window around a candidate's bearing [rad].
    """

    top_k: int = 8
    scale_cells: float = 100.0
    panorama: bool = True
    window: float = math.pi / 8

    def __post_init__(self) -> None:
        """Check every field; raise ``TypeError``/``ValueError`` naming it."""
        check_int("top_k", self.top_k, 1)
        for name in ("scale_cells", "window"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not isinstance(self.panorama, bool):
            raise TypeError(f"panorama must be True or False, got {self.panorama!r}")

    def to_json(self) -> str:
        """The config as a JSON object (stored with a trained policy)."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> SubgoalConfig:
        """Read :meth:`to_json` output; unknown keys raise ``ValueError``."""
        data = json.loads(text)
        known = {f.name for f in dataclasses.fields(cls)}
        if not isinstance(data, dict) or set(data) - known:
            raise ValueError(f"not a SubgoalConfig: {text!r}; allowed keys {sorted(known)}")
        return cls(**data)

    def view_for(self, env: Any) -> SubgoalView:
        """The identity view of a :class:`SubgoalParallelEnv` (for the ``VecEnv`` adapter)."""
        return SubgoalView(self)


class SubgoalView:
    """The observation space of the subgoal policy, and the pass-through of its rows.

    Observations are ``{"frontiers": float32[top_k, len(FEATURES)],
    "action_mask": int8[top_k]}``; :meth:`process` keeps ``frontiers`` (what the policy
    reads) and the adapter reads the masks.
    """

    def __init__(self, config: SubgoalConfig) -> None:
        """Build the space of ``config``."""
        self.config = config
        self.observation_space = spaces.Dict(
            {"frontiers": spaces.Box(-10.0, 10.0, (config.top_k, len(FEATURES)), np.float32)}
        )

    def process(self, observations: Mapping[str, Mapping[str, np.ndarray]]) -> dict[str, dict]:
        """Each robot's policy input."""
        return {a: {"frontiers": o["frontiers"]} for a, o in observations.items()}


class SubgoalRule:
    """Candidate rows of an assignment problem, and the policy's choices as columns.

    Keeps each robot's current target (frontier id) between steps of an episode.
    """

    def __init__(self, config: SubgoalConfig) -> None:
        """Start with no targets."""
        self.config = config
        self.current: dict[int, int] = {}
        self._order: list[np.ndarray] = []

    def reset(self) -> None:
        """Forget the targets (a new episode)."""
        self.current = {}
        self._order = []

    def observe(self, problem: AssignmentProblem) -> tuple[np.ndarray, np.ndarray]:
        """``(float32[n, top_k, F], int8[n, top_k])``: every robot's rows and mask."""
        cfg = self.config
        view = problem.view
        n, m = problem.to_frontier.shape
        k = cfg.top_k
        rows = np.zeros((n, k, len(FEATURES)), np.float32)
        masks = np.zeros((n, k), np.int8)
        ids = np.array([int(f.id) for f in problem.frontiers], dtype=np.int64)
        self._order = []
        for i in range(n):
            total = problem.to_frontier[i] + problem.to_goal
            usable = np.flatnonzero(np.isfinite(total))
            order = usable[np.lexsort((ids[usable], total[usable]))][:k] if m else usable
            self._order.append(order)
            if order.size == 0:
                continue
            best = total[order[0]]
            others = [j for j in range(n) if j != i]
            for r, s in enumerate(order):
                fid = int(ids[s])
                mates_on = sum(self.current.get(j) == fid for j in others)
                closer = 0.0
                if others:
                    nearest = float(np.min(problem.to_frontier[others, s]))
                    closer = (
                        np.clip((problem.to_frontier[i, s] - nearest) / cfg.scale_cells, -4, 4)
                        if np.isfinite(nearest)
                        else -4.0
                    )
                colour = self._colour(problem, i, s) if cfg.panorama else np.zeros(3)
                rows[i, r] = [
                    min(problem.to_frontier[i, s] / cfg.scale_cells, 10.0),
                    min(problem.to_goal[s] / cfg.scale_cells, 10.0),
                    min(total[s] / cfg.scale_cells, 10.0),
                    min((total[s] - best) / cfg.scale_cells, 10.0),
                    r / k,
                    math.log1p(len(problem.frontiers[s].cells)) / 5.0,
                    float(self.current.get(i) == fid),
                    mates_on / max(1, n - 1),
                    closer,
                    robot_index(view.agents[i]) / 3.0,
                    n / 3.0,
                    *colour,
                ]
                masks[i, r] = 1
        return rows, masks

    def columns(self, problem: AssignmentProblem, choices: Sequence[int]) -> np.ndarray:
        """The frontier column of each robot for its choice (a row index).

        -1 for a robot without candidates. Remembers the chosen frontiers as the robots'
        current targets.
        """
        out = np.full(len(choices), -1, dtype=np.int64)
        for i, choice in enumerate(choices):
            order = self._order[i]
            if order.size == 0:
                self.current.pop(i, None)
                continue
            s = int(order[min(int(choice), order.size - 1)])
            out[i] = s
            self.current[i] = int(problem.frontiers[s].id)
        return out

    def _colour(self, problem: AssignmentProblem, i: int, s: int) -> np.ndarray:
        agent = problem.view.agents[i]
        panorama = problem.observations[agent].get("panorama")
        if panorama is None:
            raise ValueError(
                "SubgoalConfig(panorama=True) needs the env's camera: create the env with "
                "camera=True, or use SubgoalConfig(panorama=False)"
            )
        here = problem.view.positions[i]
        cy, cx = problem.frontiers[s].centroid
        theta = math.atan2(cy - here[0], cx - here[1]) % (2 * math.pi)
        width = panorama.shape[1]
        # Column j looks along 2 pi (j + 0.5) / width (agents/learning/features.py).
        half = max(1, int(round(self.config.window / (2 * math.pi) * width)))
        centre = int(round(theta / (2 * math.pi) * width - 0.5))
        cols = np.arange(centre - half, centre + half + 1) % width
        return panorama[:, cols].reshape(-1, 3).mean(axis=0) / 255.0


class SubgoalParallelEnv:
    """A PettingZoo ``ParallelEnv`` whose robots choose frontiers (module doc).

    Args:
        env: An ``office_v0`` / ``maze_v0`` ``ParallelEnv``.
        config: What the robots see.
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
        skip_choiceless: Draw another world when an episode ends before any choice
            (training; see :meth:`reset`).
    """

    metadata = {"name": "mrlsp_subgoal_v0", "is_parallelizable": True}

    def __init__(
        self,
        env: Any,
        config: SubgoalConfig | None = None,
        inflation_radius_cells: float = 1.0,
        skip_choiceless: bool = False,
    ) -> None:
        """Wrap ``env``; nothing is reset yet."""
        self.env = env
        self.config = config or SubgoalConfig()
        if self.config.panorama and not env.cfg.camera:
            raise ValueError(
                "SubgoalConfig(panorama=True) needs the env's camera: create the env with "
                "camera=True, or use SubgoalConfig(panorama=False)"
            )
        self.inflation_radius_cells = float(inflation_radius_cells)
        self.skip_choiceless = bool(skip_choiceless)
        self.possible_agents = list(env.possible_agents)
        self.agents: list[str] = []
        self.view = SubgoalView(self.config)
        self.rule = SubgoalRule(self.config)
        self._planner: FrontierPlanner | None = None
        self._steps: Any = None
        self._problem: AssignmentProblem | None = None
        self._raw: dict[str, dict] = {}

    # The attributes the adapter and its monitor read through.
    @property
    def cfg(self) -> Any:
        """The wrapped env's config."""
        return self.env.cfg

    @property
    def world_config(self) -> Any:
        """The wrapped env's world config."""
        return self.env.world_config

    @property
    def render_mode(self) -> Any:
        """The wrapped env's render mode."""
        return getattr(self.env, "render_mode", None)

    @property
    def unwrapped(self) -> Any:
        """The wrapped navigation env."""
        return getattr(self.env, "unwrapped", self.env)

    def observation_space(self, agent: str) -> spaces.Dict:
        """The candidate rows and their mask (the same for every robot)."""
        k = self.config.top_k
        return spaces.Dict(
            {
                "frontiers": self.view.observation_space["frontiers"],
                "action_mask": spaces.Box(0, 1, (k,), np.int8),
            }
        )

    def action_space(self, agent: str) -> spaces.Discrete:
        """A row of the robot's candidates."""
        return spaces.Discrete(self.config.top_k)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        """Reset the env and play to the first decision.

        An episode can end before any robot has a choice (the goal seen from the start);
        then :attr:`agents` is empty and the infos are the episode's last, unless
        :attr:`skip_choiceless` is set (training), when the next world is drawn instead.
        """
        while True:
            raw, infos = self.env.reset(seed=seed, options=options)
            self._planner = FrontierPlanner(
                TaskInfo.from_env(self.env), optimistic_rule, self.inflation_radius_cells
            )
            self.rule.reset()
            self.agents = list(self.env.agents)
            obs, rewards, terms, truncs, infos = self._advance(raw, infos)
            if self.agents or not self.skip_choiceless:
                return obs, infos
            seed = None  # the env's own generator draws the next world

    def step(self, actions: Mapping[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        """Apply the robots' choices, then play to the next decision or the end."""
        if self._problem is None or not self.agents:
            raise RuntimeError("call reset() before step(), and again after an episode ends")
        choices = [int(actions[a]) for a in self.agents]
        problem: AssignmentProblem | None = self._problem
        columns = self.rule.columns(problem, choices)
        try:
            while True:
                problem = self._steps.send(columns)
                columns = optimistic_rule(problem)  # a blocked choice: re-assign optimistically
        except StopIteration as done:
            moves = done.value
        raw, rewards, terms, truncs, infos = self.env.step(moves)
        return self._advance(raw, infos, rewards, terms, truncs)

    def _advance(
        self,
        raw: dict[str, dict],
        infos: dict[str, dict],
        rewards: dict[str, float] | None = None,
        terms: dict[str, bool] | None = None,
        truncs: dict[str, bool] | None = None,
    ) -> tuple[dict, dict, dict, dict, dict]:
        """Play forced steps until a robot has a choice or the episode ends."""
        agents = list(self.possible_agents)
        total = {a: float((rewards or {}).get(a, 0.0)) for a in agents}
        terms = dict(terms or {a: False for a in agents})
        truncs = dict(truncs or {a: False for a in agents})
        assert self._planner is not None
        while self.env.agents:
            self._steps = self._planner.decide(raw)
            try:
                problem = next(self._steps)
                while len(problem.frontiers) == 0:
                    problem = self._steps.send(np.full(len(problem.view.agents), -1))
                self._problem = problem
                rows, masks = self.rule.observe(problem)
                self.agents = list(self.env.agents)
                obs = {
                    a: {"frontiers": rows[i], "action_mask": masks[i]}
                    for i, a in enumerate(problem.view.agents)
                }
                return obs, total, terms, truncs, infos
            except StopIteration as done:
                raw, step_rewards, terms, truncs, infos = self.env.step(done.value)
                for a in agents:
                    total[a] += float(step_rewards.get(a, 0.0))
        self._problem = None
        self.agents = []
        k = self.config.top_k
        empty = {
            "frontiers": np.zeros((k, len(FEATURES)), np.float32),
            "action_mask": np.zeros(k, np.int8),
        }
        return {a: dict(empty) for a in agents}, total, terms, truncs, infos

    def close(self) -> None:
        """Close the wrapped env."""
        self.env.close()


# ---- the planner -------------------------------------------------------------------


FORMAT = "mrlsp-rl-subgoal-policy"
VERSION = 1


def shipped_subgoal_policy(world_kind: str) -> Path:
    """Path of the shipped subgoal policy of ``world_kind``; ``ValueError`` if none."""
    path = _WEIGHTS_DIR / f"{world_kind}_subgoal.pt"
    if not path.exists():
        raise ValueError(
            f"no shipped rl_subgoal policy for world {world_kind!r}; train one with "
            "`python -m agents.rl.train --level subgoal` and pass SubgoalAgent(policy=PATH)"
        )
    return path


class _PolicyRule:
    """The assignment rule of :class:`SubgoalAgent`: rows -> greedy policy -> columns."""

    def __init__(self, agent: SubgoalAgent) -> None:
        self._agent = agent
        self._last_step = -1

    @property
    def needs_camera(self) -> bool:
        return self._agent.needs_camera

    def reset(self, task: TaskInfo, seed: int | None) -> None:
        self._agent._rule.reset()
        self._last_step = -1

    def __call__(self, problem: AssignmentProblem) -> np.ndarray:
        from agents.rl.policy import masked_greedy

        if problem.step == self._last_step or len(problem.frontiers) == 0:
            # A re-assignment without a blocked frontier, or no candidates: as in
            # training (SubgoalParallelEnv), the optimistic rule answers.
            return optimistic_rule(problem)
        self._last_step = problem.step
        rule = self._agent._rule
        rows, masks = rule.observe(problem)
        choices = masked_greedy(self._agent._file.policy, {"frontiers": rows}, masks.astype(bool))
        return rule.columns(problem, choices)


class SubgoalAgent(FrontierAgent):
    """``rl_subgoal``: a trained subgoal policy choosing every robot's frontier.

    Args:
        policy: A subgoal policy file (``python -m agents.rl.train --level subgoal``);
            by default the shipped one of the task's world.
        inflation_radius_cells: Obstacle inflation of the navigation layer [cells].
        torch_threads: Threads torch may use.
    """

    name = "rl_subgoal"

    def __init__(
        self,
        policy: str | os.PathLike[str] | None = None,
        inflation_radius_cells: float = 1.0,
        torch_threads: int = 1,
    ) -> None:
        """Remember the settings; the policy loads on the first ``reset``."""
        # DESIGN.md's frontiers, as the policy's training env (SubgoalEnv) makes them.
        super().__init__(_PolicyRule(self), inflation_radius_cells, inflated_frontiers=False)
        self.policy_path = None if policy is None else Path(policy)
        self.torch_threads = int(torch_threads)
        self._file: Any = None
        self._rule = SubgoalRule(SubgoalConfig())
        self._loaded: dict[Path, Any] = {}

    @property
    def needs_camera(self) -> bool:
        """Whether the policy reads panoramas (a shipped policy is known after ``reset``)."""
        file = self._file
        if file is None and self.policy_path is not None:
            file = self._load(self.policy_path)
        return True if file is None else bool(file.config.panorama)

    def _load(self, path: Path) -> SubgoalPolicyFile:
        if path not in self._loaded:
            self._loaded[path] = load_subgoal_policy(path)
        return self._loaded[path]

    def reset(self, task: TaskInfo, world: Any = None, seed: int | None = None) -> None:
        """Load the policy (once) and start an episode."""
        import torch

        torch.set_num_threads(self.torch_threads)
        path = self.policy_path
        if path is None:
            if task.world_kind is None:
                raise ValueError("the task names no world_kind; pass SubgoalAgent(policy=PATH)")
            path = shipped_subgoal_policy(task.world_kind)
        self._file = self._load(path)
        self._rule = SubgoalRule(self._file.config)
        super().reset(task, world, seed)


@dataclass
class SubgoalPolicyFile:
    """A loaded subgoal policy: the SB3 policy, its config and training metadata."""

    policy: Any
    config: SubgoalConfig
    metadata: dict[str, Any]
    sha256: str
    world: str


def _policy_kwargs() -> dict[str, Any]:
    return {"net_arch": {"pi": [128, 128], "vf": [128, 128]}}


def build_subgoal_policy(config: SubgoalConfig, masked: bool = True) -> Any:
    """A fresh SB3 actor-critic policy for ``config``'s spaces, in eval mode."""
    import gymnasium

    action_space = gymnasium.spaces.Discrete(config.top_k)
    if masked:
        from sb3_contrib.common.maskable.policies import MaskableMultiInputActorCriticPolicy as cls
    else:
        from stable_baselines3.common.policies import MultiInputActorCriticPolicy as cls
    space = SubgoalView(config).observation_space
    policy = cls(space, action_space, lambda _: 0.0, **_policy_kwargs())
    policy.set_training_mode(False)
    return policy


def save_subgoal_policy(
    path: str | os.PathLike[str],
    policy: Any,
    config: SubgoalConfig,
    world: str,
    metadata: dict[str, Any],
    masked: bool = True,
) -> Path:
    """Write a subgoal policy's weights with its config and metadata atomically."""
    from agents.rl.policy import _unaliased
    from agents.weights_file import world_header, write_weights_file

    header = {
        "format": FORMAT,
        "version": VERSION,
        **world_header(world),
        "config": config.to_json(),
        "masked": bool(masked),
        "metadata": json.dumps(metadata, sort_keys=True),
    }
    return write_weights_file(path, header, _unaliased(policy.state_dict()))


def load_subgoal_policy(path: str | os.PathLike[str]) -> SubgoalPolicyFile:
    """Load a subgoal policy file safely (weights only, checksum checked).

    Raises:
        FileNotFoundError: ``path`` does not exist.
        CheckpointError: unreadable, unsafe, altered, or not a subgoal policy.
    """
    from agents.rl.policy import _unaliased
    from agents.weights_file import CheckpointError, read_weights_file

    payload = read_weights_file(path, FORMAT, VERSION)
    try:
        config = SubgoalConfig.from_json(payload["config"])
        metadata = json.loads(payload["metadata"])
        masked = bool(payload["masked"])
    except (KeyError, TypeError, ValueError) as err:
        raise CheckpointError(f"{path} has an unreadable subgoal-policy header: {err}") from None
    policy = build_subgoal_policy(config, masked)
    state = _unaliased(payload["state_dict"])
    expected = set(_unaliased(policy.state_dict()))
    if set(state) != expected:
        raise CheckpointError(f"{path}: the weights do not fit the subgoal policy they name")
    try:
        policy.load_state_dict(state, strict=False)
    except RuntimeError as err:
        raise CheckpointError(
            f"{path}: the weights do not fit the subgoal policy: {str(err).splitlines()[0]}"
        ) from None
    policy.set_training_mode(False)
    return SubgoalPolicyFile(
        policy, config, metadata, str(payload["sha256"]), str(payload.get("world"))
    )
