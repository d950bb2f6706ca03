"""Settings of the navigation environments, as frozen dataclasses with checked fields."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from mrlsp_env.checks import check_flag, check_int, check_number

RENDER_MODES: tuple[str, ...] = ("rgb_array", "human")


@dataclass(frozen=True)
class NavConfig:
    """Settings shared by ``office_v0`` and ``maze_v0``; every field is a keyword argument.

    Attributes:
        num_robots: Team size (1 to 8); agents are ``robot_0`` ... ``robot_{n-1}``.
        max_cycles: Step limit; the episode truncates when it is reached.
        step_cells: Length of one move [cells] (the reference 1.8).
        num_headings: Headings of the holonomic motion model; actions are
            ``0 .. num_headings - 1`` (move along ``2 pi a / num_headings``) and
            ``num_headings`` (stay).
        goal_radius_steps: A robot within this many step lengths of the goal, with a
            clear straight line to it, has reached it (the reference 3).
        max_distance_cells: A robot that travels farther than this fails the episode,
            which truncates (the reference 4000).
        laser_beams: Beams of the 360-degree laser (the reference 1024).
        laser_range_m: Laser range [m] (the reference 12).
        camera: Render the panoramic camera; False drops ``panorama`` from the
            observations and is much faster.
        camera_height_px: Panorama height [pixels].
        camera_width_px: Panorama width [pixels]; columns span the full circle of world
            bearings, column ``j`` looking along ``2 pi (j + 0.5) / width``.
        camera_threads: Threads that render the robots' panoramas; results do not
            depend on it. With 2, a helper thread draws part of each render and
            blocks (using no CPU) between renders; use 1 when several envs run in
            parallel processes (vectorised RL), where each process has a core anyway.
        shaping_coef: Weight of the optional potential-based shaping term (0: off).
    """

    num_robots: int = 1
    max_cycles: int = 2500
    step_cells: float = 1.8
    num_headings: int = 16
    goal_radius_steps: float = 3.0
    max_distance_cells: float = 4000.0
    laser_beams: int = 1024
    laser_range_m: float = 12.0
    camera: bool = True
    camera_height_px: int = 128
    camera_width_px: int = 512
    camera_threads: int = 2
    shaping_coef: float = 0.0

    def __post_init__(self) -> None:
        """Check every field; raise ``TypeError``/``ValueError`` naming it."""
        check_int("num_robots", self.num_robots, 1, 8)
        check_int("max_cycles", self.max_cycles, 1)
        check_number("step_cells", self.step_cells, above=0, unit="cells")
        check_int("num_headings", self.num_headings, 4)
        check_number("goal_radius_steps", self.goal_radius_steps, above=0)
        check_number("max_distance_cells", self.max_distance_cells, above=0, unit="cells")
        check_int("laser_beams", self.laser_beams, 1)
        check_number("laser_range_m", self.laser_range_m, above=0, unit="m")
        check_flag("camera", self.camera)
        check_int("camera_height_px", self.camera_height_px, 1)
        check_int("camera_width_px", self.camera_width_px, 1)
        check_int("camera_threads", self.camera_threads, 1)
        check_number("shaping_coef", self.shaping_coef, 0)

    @property
    def num_actions(self) -> int:
        """Size of the discrete action space: the headings plus "stay"."""
        return self.num_headings + 1

    @property
    def stay_action(self) -> int:
        """The action that keeps a robot in place."""
        return self.num_headings

    @classmethod
    def from_kwargs(cls, where: str, kwargs: dict[str, Any]) -> NavConfig:
        """Build a config from keyword arguments, naming any unknown one."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise TypeError(
                f"{where}() got unknown keyword argument(s) {unknown}; "
                f"allowed: {sorted(known | {'render_mode', 'world_config', 'world_seeds'})}"
            )
        return cls(**kwargs)
