"""Subgoals: the frontiers of a partially known map and the distances the planners need.

DESIGN.md section 5, after the Learning over Subgoals Planner (Stein et al., CoRL 2018)
and MR-LSP (Khanal and Stein, ICRA 2023). Thin, validated wrappers over the Rust core
(``mrlsp_env._core``).

A known map is ``int8[rows, cols]`` indexed ``[row, col]``: -1 unknown, 0 free,
1 occupied. A *frontier cell* is an unknown cell with a free 8-neighbour; a *frontier*
is an 8-connected component of frontier cells. Frontiers are listed in the raster order
of their first cell, so the same map always gives the same list.

Distances are path lengths in cells on the 8-connected grid (a side step costs 1, a
diagonal step ``sqrt(2)``; multiply by the world's ``resolution_m`` for metres), ``inf``
where no path exists. A path may leave its start cell whatever that cell holds; every
later cell must be traversable, where what is traversable depends on the distance (see
:func:`subgoal_distances`).

Example:
    >>> import numpy as np
    >>> from mrlsp_env import subgoals
    >>> known = np.full((3, 7), -1, dtype=np.int8)
    >>> known[1] = [1, 0, 0, 0, 0, 0, 1]  # a corridor, unknown above and below
    >>> frontiers = subgoals.extract_frontiers(known)
    >>> [f.point for f in frontiers]
    [(0, 3), (2, 3)]
    >>> d = subgoals.subgoal_distances(known, [(1, 3)], frontiers, (1, 5))
    >>> d.robot_to_frontier.tolist(), d.robot_to_goal.tolist()
    ([[1.0, 1.0]], [2.0])
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from mrlsp_env import _core, grid
from mrlsp_env.checks import ArgumentTypeError, cell_array, int8_grid

__all__ = [
    "Frontier",
    "FrontierTracker",
    "GoalField",
    "SubgoalDistances",
    "extract_frontiers",
    "frontier_mask",
    "subgoal_distances",
]


@dataclasses.dataclass(frozen=True, eq=False)
class Frontier:
    """One frontier (subgoal): a connected set of unknown cells that border free space.

    Frontiers compare by identity (they hold an array); compare ``id`` or ``cells``.

    Attributes:
        id: Integer identity: its index in :func:`extract_frontiers`, or the stable id
            given by a :class:`FrontierTracker`.
        cells: ``int64[k, 2]`` read-only ``(row, col)`` cells in raster order, ``k >= 1``.
        centroid: Mean ``(row, col)`` of the cells [cells].
        point: The ``(row, col)`` cell nearest the centroid (Euclidean; ties go to the
            first in raster order): where distances to the frontier are measured.
    """

    id: int
    cells: np.ndarray
    centroid: tuple[float, float]
    point: tuple[int, int]


@dataclasses.dataclass(frozen=True, eq=False)
class SubgoalDistances:
    """Distances [cells] between ``n`` robots, ``m`` frontiers and the goal; ``inf`` if unreachable.

    Attributes:
        robot_to_frontier: ``float64[n, m]``, robot -> frontier point through known
            free cells and frontier cells.
        frontier_to_goal: ``float64[m]``, goal -> frontier point through unknown cells
            only; ``None`` unless asked for.
        frontier_to_frontier: ``float64[m, m]``, symmetric with a zero diagonal, between
            frontier points through known free cells and frontier cells; ``None``
            unless asked for.
        robot_to_goal: ``float64[n]``, robot -> goal through every cell not known
            occupied (the optimistic distance); ``None`` unless asked for.
    """

    robot_to_frontier: np.ndarray
    frontier_to_goal: np.ndarray | None
    frontier_to_frontier: np.ndarray | None
    robot_to_goal: np.ndarray | None


def _one_cell(name: str, cell: Any) -> tuple[int, int]:
    """Return ``cell`` as one integer ``(row, col)``."""
    if not isinstance(cell, Sequence | np.ndarray) or len(cell) != 2:
        raise ValueError(f"{name} must be one (row, col) cell, got {cell!r}")
    row, col = cell
    for value in (row, col):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            raise ArgumentTypeError(f"{name} must hold integers (row, col), got {cell!r}")
    return int(row), int(col)


def frontier_mask(known: np.ndarray) -> np.ndarray:
    """Return where the frontier cells are: unknown cells with a free 8-neighbour.

    Args:
        known: ``int8[rows, cols]`` known map, -1 unknown, 0 free, 1 occupied.

    Returns:
        ``bool[rows, cols]``, True on frontier cells.

    Raises:
        TypeError: ``known`` is not ``int8``.
        ValueError: ``known`` is not 2-D or holds a value other than -1, 0 or 1.
    """
    return _core.frontier_mask(int8_grid("known", known)).view(np.bool_)


def extract_frontiers(
    known: np.ndarray, inflation_radius: float = 0.0, group_radius: float | None = None
) -> list[Frontier]:
    """Return the frontiers of ``known`` in the raster order of their first cell.

    Args:
        known: ``int8[rows, cols]`` known map, -1 unknown, 0 free, 1 occupied.
        inflation_radius: ``0`` (default): the frontiers of the module docstring.
            ``> 0`` [cells]: the frontiers the reference planners use (RAIL-group
            ``lsp.core.get_frontiers`` on the inflated grid, with
            ``frontier_grouping_inflation_radius`` equal to the inflation radius, as in
            its MR-LSP scripts): every cell within this distance of a known obstacle
            counts as an obstacle, so the one- and two-cell gaps the laser leaves
            between its hits on a wall seen at a grazing angle make no frontier, and
            frontier cells closer than about twice ``group_radius`` form one frontier.
        group_radius: With ``inflation_radius > 0``: the grouping radius [cells];
            ``None`` (default): the inflation radius, as the reference; ``0``: no
            grouping (the 8-connected components of the inflated map's frontier cells).

    Returns:
        The frontiers, with ``id`` equal to their index in the list.

    Raises:
        TypeError: ``known`` is not ``int8``.
        ValueError: ``known`` is not 2-D or holds a value other than -1, 0 or 1, or
            ``inflation_radius`` or ``group_radius`` is negative or not finite.
    """
    known = int8_grid("known", known)
    radius = _radius(inflation_radius)
    group = radius if group_radius is None else _radius(group_radius, "group_radius")
    if radius > 0.0:
        known = _grown_obstacles(known, radius)
        if group > 0.0:
            return _grouped_frontiers(known, group)
    cells, offsets, centroids, points = _core.extract_frontiers(known)
    cells.setflags(write=False)
    return [
        Frontier(
            id=k,
            cells=cells[offsets[k] : offsets[k + 1]],
            centroid=(float(centroids[k, 0]), float(centroids[k, 1])),
            point=(int(points[k, 0]), int(points[k, 1])),
        )
        for k in range(len(points))
    ]


def _radius(value: Any, name: str = "inflation_radius") -> float:
    """``value`` as a finite, non-negative radius [cells]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentTypeError(f"{name} must be a number of cells, got {value!r}")
    radius = float(value)
    if not np.isfinite(radius) or radius < 0.0:
        raise ValueError(f"{name} must be finite and >= 0 [cells], got {value!r}")
    return radius


def _grown_obstacles(known: np.ndarray, radius: float) -> np.ndarray:
    """A copy of ``known`` where every cell within ``radius`` of an obstacle is one."""
    grown = known.copy()
    grown[grid.inflate(known == 1, radius)] = 1
    return grown


def _grouped_frontiers(known: np.ndarray, group: float) -> list[Frontier]:
    """The frontiers of ``known``, frontier cells within ``group`` of each other grouped."""
    mask = frontier_mask(known)
    labels, _ = grid.connected_components(grid.inflate(mask, group), 8)
    rows, cols = np.nonzero(mask)  # raster order
    group = labels[rows, cols]
    # Groups in the raster order of their first frontier cell, cells in raster order.
    _, first, inverse = np.unique(group, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    key = rank[inverse]
    order = np.argsort(key, kind="stable")
    all_cells = np.stack([rows[order], cols[order]], axis=1).astype(np.int64)
    all_cells.setflags(write=False)
    ends = np.cumsum(np.bincount(key, minlength=len(first)))
    frontiers = []
    for k, end in enumerate(ends):
        cells = all_cells[(ends[k - 1] if k else 0) : end]
        centroid = cells.mean(axis=0)
        nearest = int(np.argmin(((cells - centroid) ** 2).sum(axis=1)))  # first on ties
        frontiers.append(
            Frontier(
                id=k,
                cells=cells,
                centroid=(float(centroid[0]), float(centroid[1])),
                point=(int(cells[nearest, 0]), int(cells[nearest, 1])),
            )
        )
    return frontiers


class FrontierTracker:
    """Frontiers with stable ids across map updates.

    A frontier keeps its ``id`` while its cell set is the same as in the previous
    update; a new or changed cell set gets the next id of a counter that starts at 0.
    Ids depend only on the sequence of maps (new ones are given in list order).

    Args:
        inflation_radius: The frontiers' ``inflation_radius`` (:func:`extract_frontiers`).
        group_radius: Their ``group_radius``.

    Example:
        >>> import numpy as np
        >>> known = np.full((3, 9), -1, dtype=np.int8)
        >>> known[1] = [1, 0, 0, 0, 0, 0, 0, 0, 1]
        >>> tracker = FrontierTracker()
        >>> [f.id for f in tracker.update(known)]
        [0, 1]
        >>> known[0, 8] = 0  # the top frontier changes, the bottom one does not
        >>> [f.id for f in tracker.update(known)]
        [2, 1]
    """

    def __init__(self, inflation_radius: float = 0.0, group_radius: float | None = None) -> None:
        """Start with no frontiers and the id counter at 0."""
        self.inflation_radius = _radius(inflation_radius)
        self.group_radius = None if group_radius is None else _radius(group_radius, "group_radius")
        self._ids: dict[bytes, int] = {}
        self._next_id = 0

    @property
    def next_id(self) -> int:
        """The id the next new frontier will get."""
        return self._next_id

    def update(self, known: np.ndarray, inflation_radius: float | None = None) -> list[Frontier]:
        """Return the frontiers of ``known``, in raster order, with stable ids.

        Args:
            known: ``int8[rows, cols]`` known map, -1 unknown, 0 free, 1 occupied.
            inflation_radius: The frontiers' radius this time (``None``: the tracker's).
                Ids stay unique; a cell set keeps its id from the previous update only.

        Returns:
            The frontiers; ``id`` is kept from the previous update for each unchanged
            cell set and is new otherwise.

        Raises:
            TypeError: ``known`` is not ``int8``.
            ValueError: ``known`` is not 2-D or holds a value other than -1, 0 or 1.
        """
        radius = self.inflation_radius if inflation_radius is None else inflation_radius
        frontiers = extract_frontiers(known, radius, self.group_radius)
        ids: dict[bytes, int] = {}
        tracked = []
        for frontier in frontiers:
            # Cells are int64 in raster order, so their bytes identify the set exactly.
            key = frontier.cells.tobytes()
            frontier_id = self._ids.get(key)
            if frontier_id is None:
                frontier_id = self._next_id
                self._next_id += 1
            ids[key] = frontier_id
            tracked.append(dataclasses.replace(frontier, id=frontier_id))
        self._ids = ids
        return tracked


def _frontier_points(frontiers: Iterable[Frontier]) -> tuple[list[Frontier], np.ndarray]:
    """The frontiers as a list and ``int64[m, 2]`` of their points; refuses non-frontiers."""
    frontiers = list(frontiers)
    for k, frontier in enumerate(frontiers):
        if not isinstance(frontier, Frontier):
            raise TypeError(f"frontiers[{k}] must be a Frontier, got {type(frontier).__name__}")
    return frontiers, cell_array("frontiers (points)", [f.point for f in frontiers])


def subgoal_distances(
    known: np.ndarray,
    robot_cells: Iterable[Sequence[int]] | np.ndarray,
    frontiers: Sequence[Frontier],
    goal_cell: Sequence[int],
    *,
    between_frontiers: bool = False,
    robots_to_goal: bool = True,
    frontiers_to_goal: bool = True,
) -> SubgoalDistances:
    """Return every distance [cells] between robots, frontiers and the goal, in one call.

    Paths are 8-connected (side step 1, diagonal step ``sqrt(2)``) and may leave their
    start cell whatever it holds; all later cells must be traversable:

    - ``robot_to_frontier[i, j]``: robot ``i`` -> the point of frontier ``j`` through
      known free cells and the cells of the given frontiers (of any of them);
    - ``frontier_to_goal[j]``: the goal -> the point of frontier ``j`` through unknown
      cells only (known free cells are blocked; the goal may itself be known);
    - ``frontier_to_frontier[j, k]``: between frontier points through known free cells
      and frontier cells, as for the robots;
    - ``robot_to_goal[i]``: robot ``i`` -> the goal through every cell that is not known
      occupied (unknown space assumed free), unless ``robots_to_goal`` is False.

    The work (``n + 2`` distance fields, one fewer without ``robots_to_goal`` and one
    fewer without ``frontiers_to_goal``, plus ``m - 1`` for ``frontier_to_frontier``)
    runs in Rust without the GIL; each search stops once the distances it gives are final.

    Args:
        known: ``int8[rows, cols]`` known map, -1 unknown, 0 free, 1 occupied.
        robot_cells: ``n`` integer ``(row, col)`` robot cells.
        frontiers: ``m`` frontiers of ``known``, e.g. from :func:`extract_frontiers` or
            :meth:`FrontierTracker.update`; their order is the order of the results.
        goal_cell: Integer ``(row, col)`` of the goal.
        between_frontiers: Also compute ``frontier_to_frontier`` (``m - 1`` more
            fields; only the learned planners need it).
        robots_to_goal: Compute ``robot_to_goal`` (one field). The planners pass
            False: none of them reads it, and its search through all of the space not
            known occupied is a third of the call's time in a partly explored office.
        frontiers_to_goal: Compute ``frontier_to_goal`` (one field, through the unknown
            space, often the largest search of the call). The learned planners pass False
            for the distances between the subgoals they keep, whose distances to the goal
            they already have.

    Returns:
        The distances; ``frontier_to_frontier`` is None unless ``between_frontiers``,
        ``robot_to_goal`` None unless ``robots_to_goal``, ``frontier_to_goal`` None
        unless ``frontiers_to_goal``.

    Raises:
        TypeError: wrong dtypes, or ``frontiers`` holds something other than
            :class:`Frontier`.
        ValueError: wrong shapes, or ``known`` holds a value other than -1, 0 or 1.
        IndexError: a robot, frontier or goal cell lies outside the grid.
    """
    grid = int8_grid("known", known)
    robots = cell_array("robot_cells", robot_cells)
    goal = _one_cell("goal_cell", goal_cell)
    frontiers, points = _frontier_points(frontiers)
    cells = cell_array(
        "frontiers (cells)",
        np.concatenate([cell_array("frontiers (cells)", f.cells) for f in frontiers])
        if frontiers
        else np.zeros((0, 2), dtype=np.int64),
    )
    robot_to_frontier, frontier_to_goal, frontier_to_frontier, robot_to_goal = (
        _core.subgoal_distances(
            grid,
            robots,
            points,
            cells,
            goal,
            bool(between_frontiers),
            bool(robots_to_goal),
            bool(frontiers_to_goal),
        )
    )
    return SubgoalDistances(
        robot_to_frontier=robot_to_frontier,
        frontier_to_goal=frontier_to_goal,
        frontier_to_frontier=frontier_to_frontier,
        robot_to_goal=robot_to_goal,
    )


class GoalField:
    """The frontiers' distances to the goal through unknown space, kept between steps.

    :func:`subgoal_distances` searches its ``frontier_to_goal`` field (from the goal
    through unknown cells, stopped once the frontier points are settled) afresh on every
    call, though between two steps of an episode only the cells just seen leave unknown
    space; that search was about a quarter of a learned planner's step in the office. A
    ``GoalField`` keeps the search: the cells it has settled, each with its parent on
    its shortest path, and the cells it has reached. On the next call it forgets the
    cells whose path ran through a cell that became known, reaches them again from
    their settled neighbours, and searches on only until this call's frontier points are
    settled. The distances are bit for bit :func:`subgoal_distances`'
    ``frontier_to_goal`` (the Rust core's tests check it on random grids shrinking step
    by step, and this package's on office explorations). A new goal or grid shape, a
    cell that turned unknown again, or a forgetting of most of the field (cells seen near
    the goal) starts the search over; a frontier point walled into a small pocket of
    unknown space is given up at once, as the one-off search gives it up. One planner
    episode should hold one ``GoalField``.

    Example:
        >>> import numpy as np
        >>> known = np.full((3, 7), -1, dtype=np.int8)
        >>> known[1] = [1, 0, 0, 0, 0, 0, 1]
        >>> field = GoalField()
        >>> field.frontier_to_goal(known, extract_frontiers(known), (1, 5)).tolist()
        [2.414213562373095, 2.414213562373095]
        >>> field.last_update
        'full'
    """

    def __init__(self) -> None:
        """An empty field; the first call starts the search."""
        self._field = _core.GoalField()

    def frontier_to_goal(
        self, known: np.ndarray, frontiers: Sequence[Frontier], goal_cell: Sequence[int]
    ) -> np.ndarray:
        """``float64[m]``: goal -> each frontier's point through unknown cells only.

        Arguments, errors and values as :func:`subgoal_distances` (its
        ``frontier_to_goal``); after an error the kept search is unchanged.
        """
        grid = int8_grid("known", known)
        goal = _one_cell("goal_cell", goal_cell)
        _, points = _frontier_points(frontiers)
        return self._field.distances(grid, goal, points)

    @property
    def last_update(self) -> str | None:
        """How the last call changed the kept search.

        ``"full"`` (started over), ``"partial"``, ``"unchanged"``, or ``None`` before the
        first call.
        """
        return self._field.last_update

    @property
    def last_forgotten(self) -> int:
        """Reached cells the last call forgot, their paths gone (0 unless ``"partial"``)."""
        return int(self._field.last_forgotten)
