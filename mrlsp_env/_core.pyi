"""Type stubs of the private Rust extension ``mrlsp_env._core`` (see ``mrlsp_env.grid``)."""

import numpy as np
import numpy.typing as npt

__version__: str
__build__: str  # "release" or "debug"

def distance_field(
    traversable: npt.NDArray[np.uint8], sources: npt.NDArray[np.int64]
) -> npt.NDArray[np.float64]:
    """Exact 8-connected distances [cells] from the nearest source; inf where unreachable."""

def distances_at(
    traversable: npt.NDArray[np.uint8],
    sources: npt.NDArray[np.int64],
    targets: npt.NDArray[np.int64],
) -> npt.NDArray[np.float64]:
    """The distance field's values at ``targets`` (int64[k, 2]), searching only as far as needed."""

def shortest_path(distances: npt.NDArray[np.float64], row: int, col: int) -> npt.NDArray[np.int64]:
    """Cells ``int64[k, 2]`` of a shortest path from a source to ``(row, col)``."""

def inflate(occupied: npt.NDArray[np.uint8], radius_cells: float) -> npt.NDArray[np.uint8]:
    """Occupied cells grown by a Euclidean disc of ``radius_cells``."""

def connected_components(
    mask: npt.NDArray[np.uint8], connectivity: int
) -> tuple[npt.NDArray[np.int32], int]:
    """Labels ``int32[rows, cols]`` (0 background, 1..count in raster order) and count."""

class Laser:
    """Laser scanner with beams precomputed into a prefix tree (see ``mrlsp_env.sensing``)."""

    def __init__(self, num_beams: int, range_cells: float) -> None: ...
    @property
    def num_beams(self) -> int: ...
    @property
    def range_cells(self) -> float: ...
    @property
    def num_nodes(self) -> int: ...
    def scan(
        self,
        occupancy: npt.NDArray[np.int8],
        known: npt.NDArray[np.int8],
        cells: npt.NDArray[np.int64],
    ) -> npt.NDArray[np.int8]:
        """A fresh copy of ``known`` merged with what robots at ``cells`` observe."""
    def beam_offsets(self, k: int) -> npt.NDArray[np.int64]:
        """Cell offsets ``int64[m, 2]`` of beam ``k``."""
    def __reduce__(self) -> tuple[type[Laser], tuple[int, float]]: ...

class Camera:
    """Panoramic camera with precomputed tables (see ``mrlsp_env.sensing``)."""

    def __init__(
        self,
        height: int,
        width: int,
        vertical_fov_deg: float,
        camera_height_m: float,
        wall_height_m: float,
        resolution_m: float,
        solid: npt.NDArray[np.uint8],
        facing: npt.NDArray[np.uint8],
        approach_wall: npt.NDArray[np.int16],
        wall_rgb: npt.NDArray[np.uint8],
        floor_rgb: npt.NDArray[np.uint8],
        ceiling_rgb: npt.NDArray[np.uint8],
    ) -> None: ...
    @property
    def height(self) -> int: ...
    @property
    def width(self) -> int: ...
    def render(
        self, semantic: npt.NDArray[np.uint8], positions: npt.NDArray[np.float64], threads: int
    ) -> npt.NDArray[np.uint8]:
        """Panoramas ``uint8[n, height, width, 3]``."""
    def column_hits(
        self, semantic: npt.NDArray[np.uint8], row: float, col: float
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8], npt.NDArray[np.uint8]]:
        """Per column: hit distance [cells], hit class, displayed wall class."""

