"""Guided maze: a perfect maze with a green guide path from start to goal.

This is the "guided maze" world of DESIGN.md section 3, after the maze environment of
Khanal and Stein (ICRA 2023) that builds on Stein et al. (LSP, CoRL 2018) (ref): a perfect
maze on a 6 x 8 lattice, made by randomised Kruskal, upscaled so that corridors are 14
cells (4.2 m) wide and walls 8 cells thick, 144 x 188 cells at 0.3 m. The unique route
between two random lattice cells is the guide path: it has the geometry of every other
corridor and differs only in its semantic class (:attr:`Semantic.MAZE_PATH`, drawn green
by the renderer), a cue that a learned planner can exploit. Start and goal are the centres
of the route's end cells; the start rule of the config then decides where robots start.

Layout of the grid, along either axis (``b`` border, ``w`` wall, ``c`` corridor)::

    | b | w | c | w | c | ... | w | c | w | b |

Lattice cell ``(i, j)`` is the ``c x c`` square whose top-left grid cell is
``(b + w + i * (c + w), b + w + j * (c + w))``. The wall between two side-adjacent
lattice cells is a ``c x w`` (or ``w x c``) block; the maze opens it completely or
not at all.

Example:
    >>> from mrlsp_env.maps import maze
    >>> world = maze.generate(0)
    >>> world.shape
    (144, 188)
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from mrlsp_env.maps.common import (
    StartMode,
    check_positive_float,
    check_positive_int,
    check_seed,
    check_start_mode,
    place_start_and_goal,
)
from mrlsp_env.maps.world import Semantic, World, occupancy_from_semantic

__all__ = [
    "LatticeCell",
    "LatticeEdge",
    "MazeConfig",
    "generate",
    "grid_shape",
    "guide_route",
    "lattice_cell_bounds",
    "lattice_cell_centre",
    "lattice_cell_of",
    "lattice_edges",
    "maze_edges",
    "opening_bounds",
]

LatticeCell = tuple[int, int]
"""``(i, j)``: lattice row and lattice column of a maze cell."""

LatticeEdge = tuple[LatticeCell, LatticeCell]
"""Two side-adjacent lattice cells, the first one above or left of the second."""


@dataclass(frozen=True)
class MazeConfig:
    """Parameters of the guided maze generator.

    The defaults reproduce the reference maze (DESIGN.md section 3): 144 x 188 cells at
    0.3 m. Use :meth:`small` for a maze of a few dozen cells for fast tests.

    Attributes:
        lattice_rows: Rows of maze cells in the lattice.
        lattice_cols: Columns of maze cells in the lattice. The lattice must hold at
            least two cells, since start and goal lie in distinct cells.
        corridor_width_cells: Side of a lattice cell's free square, and so the width of
            every corridor and opening [cells].
        wall_thickness_cells: Thickness of the walls between lattice cells and of the
            outer wall [cells].
        border_cells: Extra solid wall around the whole maze [cells]. The lattice with
            its walls spans ``6 * 14 + 7 * 8 = 140`` by ``8 * 14 + 9 * 8 = 184`` cells;
            the reference map is 144 x 188, so the default pads 2 cells of wall on
            each side to match its size (and so its cell coordinates and costs).
            May be 0.
        resolution_m: Cell size [m].
        min_route_cells: Fewest lattice cells on the route from start to goal (both
            ends included). End cells are redrawn until the route is this long; the
            default 2 accepts any two distinct cells, as the reference does.
        start_mode: ``"midpoint"`` (reference start rule, the default): robots start
            at the midpoint of the known-map shortest path from the generator's start
            to the goal, heading along it. ``"generator"``: robots start at the
            generator's start.
    """

    lattice_rows: int = 6
    lattice_cols: int = 8
    corridor_width_cells: int = 14
    wall_thickness_cells: int = 8
    border_cells: int = 2
    resolution_m: float = 0.3
    min_route_cells: int = 2
    start_mode: StartMode = "midpoint"

    def __post_init__(self) -> None:
        """Validate every field; raise ``TypeError``/``ValueError`` naming the field."""
        check_positive_int("lattice_rows", self.lattice_rows)
        check_positive_int("lattice_cols", self.lattice_cols)
        if self.lattice_rows * self.lattice_cols < 2:
            raise ValueError(
                "lattice_rows * lattice_cols must be at least 2 (start and goal need "
                f"distinct lattice cells), got {self.lattice_rows} x {self.lattice_cols}"
            )
        check_positive_int("corridor_width_cells", self.corridor_width_cells)
        check_positive_int("wall_thickness_cells", self.wall_thickness_cells)
        check_positive_int("border_cells", self.border_cells, minimum=0)
        check_positive_float("resolution_m", self.resolution_m)
        check_positive_int("min_route_cells", self.min_route_cells, minimum=2)
        if self.min_route_cells > max(self.lattice_rows, self.lattice_cols):
            raise ValueError(
                f"min_route_cells ({self.min_route_cells}) must not exceed "
                f"max(lattice_rows, lattice_cols) = {max(self.lattice_rows, self.lattice_cols)},"
                " the longest route every maze is sure to have"
            )
        check_start_mode(self.start_mode)

    @classmethod
    def small(cls, start_mode: StartMode = "midpoint") -> MazeConfig:
        """Return a 3 x 4 lattice maze of 22 x 28 cells, for fast tests.

        Routes span at least 4 lattice cells, so the midpoint start lies well outside
        the environments' goal radius.

        Args:
            start_mode: See :attr:`start_mode`.
        """
        return cls(
            lattice_rows=3,
            lattice_cols=4,
            corridor_width_cells=4,
            wall_thickness_cells=2,
            border_cells=1,
            min_route_cells=4,
            start_mode=start_mode,
        )


def _pitch(cfg: MazeConfig) -> int:
    """Grid cells from one lattice cell's first row (or column) to the next one's."""
    return cfg.corridor_width_cells + cfg.wall_thickness_cells


def _offset(cfg: MazeConfig) -> int:
    """Grid row (or column) of the first cell of lattice row (or column) 0."""
    return cfg.border_cells + cfg.wall_thickness_cells


def grid_shape(cfg: MazeConfig) -> tuple[int, int]:
    """Return ``(rows, cols)`` of the grid that ``cfg`` generates."""

    def span(n: int) -> int:
        return (
            2 * cfg.border_cells + n * cfg.corridor_width_cells + (n + 1) * cfg.wall_thickness_cells
        )

    return span(cfg.lattice_rows), span(cfg.lattice_cols)


def _check_cell(cfg: MazeConfig, i: int, j: int) -> None:
    if not (0 <= i < cfg.lattice_rows and 0 <= j < cfg.lattice_cols):
        raise IndexError(
            f"lattice cell ({i}, {j}) is outside the {cfg.lattice_rows} x "
            f"{cfg.lattice_cols} lattice"
        )


def lattice_cell_bounds(cfg: MazeConfig, i: int, j: int) -> tuple[slice, slice]:
    """Return the grid ``(rows, cols)`` slices of lattice cell ``(i, j)``'s free square.

    Raises:
        IndexError: ``(i, j)`` lies outside the lattice.
    """
    _check_cell(cfg, i, j)
    row0 = _offset(cfg) + i * _pitch(cfg)
    col0 = _offset(cfg) + j * _pitch(cfg)
    width = cfg.corridor_width_cells
    return slice(row0, row0 + width), slice(col0, col0 + width)


def lattice_cell_centre(cfg: MazeConfig, i: int, j: int) -> tuple[int, int]:
    """Return the grid ``(row, col)`` of the centre of lattice cell ``(i, j)``.

    For an even corridor width the centre falls between cells; this returns the cell
    below and right of it (offset ``corridor_width_cells // 2`` into the square).

    Raises:
        IndexError: ``(i, j)`` lies outside the lattice.
    """
    rows, cols = lattice_cell_bounds(cfg, i, j)
    half = cfg.corridor_width_cells // 2
    return rows.start + half, cols.start + half


def lattice_cell_of(cfg: MazeConfig, row: int, col: int) -> LatticeCell | None:
    """Return the lattice cell whose free square holds grid cell ``(row, col)``, or None."""
    pitch, offset = _pitch(cfg), _offset(cfg)
    i, r = divmod(row - offset, pitch)
    j, c = divmod(col - offset, pitch)
    width = cfg.corridor_width_cells
    if 0 <= i < cfg.lattice_rows and 0 <= j < cfg.lattice_cols and r < width and c < width:
        return int(i), int(j)
    return None


def opening_bounds(cfg: MazeConfig, a: LatticeCell, b: LatticeCell) -> tuple[slice, slice]:
    """Return the grid ``(rows, cols)`` slices of the wall block between adjacent cells.

    The block is ``corridor_width_cells`` across and ``wall_thickness_cells`` through;
    in a generated maze it is either all free (an opening) or all wall.

    Raises:
        IndexError: a cell lies outside the lattice.
        ValueError: ``a`` and ``b`` are not side-adjacent.
    """
    _check_cell(cfg, *a)
    _check_cell(cfg, *b)
    (i0, j0), (i1, j1) = sorted((a, b))
    rows, cols = lattice_cell_bounds(cfg, i0, j0)
    wall = cfg.wall_thickness_cells
    if (i1 - i0, j1 - j0) == (0, 1):
        return rows, slice(cols.stop, cols.stop + wall)
    if (i1 - i0, j1 - j0) == (1, 0):
        return slice(rows.stop, rows.stop + wall), cols
    raise ValueError(f"lattice cells {a} and {b} are not side-adjacent")


def lattice_edges(cfg: MazeConfig) -> list[LatticeEdge]:
    """Return every pair of side-adjacent lattice cells, in raster order.

    These are the candidate openings; a generated maze opens ``n_cells - 1`` of them.
    """
    edges: list[LatticeEdge] = []
    for i in range(cfg.lattice_rows):
        for j in range(cfg.lattice_cols):
            if j + 1 < cfg.lattice_cols:
                edges.append(((i, j), (i, j + 1)))
            if i + 1 < cfg.lattice_rows:
                edges.append(((i, j), (i + 1, j)))
    return edges


@dataclass(frozen=True)
class _Layout:
    """The lattice-level maze: open edges and the guide route, from start to goal."""

    open_edges: tuple[LatticeEdge, ...]
    route: tuple[LatticeCell, ...]


def _kruskal(cfg: MazeConfig, rng: np.random.Generator) -> tuple[LatticeEdge, ...]:
    """Randomised Kruskal: open the shuffled edges that join two different trees."""
    edges = lattice_edges(cfg)
    parent = list(range(cfg.lattice_rows * cfg.lattice_cols))

    def find(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]  # path halving keeps the trees shallow
            k = parent[k]
        return k

    opened: list[LatticeEdge] = []
    for index in rng.permutation(len(edges)):
        a, b = edges[int(index)]
        root_a = find(a[0] * cfg.lattice_cols + a[1])
        root_b = find(b[0] * cfg.lattice_cols + b[1])
        if root_a != root_b:
            parent[root_a] = root_b
            opened.append((a, b))
    # Raster order, so the result depends only on the set of openings.
    return tuple(sorted(opened))


def _tree_route(
    edges: tuple[LatticeEdge, ...], start: LatticeCell, goal: LatticeCell
) -> tuple[LatticeCell, ...]:
    """Return the unique route from ``start`` to ``goal`` in a tree, by BFS."""
    neighbours: dict[LatticeCell, list[LatticeCell]] = {}
    for a, b in edges:
        neighbours.setdefault(a, []).append(b)
        neighbours.setdefault(b, []).append(a)
    previous: dict[LatticeCell, LatticeCell | None] = {start: None}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        if cell == goal:
            break
        for nxt in neighbours.get(cell, ()):
            if nxt not in previous:
                previous[nxt] = cell
                queue.append(nxt)
    route: list[LatticeCell] = []
    node: LatticeCell | None = goal
    while node is not None:
        route.append(node)
        node = previous[node]
    return tuple(reversed(route))


def _resolve(cfg: object) -> MazeConfig:
    """Return ``cfg``, or the default config for None; reject anything else."""
    if cfg is None:
        return MazeConfig()
    if not isinstance(cfg, MazeConfig):
        raise TypeError(f"cfg must be a MazeConfig or None, got {type(cfg).__name__}")
    return cfg


def _layout(seed: int, cfg: MazeConfig) -> _Layout:
    """Draw the lattice maze and its route; the one place that consumes the rng.

    Draw order (part of the seed contract): the edge permutation, then pairs of
    distinct end cells of the route (start first) until the route holds at least
    ``min_route_cells`` cells.
    """
    rng = np.random.default_rng(seed)
    open_edges = _kruskal(cfg, rng)
    while True:
        first, second = rng.choice(cfg.lattice_rows * cfg.lattice_cols, size=2, replace=False)
        start = divmod(int(first), cfg.lattice_cols)
        goal = divmod(int(second), cfg.lattice_cols)
        route = _tree_route(open_edges, start, goal)
        # Terminates: a spanning tree of the lattice always has a route of
        # max(lattice_rows, lattice_cols) cells, which __post_init__ allows at most.
        if len(route) >= cfg.min_route_cells:
            return _Layout(open_edges=open_edges, route=route)


def maze_edges(seed: int, cfg: MazeConfig | None = None) -> tuple[LatticeEdge, ...]:
    """Return the opened lattice edges of ``generate(seed, cfg)``, in raster order.

    Recomputed from ``(seed, cfg)``; cheap (no grid is built).
    """
    return _layout(check_seed(seed), _resolve(cfg)).open_edges


def guide_route(seed: int, cfg: MazeConfig | None = None) -> tuple[LatticeCell, ...]:
    """Return the lattice cells of the guide path of ``generate(seed, cfg)``, start to goal.

    Recomputed from ``(seed, cfg)``; cheap (no grid is built).
    """
    return _layout(check_seed(seed), _resolve(cfg)).route


def _centre_line(cfg: MazeConfig, route: tuple[LatticeCell, ...]) -> np.ndarray:
    """Return the grid cells on straight segments joining the route's cell centres."""
    centres = np.array([lattice_cell_centre(cfg, i, j) for i, j in route], dtype=np.int64)
    pitch = _pitch(cfg)
    # Consecutive centres are one pitch apart along one axis: walk the pitch cells of
    # each segment, then close with the last centre.
    steps = np.arange(pitch, dtype=np.int64)[:, None]
    segments = [
        a + steps * ((b - a) // pitch) for a, b in zip(centres[:-1], centres[1:], strict=True)
    ]
    return np.concatenate([*segments, centres[-1:]], axis=0)


def generate(seed: int, cfg: MazeConfig | None = None) -> World:
    """Generate a guided maze world; a pure function of ``(seed, cfg)``.

    Args:
        seed: Non-negative integer seed of the world's single ``numpy`` generator.
        cfg: Generator parameters; ``MazeConfig()`` (the reference maze) when None.

    Returns:
        A :class:`World` of kind ``"maze"``. Its semantic grid holds
        :attr:`Semantic.MAZE_WALL` for walls, :attr:`Semantic.MAZE_FLOOR` for free
        cells off the guide path, and :attr:`Semantic.MAZE_PATH` for the lattice cells
        of the route and the openings between consecutive ones. ``guide_path`` holds
        the route's centre line: the ``(row, col)`` grid cells of the straight
        segments joining the centres of consecutive route cells, from the generator's
        start to the goal, each side-adjacent to the next. ``goal`` and
        ``generator_start`` are the centres of the route's end cells (see
        :func:`lattice_cell_centre`); the generator start heads along the path.
        ``start`` follows ``cfg.start_mode``.

    Raises:
        TypeError: ``seed`` is not an integer or ``cfg`` is not a :class:`MazeConfig`.
        ValueError: ``seed`` is negative.
    """
    seed = check_seed(seed)
    cfg = _resolve(cfg)
    layout = _layout(seed, cfg)

    semantic = np.full(grid_shape(cfg), Semantic.MAZE_WALL, dtype=np.uint8)
    for i in range(cfg.lattice_rows):
        for j in range(cfg.lattice_cols):
            semantic[lattice_cell_bounds(cfg, i, j)] = Semantic.MAZE_FLOOR
    for a, b in layout.open_edges:
        semantic[opening_bounds(cfg, a, b)] = Semantic.MAZE_FLOOR
    route = layout.route
    for i, j in route:
        semantic[lattice_cell_bounds(cfg, i, j)] = Semantic.MAZE_PATH
    for a, b in zip(route[:-1], route[1:], strict=True):
        semantic[opening_bounds(cfg, a, b)] = Semantic.MAZE_PATH
    occupancy = occupancy_from_semantic(semantic)

    guide_path = _centre_line(cfg, route)
    res = cfg.resolution_m
    start_cell = (int(guide_path[0, 0]), int(guide_path[0, 1]))
    goal_cell = (int(guide_path[-1, 0]), int(guide_path[-1, 1]))
    d_row, d_col = (int(v) for v in guide_path[1] - guide_path[0])
    start, goal, generator_start = place_start_and_goal(
        occupancy, start_cell, math.atan2(d_row, d_col), goal_cell, res, cfg.start_mode
    )

    return World(
        kind="maze",
        seed=seed,
        occupancy=occupancy,
        semantic=semantic,
        resolution_m=res,
        start=start,
        goal=goal,
        generator_start=generator_start,
        params=cfg,
        guide_path=guide_path,
    )
