"""Reference implementations that the Rust core is checked and timed against.

``distance_field_scipy`` builds the 8-connected grid graph explicitly and runs
``scipy.sparse.csgraph.dijkstra`` on it: slow, but obviously the same definition as
:func:`mrlsp_env.grid.distance_field` (side step 1, diagonal ``sqrt(2)``, a step may
enter only traversable cells, sources start at 0).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
from scipy.sparse.csgraph import dijkstra

_OFFSETS = [(-1, 0), (0, -1), (0, 1), (1, 0), (-1, -1), (-1, 1), (1, -1), (1, 1)]


def grid_graph(traversable: np.ndarray, sources: np.ndarray) -> scipy.sparse.csr_matrix:
    """Return the directed 8-connected graph of the grid as a sparse matrix [cells].

    An edge ``u -> v`` exists between neighbouring cells when ``v`` is traversable and
    ``u`` is traversable or a source.
    """
    rows, cols = traversable.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    may_leave = traversable.copy()
    may_leave[sources[:, 0], sources[:, 1]] = True
    heads, tails, weights = [], [], []
    for d_row, d_col in _OFFSETS:
        r0, r1 = max(0, -d_row), rows - max(0, d_row)
        c0, c1 = max(0, -d_col), cols - max(0, d_col)
        src = index[r0:r1, c0:c1]
        dst = index[r0 + d_row : r1 + d_row, c0 + d_col : c1 + d_col]
        ok = may_leave[r0:r1, c0:c1] & traversable[r0 + d_row : r1 + d_row, c0 + d_col : c1 + d_col]
        heads.append(src[ok])
        tails.append(dst[ok])
        weights.append(np.full(int(ok.sum()), np.sqrt(2.0) if d_row and d_col else 1.0))
    return scipy.sparse.csr_matrix(
        (np.concatenate(weights), (np.concatenate(heads), np.concatenate(tails))),
        shape=(rows * cols, rows * cols),
    )


def distance_field_scipy(traversable: np.ndarray, sources: np.ndarray) -> np.ndarray:
    """Distances [cells] from the nearest source by ``scipy.sparse.csgraph.dijkstra``."""
    traversable = np.asarray(traversable, dtype=bool)
    sources = np.asarray(sources, dtype=np.int64).reshape(-1, 2)
    graph = grid_graph(traversable, sources)
    flat = sources[:, 0] * traversable.shape[1] + sources[:, 1]
    dist = dijkstra(graph, directed=True, indices=flat, min_only=True)
    return dist.reshape(traversable.shape)
