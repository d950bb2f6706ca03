"""The planner protocol: what every agent offers the benchmark runner (DESIGN.md section 6).

A planner is any object with the :class:`Agent` attributes and methods; there is no base
class to inherit from. The runner builds a :class:`TaskInfo` from the env once, calls
``reset`` at the start of each episode, then ``act`` once per step with the
observations the env returned.

Example:
    >>> from mrlsp_env import office_v0
    >>> from mrlsp_env.maps.office import OfficeConfig
    >>> env = office_v0.parallel_env(world_config=OfficeConfig.small(), camera=False)
    >>> task = TaskInfo.from_env(env)
    >>> task.agents, task.num_robots, task.stay_action
    (('robot_0',), 1, 16)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from mrlsp_env.maps.world import World

__all__ = ["Agent", "TaskInfo"]


@dataclass(frozen=True)
class TaskInfo:
    """What a planner may know about a task before it sees any observation.

    Attributes:
        agents: The env's ``possible_agents``, in robot-index order.
        num_headings: Headings of the motion model; action ``num_headings`` is "stay".
        step_cells: Length of one move [cells].
        resolution_m: Cell size [m]; cell ``(row, col)`` = ``(y, x) / resolution_m``.
        map_shape: ``(rows, cols)`` of the team map.
        num_robots: Team size (``len(agents)``).
        goal_radius_cells: A robot this close to the goal, with a clear line to it, has
            reached it [cells].
        world_kind: The kind of building (``"office"`` or ``"maze"``; the env's
            ``world_kind``), so learned planners can pick the matching weights; ``None``
            when unknown. It describes the task, not the map.
    """

    agents: tuple[str, ...]
    num_headings: int
    step_cells: float
    resolution_m: float
    map_shape: tuple[int, int]
    num_robots: int
    goal_radius_cells: float
    world_kind: str | None = None

    def __post_init__(self) -> None:
        """Check that the fields agree."""
        if self.num_robots != len(self.agents):
            raise ValueError(
                f"num_robots ({self.num_robots}) must equal the number of agents "
                f"({len(self.agents)})"
            )
        if self.num_headings < 1 or self.step_cells <= 0 or self.resolution_m <= 0:
            raise ValueError(
                "num_headings, step_cells and resolution_m must be positive, got "
                f"{self.num_headings}, {self.step_cells}, {self.resolution_m}"
            )

    @property
    def stay_action(self) -> int:
        """The action that keeps a robot in place."""
        return self.num_headings

    @classmethod
    def from_env(cls, env: Any) -> TaskInfo:
        """Build the task description of an ``office_v0`` / ``maze_v0`` ``ParallelEnv``.

        Args:
            env: A :class:`~mrlsp_env.envs.navigation.NavigationEnv`, possibly wrapped
                (``env.unwrapped`` is used when present); its public ``task_spec``.
        """
        spec = getattr(env, "unwrapped", env).task_spec
        return cls(
            agents=tuple(spec["agents"]),
            num_headings=int(spec["num_headings"]),
            step_cells=float(spec["step_cells"]),
            resolution_m=float(spec["resolution_m"]),
            map_shape=tuple(spec["map_shape"]),  # type: ignore[arg-type]
            num_robots=len(spec["agents"]),
            goal_radius_cells=float(spec["goal_radius_cells"]),
            world_kind=spec.get("world_kind"),
        )


@runtime_checkable
class Agent(Protocol):
    """A team planner: one decision for every robot at every step.

    Attributes:
        name: Registry name of the planner (e.g. ``"optimistic"``).
        uses_true_world: True only for oracles; the runner passes the true
            :class:`~mrlsp_env.maps.world.World` to ``reset`` of those agents alone,
            and every other planner sees nothing but observations.
        needs_camera: True if the planner reads the ``panorama`` observations; the
            runner turns the env's camera on only for those planners.
        stats: Episode statistics the runner stores with the episode's record
            (``planner_stats``), ``{name: number}``; empty if the planner keeps none.
    """

    name: str
    uses_true_world: bool
    needs_camera: bool

    @property
    def stats(self) -> dict[str, float]:
        """Episode statistics (numbers by name) since the last ``reset``."""
        ...

    def reset(self, task: TaskInfo, world: World | None = None, seed: int | None = None) -> None:
        """Start an episode.

        Args:
            task: The task description.
            world: The true world, given only when ``uses_true_world`` is True.
            seed: Seed of any randomness the planner uses; decisions are deterministic
                given it.
        """
        ...

    def act(self, observations: dict[str, dict]) -> dict[str, int]:
        """Return one action for every agent in ``observations``."""
        ...
