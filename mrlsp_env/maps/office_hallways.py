"""Stage 1 of the office generator (:mod:`mrlsp_env.maps.office`): the hallway network.

:func:`_hallways` grows the straight one-cell centrelines (as the reference's
``generate_random_lines``); :class:`_Hallway` is one of them, with the along/across
coordinates the later stages place rooms and doors in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mrlsp_env.maps.office_config import OfficeConfig

Rect = tuple[int, int, int, int]
"""``(row0, row1, col0, col1)``: a half-open block of grid cells."""


@dataclass(frozen=True)
class _Hallway:
    """A hallway's one-cell centreline.

    Attributes:
        horizontal: True for a line along a row, False for one along a column.
        fixed: Row (horizontal) or column (vertical) of the line.
        lo: First cell along the line (column or row).
        hi: Last cell along the line, inclusive.
    """

    horizontal: bool
    fixed: int
    lo: int
    hi: int

    def box(self) -> tuple[int, int, int, int]:
        """Return the line's cells as inclusive ``(row0, row1, col0, col1)``."""
        if self.horizontal:
            return self.fixed, self.fixed, self.lo, self.hi
        return self.lo, self.hi, self.fixed, self.fixed

    def rect(self, along0: int, along1: int, across0: int, across1: int) -> Rect:
        """Return the grid rect of a block given along and across the hallway."""
        if self.horizontal:
            return across0, across1, along0, along1
        return along0, along1, across0, across1


def _touches(a: _Hallway, b: _Hallway) -> bool:
    """Whether two lines' cells touch or cross (8-connected: Chebyshev gap at most 1)."""
    ar0, ar1, ac0, ac1 = a.box()
    br0, br1, bc0, bc1 = b.box()
    return max(0, ar0 - br1, br0 - ar1) <= 1 and max(0, ac0 - bc1, bc0 - ac1) <= 1


def _hallways(rng: np.random.Generator, cfg: OfficeConfig) -> list[_Hallway]:
    """Grow the hallway centrelines (stage 1 of the module docstring)."""
    spacing = cfg.min_hallway_spacing_cells
    low = cfg.boundary_margin_cells + 1
    row_end, col_end = (
        cfg.rows - cfg.boundary_margin_cells - 1,
        cfg.cols - cfg.boundary_margin_cells - 1,
    )
    # Rows barred to horizontal lines and columns barred to vertical lines.
    barred_rows: set[int] = set()
    barred_cols: set[int] = set()
    accepted: list[_Hallway] = []
    for _ in range(cfg.hallway_tries):
        if len(accepted) >= cfg.max_hallways:
            break
        row = int(rng.integers(low, row_end))
        col = int(rng.integers(low, col_end))
        # Room to grow towards each boundary: down, up, left, right.
        room = (row_end - row, row - low + 1, col - low + 1, col_end - col)
        for direction in sorted(range(4), key=lambda d: -room[d]):
            vertical = direction < 2
            if (col in barred_cols) if vertical else (row in barred_rows):
                continue
            if direction == 0:
                cand = _Hallway(False, col, row, row_end)
            elif direction == 1:
                cand = _Hallway(False, col, low, row)
            elif direction == 2:
                cand = _Hallway(True, row, low, col)
            else:
                cand = _Hallway(True, row, col, col_end)
            # The lines must stay one 8-connected network.
            if accepted and not any(_touches(cand, other) for other in accepted):
                continue
            accepted.append(cand)
            if vertical:
                barred_cols.update(range(max(col - spacing, low), min(col + spacing + 1, col_end)))
                behind = (
                    range(max(row - spacing, low), row)
                    if direction == 0
                    else range(row, min(row + spacing, row_end))
                )
                barred_rows.update(behind)
            else:
                barred_rows.update(range(max(row - spacing, low), min(row + spacing + 1, row_end)))
                behind = (
                    range(col, min(col + spacing, col_end))
                    if direction == 2
                    else range(max(col - spacing, low), col)
                )
                barred_cols.update(behind)
            break
    return accepted
