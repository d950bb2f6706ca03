"""Argument checks shared by the wrappers of the Rust core (grid, sensing, subgoals)."""

from __future__ import annotations

from typing import Any

import numpy as np


def int8_grid(name: str, grid: Any) -> np.ndarray:
    """Return ``grid`` as a C-contiguous ``int8[rows, cols]`` array, or raise naming it."""
    array = np.asarray(grid)
    if array.dtype != np.int8:
        raise TypeError(
            f"{name} must be an int8 array (-1 unknown, 0 free, 1 occupied), got dtype "
            f"{array.dtype}; convert with `{name}.astype(np.int8)`"
        )
    if array.ndim != 2:
        raise ValueError(f"{name} must be 2-D [rows, cols], got shape {array.shape}")
    return np.ascontiguousarray(array)


def cell_array(name: str, cells: Any) -> np.ndarray:
    """Return ``cells`` as a C-contiguous ``int64[k, 2]`` array of ``(row, col)``.

    One ``(row, col)`` pair is accepted as a list of one cell.
    """
    array = np.asarray(cells)
    if array.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if array.ndim == 1 and array.shape[0] == 2:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name} must be a list of (row, col) cells, got shape {array.shape}")
    if array.dtype.kind not in "iu":
        raise TypeError(f"{name} must hold integer (row, col) cells, got dtype {array.dtype}")
    return np.ascontiguousarray(array, dtype=np.int64)
