"""The parameters of the office floorplan generator (:mod:`mrlsp_env.maps.office`).

:class:`OfficeConfig` holds and validates every length the five stages of the
generator use; import it from :mod:`mrlsp_env.maps.office`.
"""

from __future__ import annotations

from dataclasses import dataclass

from mrlsp_env.checks import check_int
from mrlsp_env.maps.common import (
    StartMode,
    check_positive_float,
    check_positive_int,
    check_start_mode,
)

__all__ = ["OfficeConfig"]


@dataclass(frozen=True)
class OfficeConfig:
    """Parameters of the office floorplan generator.

    The defaults reproduce the reference "office2" floorplan (DESIGN.md section 3):
    500 x 300 cells at 0.5 m. Use :meth:`small` for an office of a few dozen cells for
    fast tests. Every length is in grid cells.

    Attributes:
        rows: Grid rows [cells].
        cols: Grid columns [cells].
        resolution_m: Cell size [m].
        max_hallways: Most straight hallways in the network (fewer when candidates
            keep being rejected).
        hallway_tries: Random points drawn for hallway lines before the network is
            final (the reference's ``max_iter``).
        boundary_margin_cells: Hallway centrelines stay at least this far inside the
            grid edge [cells]; the margin holds the rooms of hallways near the edge.
            Must be at least ``hallway_width_cells // 2 + wall_thickness_cells`` so
            that hallways keep an outer wall.
        min_hallway_spacing_cells: An accepted line bars this many rows (or columns)
            on either side of it to parallel lines, so parallel centrelines are more
            than this far apart, and as many behind its start to perpendicular lines
            [cells]. At least ``hallway_width_cells``, so that hallways never merge.
        hallway_width_cells: Width of every hallway [cells]; odd, since each hallway
            is a one-cell line dilated by the same amount on both sides.
        room_depth_cells: Depth of the rooms along hallways, from the hallway-facing
            wall to the back wall [cells].
        room_length_min_cells: Shortest room along its hallway [cells]; at least
            ``door_width_cells + door_corner_gap_cells`` so the door fits.
        room_length_max_cells: Longest room along its hallway [cells].
        wall_thickness_cells: Thickness of walls between hallways and rooms and
            between neighbouring rooms [cells].
        door_width_cells: Width of every door [cells].
        door_corner_gap_cells: Wall left between a door and the nearer room corner
            [cells]; may be 0.
        connecting_distance_min_cells: Least centreline distance of two parallel
            hallways that get connecting rooms between them [cells]. More than
            ``hallway_width_cells + 2 * wall_thickness_cells`` so the room is at
            least one cell deep.
        connecting_distance_max_cells: Greatest such distance [cells].
        max_connecting_rooms_per_pair: Most connecting rooms between one pair of
            parallel hallways and one hallway crossing both (one on each side of it);
            0 gives an office whose only loops are those of the hallways.
        max_tables_per_room: Tables tried per room; may be 0.
        table_sides_cells: Side lengths a table may have, drawn for each side
            independently [cells].
        table_clearance_cells: Least number of free cells between a table and the
            room's walls [cells], at least 1 so tables never cut a room apart.
        min_start_goal_path_cells: Least shortest-path length from the generator's
            start to the goal, on the free cells [cells].
        start_goal_clearance_cells: Start and goal are drawn from free cells farther
            than this from every obstacle when there are any [cells]; may be 0 (the
            reference's start and goal need no clearance).
        start_mode: ``"midpoint"`` (reference start rule, the default): robots start
            at the midpoint of the known-map shortest path from the generator's start
            to the goal, heading along it. ``"generator"``: robots start at the
            generator's start.
    """

    rows: int = 500
    cols: int = 300
    resolution_m: float = 0.5
    max_hallways: int = 5
    hallway_tries: int = 10000
    boundary_margin_cells: int = 30
    min_hallway_spacing_cells: int = 30
    hallway_width_cells: int = 11
    room_depth_cells: int = 20
    room_length_min_cells: int = 25
    room_length_max_cells: int = 34
    wall_thickness_cells: int = 1
    door_width_cells: int = 8
    door_corner_gap_cells: int = 1
    connecting_distance_min_cells: int = 40
    connecting_distance_max_cells: int = 60
    max_connecting_rooms_per_pair: int = 2
    max_tables_per_room: int = 2
    table_sides_cells: tuple[int, ...] = (4, 6, 8)
    table_clearance_cells: int = 3
    min_start_goal_path_cells: float = 150.0
    start_goal_clearance_cells: int = 2
    start_mode: StartMode = "midpoint"

    def __post_init__(self) -> None:
        """Validate every field; raise ``TypeError``/``ValueError`` naming the field."""
        for name in (
            "rows",
            "cols",
            "max_hallways",
            "hallway_tries",
            "boundary_margin_cells",
            "min_hallway_spacing_cells",
            "hallway_width_cells",
            "room_depth_cells",
            "room_length_min_cells",
            "room_length_max_cells",
            "wall_thickness_cells",
            "door_width_cells",
            "connecting_distance_min_cells",
            "connecting_distance_max_cells",
            "table_clearance_cells",
        ):
            check_positive_int(name, getattr(self, name))
        for name in (
            "door_corner_gap_cells",
            "max_connecting_rooms_per_pair",
            "max_tables_per_room",
            "start_goal_clearance_cells",
        ):
            check_positive_int(name, getattr(self, name), minimum=0)
        check_positive_float("resolution_m", self.resolution_m)
        check_positive_float("min_start_goal_path_cells", self.min_start_goal_path_cells)
        check_start_mode(self.start_mode)
        self._check_tables()
        self._check_geometry()

    def _check_tables(self) -> None:
        sides = self.table_sides_cells
        if not isinstance(sides, tuple):
            raise TypeError(
                f"table_sides_cells must be a tuple of integers, got {type(sides).__name__}"
                f" {sides!r}; write e.g. (4, 6, 8)"
            )
        if not sides:
            raise ValueError("table_sides_cells must hold at least one side length")
        for side in sides:
            check_int("table_sides_cells", side, 1, unit="cells")

    def _check_geometry(self) -> None:
        """Check that the sizes fit together; each message names the fields involved."""
        width = self.hallway_width_cells
        if width % 2 == 0:
            raise ValueError(f"hallway_width_cells must be odd, got {width}")
        if width >= min(self.rows, self.cols):
            raise ValueError(
                f"hallway_width_cells ({width}) must be smaller than the map "
                f"({self.rows} x {self.cols} rows x cols)"
            )
        least_margin = width // 2 + self.wall_thickness_cells
        if self.boundary_margin_cells < least_margin:
            raise ValueError(
                f"boundary_margin_cells ({self.boundary_margin_cells}) must be at least "
                f"hallway_width_cells // 2 + wall_thickness_cells = {least_margin}"
            )
        if 2 * self.boundary_margin_cells >= min(self.rows, self.cols):
            raise ValueError(
                f"boundary_margin_cells ({self.boundary_margin_cells}) leaves no room for "
                f"hallways: it must be less than half of min(rows, cols) = "
                f"{min(self.rows, self.cols)}"
            )
        if self.min_hallway_spacing_cells < width:
            raise ValueError(
                f"min_hallway_spacing_cells ({self.min_hallway_spacing_cells}) must be at "
                f"least hallway_width_cells ({width}), or hallways could merge"
            )
        if self.room_length_min_cells > self.room_length_max_cells:
            raise ValueError(
                f"room_length_min_cells ({self.room_length_min_cells}) must not exceed "
                f"room_length_max_cells ({self.room_length_max_cells})"
            )
        door_span = self.door_width_cells + self.door_corner_gap_cells
        if self.room_length_min_cells < door_span:
            raise ValueError(
                f"room_length_min_cells ({self.room_length_min_cells}) must be at least "
                f"door_width_cells + door_corner_gap_cells = {door_span}, or doors do not fit"
            )
        if self.connecting_distance_min_cells > self.connecting_distance_max_cells:
            raise ValueError(
                f"connecting_distance_min_cells ({self.connecting_distance_min_cells}) must "
                f"not exceed connecting_distance_max_cells "
                f"({self.connecting_distance_max_cells})"
            )
        least_gap = width + 2 * self.wall_thickness_cells + 1
        if self.connecting_distance_min_cells < least_gap:
            raise ValueError(
                f"connecting_distance_min_cells ({self.connecting_distance_min_cells}) must "
                f"be at least hallway_width_cells + 2 * wall_thickness_cells + 1 = "
                f"{least_gap}"
            )

    @classmethod
    def small(cls, start_mode: StartMode = "midpoint") -> OfficeConfig:
        """Return a 64 x 48 cell office with scaled hallways, rooms and doors, for tests.

        Args:
            start_mode: See :attr:`start_mode`.
        """
        return cls(
            rows=64,
            cols=48,
            max_hallways=5,
            boundary_margin_cells=12,
            min_hallway_spacing_cells=10,
            hallway_width_cells=5,
            room_depth_cells=8,
            room_length_min_cells=9,
            room_length_max_cells=12,
            door_width_cells=3,
            connecting_distance_min_cells=14,
            connecting_distance_max_cells=22,
            table_sides_cells=(2, 4),
            table_clearance_cells=2,
            min_start_goal_path_cells=30.0,
            start_goal_clearance_cells=1,
            start_mode=start_mode,
        )
