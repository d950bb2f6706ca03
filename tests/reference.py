"""Slow, obviously-correct pure-Python references for the grid toolkit."""

from __future__ import annotations

import heapq
import math
from collections import deque

import numpy as np

SIDE = [(-1, 0), (0, -1), (0, 1), (1, 0)]
DIAGONAL = [(-1, -1), (-1, 1), (1, -1), (1, 1)]


def dijkstra(traversable: np.ndarray, sources: list[tuple[int, int]]) -> np.ndarray:
    """Textbook Dijkstra over the 8-connected grid with a heap of (distance, cell)."""
    rows, cols = traversable.shape
    dist = np.full((rows, cols), math.inf)
    heap = []
    for cell in sources:
        dist[cell] = 0.0
        heap.append((0.0, cell))
    heapq.heapify(heap)
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if d > dist[r, c]:
            continue
        for (dr, dc), step in [(o, 1.0) for o in SIDE] + [(o, math.sqrt(2)) for o in DIAGONAL]:
            nr, nc = r + dr, c + dc
            if (
                0 <= nr < rows
                and 0 <= nc < cols
                and traversable[nr, nc]
                and d + step < dist[nr, nc]
            ):
                dist[nr, nc] = d + step
                heapq.heappush(heap, (d + step, (nr, nc)))
    return dist


def inflate(occupied: np.ndarray, radius: float) -> np.ndarray:
    """Every cell with an occupied cell within Euclidean ``radius``, by brute force."""
    rows, cols = occupied.shape
    out = np.zeros_like(occupied, dtype=bool)
    cells = np.argwhere(occupied)
    for r in range(rows):
        for c in range(cols):
            if len(cells) and (((cells - (r, c)) ** 2).sum(axis=1) <= radius * radius).any():
                out[r, c] = True
    return out


def components(mask: np.ndarray, connectivity: int) -> tuple[np.ndarray, int]:
    """Flood fill in raster order of first cells."""
    offsets = SIDE + (DIAGONAL if connectivity == 8 else [])
    rows, cols = mask.shape
    labels = np.zeros((rows, cols), dtype=np.int32)
    count = 0
    for r in range(rows):
        for c in range(cols):
            if mask[r, c] and not labels[r, c]:
                count += 1
                labels[r, c] = count
                queue = deque([(r, c)])
                while queue:
                    qr, qc = queue.popleft()
                    for dr, dc in offsets:
                        nr, nc = qr + dr, qc + dc
                        if (
                            0 <= nr < rows
                            and 0 <= nc < cols
                            and mask[nr, nc]
                            and not labels[nr, nc]
                        ):
                            labels[nr, nc] = count
                            queue.append((nr, nc))
    return labels, count