def move_robots(
    grid: npt.NDArray[np.int8],
    positions: npt.NDArray[np.float64],
    actions: npt.NDArray[np.int64],
    step_cells: float,
    num_headings: int,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """New positions ``float64[n, 2]`` and travelled distances ``float64[n]`` [cells]."""

def action_masks(
    grid: npt.NDArray[np.int8],
    positions: npt.NDArray[np.float64],
    step_cells: float,
    num_headings: int,
) -> npt.NDArray[np.int8]:
    """Masks ``int8[n, num_headings + 1]`` of the moves that keep to free cells."""

def segment_clear(
    grid: npt.NDArray[np.int8], start_row: float, start_col: float, end_row: float, end_col: float
) -> bool:
    """Whether every cell of the segment is inside the grid and free (motion corner rule)."""

def segment_cells(
    start_row: float, start_col: float, end_row: float, end_col: float
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """Cells ``int64[k, 2]``, entry distances [cells] and corner flags of a segment."""

def frontier_mask(known: npt.NDArray[np.int8]) -> npt.NDArray[np.uint8]:
    """``uint8[rows, cols]``: 1 on unknown cells with a free 8-neighbour (frontier cells)."""

def extract_frontiers(
    known: npt.NDArray[np.int8],
) -> tuple[
    npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.int64]
]:
    """Frontier cells ``int64[K, 2]``, offsets ``int64[m + 1]``, centroids, points ``[m, 2]``."""

def subgoal_distances(
    known: npt.NDArray[np.int8],
    robot_cells: npt.NDArray[np.int64],
    frontier_points: npt.NDArray[np.int64],
    frontier_cells: npt.NDArray[np.int64],
    goal_cell: tuple[int, int],
    between_frontiers: bool,
    robots_to_goal: bool,
    frontiers_to_goal: bool,
) -> tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.float64] | None,
    npt.NDArray[np.float64] | None,
    npt.NDArray[np.float64] | None,
]:
    """Robot-frontier, then frontier-goal, frontier-frontier, robot-goal or None [cells]."""

class GoalField:
    """Goal -> frontier point distances through unknown cells, kept between calls."""

    def __init__(self) -> None: ...
    def distances(
        self,
        known: npt.NDArray[np.int8],
        goal_cell: tuple[int, int],
        frontier_points: npt.NDArray[np.int64],
    ) -> npt.NDArray[np.float64]:
        """``float64[m]`` [cells], as ``subgoal_distances``' frontier-goal distances."""
    @property
    def last_update(self) -> str | None: ...
    @property
    def last_forgotten(self) -> int: ...

def lsp_ordering_cost(
    order: npt.NDArray[np.int64],
    first_distance: float,
    prob_feasible: npt.NDArray[np.float64],
    success_cost: npt.NDArray[np.float64],
    exploration_cost: npt.NDArray[np.float64],
    frontier_to_goal: npt.NDArray[np.float64],
    frontier_to_frontier: npt.NDArray[np.float64],
    prob_cutoff: float,
) -> float:
    """LSP expected cost [cells] of visiting the subgoals ``order`` in turn (see ``agents.lsp``)."""

def lsp_costs(
    prob_feasible: npt.NDArray[np.float64],
    success_cost: npt.NDArray[np.float64],
    exploration_cost: npt.NDArray[np.float64],
    frontier_to_goal: npt.NDArray[np.float64],
    frontier_to_frontier: npt.NDArray[np.float64],
    robot_to_frontier: npt.NDArray[np.float64],
    prob_cutoff: float,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Costs ``float64[n, m]``, tails ``float64[m]``, best orderings ``int64[n, m]`` (-1 pad)."""

def mrlsp_plan(
    prob_feasible: npt.NDArray[np.float64],
    success_cost: npt.NDArray[np.float64],
    exploration_cost: npt.NDArray[np.float64],
    frontier_to_goal: npt.NDArray[np.float64],
    frontier_to_frontier: npt.NDArray[np.float64],
    robot_to_frontier: npt.NDArray[np.float64],
    samples: int,
    exploration: float,
    seed: int,
) -> tuple[
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    npt.NDArray[np.int64],
    npt.NDArray[np.float64],
    int,
    int,
]:
    """PO-UCT: action ``int64[n]``, root actions ``int64[A, n]``, visits, means, nodes, bytes."""

def mrlsp_exact(
    prob_feasible: npt.NDArray[np.float64],
    success_cost: npt.NDArray[np.float64],
    exploration_cost: npt.NDArray[np.float64],
    frontier_to_goal: npt.NDArray[np.float64],
    frontier_to_frontier: npt.NDArray[np.float64],
    robot_to_frontier: npt.NDArray[np.float64],
) -> tuple[float, npt.NDArray[np.int64], npt.NDArray[np.float64]]:
    """Exact MR-LSP: optimal cost, root actions ``int64[A, n]`` (-1: idle), their values."""
