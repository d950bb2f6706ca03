"""Grid toolkit: distance fields, shortest paths, inflation and connected components.

Thin, validated wrappers over the Rust core (``mrlsp_env._core``). Grids are indexed
``[row, col]``; distances are path lengths in cells on the 8-connected grid, where a
step to a side neighbour costs 1 and a diagonal step costs ``sqrt(2)`` (multiply by
the world's ``resolution_m`` for metres). Unreachable cells are ``inf``.

A diagonal step is allowed whenever both its end cells are traversable, as in
scikit-image's ``MCP_Geometric`` that the authors' code used.

Example:
    >>> import numpy as np
    >>> from mrlsp_env import grid
    >>> free = np.ones((3, 4), dtype=bool)
    >>> float(grid.distance_field(free, [(0, 0)])[2, 3])  # two diagonals and one side step
    3.8284271247461903
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from mrlsp_env import _core
from mrlsp_env.checks import cell_array

__all__ = ["connected_components", "distance_field", "distances_at", "inflate", "shortest_path"]


def _as_mask(name: str, array: np.ndarray) -> np.ndarray:
    """Return ``array`` as a C-contiguous ``uint8`` view of a 2-D boolean grid."""
    array = np.asarray(array)
    if array.dtype != np.bool_:
        raise TypeError(
            f"{name} must be a boolean array (dtype bool), got dtype {array.dtype}; "
            f"convert with e.g. `{name} == 0` or `.astype(bool)`"
        )
    if array.ndim != 2:
        raise ValueError(f"{name} must be 2-D [rows, cols], got shape {array.shape}")
    return np.ascontiguousarray(array).view(np.uint8)


def distance_field(
    traversable: np.ndarray, sources: Iterable[Sequence[int]] | np.ndarray
) -> np.ndarray:
    """Return the exact 8-connected path length [cells] from the nearest source to every cell.

    Args:
        traversable: ``bool[rows, cols]``, True where a path may pass.
        sources: One or many ``(row, col)`` cells. Sources are at distance 0 even when
            they are not traversable themselves; paths leave them into traversable cells.

    Returns:
        ``float64[rows, cols]``; ``inf`` where no path exists (including every
        non-traversable cell that is not a source).

    Raises:
        TypeError: ``traversable`` is not boolean or ``sources`` are not integers.
        ValueError: wrong shapes, or no sources.
        IndexError: a source lies outside the grid.
    """
    mask = _as_mask("traversable", traversable)
    cells = cell_array("sources", sources)
    return _core.distance_field(mask, cells)


def distances_at(
    traversable: np.ndarray,
    sources: Iterable[Sequence[int]] | np.ndarray,
    targets: Iterable[Sequence[int]] | np.ndarray,
) -> np.ndarray:
    """Return :func:`distance_field`'s values at ``targets`` only, usually much sooner.

    The search stops as soon as every target's distance is final, so targets near the
    sources cost a small part of a whole field; the values are bit for bit those of
    the whole field. An unreachable target makes it search all it can reach.

    Args:
        traversable: ``bool[rows, cols]``, True where a path may pass.
        sources: One or many ``(row, col)`` cells, as for :func:`distance_field`.
        targets: Zero or more ``(row, col)`` cells (repeats allowed).

    Returns:
        ``float64[k]``, one distance per target, ``inf`` where no path exists.

    Raises:
        TypeError: ``traversable`` is not boolean or the cells are not integers.
        ValueError: wrong shapes, or no sources.
        IndexError: a source or target lies outside the grid.
    """
    mask = _as_mask("traversable", traversable)
    cells = cell_array("sources", sources)
    wanted = cell_array("targets", targets)
    return _core.distances_at(mask, cells, wanted)


def shortest_path(distances: np.ndarray, target: Sequence[int]) -> np.ndarray:
    """Return a shortest path that ends at ``target``, read off a distance field.

    Args:
        distances: ``float64[rows, cols]`` from :func:`distance_field`.
        target: ``(row, col)`` where the path ends.

    Returns:
        ``int64[k, 2]`` cells ``(row, col)`` from a source (distance 0) to ``target``,
        each 8-adjacent to the next. The path's length equals ``distances[target]``.

    Raises:
        ValueError: ``target`` is unreachable (``inf``) or ``distances`` is malformed.
        IndexError: ``target`` lies outside the grid.
    """
    dist = np.asarray(distances)
    if dist.dtype != np.float64:
        raise TypeError(f"distances must be float64 (from distance_field), got dtype {dist.dtype}")
    if dist.ndim != 2:
        raise ValueError(f"distances must be 2-D [rows, cols], got shape {dist.shape}")
    cell = cell_array("target", [target])
    return _core.shortest_path(np.ascontiguousarray(dist), int(cell[0, 0]), int(cell[0, 1]))


def inflate(occupied: np.ndarray, radius_cells: float) -> np.ndarray:
    """Return ``occupied`` grown by a disc: every cell within ``radius_cells`` of an occupied one.

    Distances between cells are Euclidean between cell centres.

    Args:
        occupied: ``bool[rows, cols]``.
        radius_cells: Inflation radius [cells], finite and non-negative.

    Returns:
        ``bool[rows, cols]``.
    """
    mask = _as_mask("occupied", occupied)
    radius = float(radius_cells)
    return _core.inflate(mask, radius).view(np.bool_)


def connected_components(mask: np.ndarray, connectivity: int = 8) -> tuple[np.ndarray, int]:
    """Label the connected components of the True cells of ``mask``.

    Args:
        mask: ``bool[rows, cols]``.
        connectivity: 4 (side neighbours) or 8 (side and diagonal neighbours).

    Returns:
        ``(labels, count)``: ``int32[rows, cols]`` with 0 for False cells and
        ``1..count`` for the components, numbered in the raster order of their
        first cell (as ``scipy.ndimage.label``).
    """
    array = _as_mask("mask", mask)
    return _core.connected_components(array, int(connectivity))
