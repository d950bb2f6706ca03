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


#: Tries drawn at once, first and at most: the points of a block are drawn in one call
#: and screened together. Blocks double, since a network that fills up does so early.
_FIRST_BLOCK, _LAST_BLOCK = 16, 4096


def _draw_points(
    rng: np.random.Generator, n: int, low: int, row_end: int, col_end: int
) -> tuple[np.ndarray, np.ndarray]:
    """Draw ``n`` tries' ``(row, col)`` as ``n`` pairs of scalar ``rng.integers`` calls would.

    One broadcast call draws, element by element, exactly what the scalar calls
    ``rng.integers(low, row_end)``, ``rng.integers(low, col_end)``, ... draw, and leaves
    the generator in the same state (``tests/test_office_hallways.py`` checks both).
    """
    highs = np.tile(np.array([row_end, col_end], dtype=np.int64), n)
    points = rng.integers(np.full(2 * n, low, dtype=np.int64), highs)
    return points[0::2], points[1::2]


def _touch_masks(
    line: _Hallway, ends: tuple[int, int, int], rows: int, cols: int
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per direction, which rows and which columns a try's line touches ``line`` from.

    A try at ``(row, col)`` grows, in each direction, a line whose row span depends only
    on ``row`` and whose column span only on ``col`` (see :func:`_line`), so the test of
    :func:`_touches` splits into a row part and a column part: the line of direction
    ``d`` touches ``line`` when ``masks[d][0][row] & masks[d][1][col]``.
    """
    low, row_end, col_end = ends
    br0, br1, bc0, bc1 = line.box()
    r, c = np.arange(rows), np.arange(cols)

    def near(a0, a1, b0, b1):
        return (a0 - b1 <= 1) & (b0 - a1 <= 1)

    return [
        (near(r, row_end, br0, br1), near(c, c, bc0, bc1)),  # down
        (near(low, r, br0, br1), near(c, c, bc0, bc1)),  # up
        (near(r, r, br0, br1), near(low, c, bc0, bc1)),  # left
        (near(r, r, br0, br1), near(c, col_end, bc0, bc1)),  # right
    ]


def _acceptable(
    rows: np.ndarray,
    cols: np.ndarray,
    masks: list[list[tuple[np.ndarray, np.ndarray]]],
    barred_rows: np.ndarray,
    barred_cols: np.ndarray,
) -> np.ndarray:
    """Which tries have a direction the rule of :func:`_direction` accepts.

    ``masks`` holds :func:`_touch_masks` of every accepted line (none: the first line
    only needs a direction that is not barred).
    """
    vertical_ok = ~barred_cols[cols]
    horizontal_ok = ~barred_rows[rows]
    if not masks:
        return vertical_ok | horizontal_ok
    found = np.zeros(len(rows), dtype=bool)
    for direction in range(4):
        touches = np.zeros(len(rows), dtype=bool)
        for line_masks in masks:
            row_mask, col_mask = line_masks[direction]
            touches |= row_mask[rows] & col_mask[cols]
        found |= touches & (vertical_ok if direction < 2 else horizontal_ok)
    return found


def _hallways(rng: np.random.Generator, cfg: OfficeConfig) -> list[_Hallway]:
    """Grow the hallway centrelines (stage 1 of the module docstring).

    The tries are drawn and screened a block at a time (:func:`_acceptable`); only a
    try that some direction accepts runs the rule itself. Where the network fills up
    inside a block, the generator is rewound and draws just the tries used, so it
    ends where one try at a time would leave it.
    """
    spacing = cfg.min_hallway_spacing_cells
    low = cfg.boundary_margin_cells + 1
    row_end, col_end = (
        cfg.rows - cfg.boundary_margin_cells - 1,
        cfg.cols - cfg.boundary_margin_cells - 1,
    )
    # Rows barred to horizontal lines and columns barred to vertical lines.
    barred_rows = np.zeros(cfg.rows, dtype=bool)
    barred_cols = np.zeros(cfg.cols, dtype=bool)
    ends = (low, row_end, col_end)
    accepted: list[_Hallway] = []
    masks: list[list[tuple[np.ndarray, np.ndarray]]] = []
    tried, block = 0, _FIRST_BLOCK
    while tried < cfg.hallway_tries and len(accepted) < cfg.max_hallways:
        block = min(block, cfg.hallway_tries - tried)
        state = rng.bit_generator.state
        rows, cols = _draw_points(rng, block, low, row_end, col_end)
        used = 0
        while used < block and len(accepted) < cfg.max_hallways:
            ok = np.flatnonzero(
                _acceptable(rows[used:], cols[used:], masks, barred_rows, barred_cols)
            )
            if not len(ok):
                used = block
                break
            used += int(ok[0])
            row, col = int(rows[used]), int(cols[used])
            direction = _direction(row, col, ends, barred_rows, barred_cols, accepted)
            accepted.append(_line(direction, row, col, ends))
            masks.append(_touch_masks(accepted[-1], ends, cfg.rows, cfg.cols))
            _bar(direction, row, col, spacing, ends, barred_rows, barred_cols)
            used += 1
        if used < block:  # full before the block's end: draw only the tries used
            rng.bit_generator.state = state
            _draw_points(rng, used, low, row_end, col_end)
        tried += used
        block = min(2 * block, _LAST_BLOCK)
    return accepted


def _line(direction: int, row: int, col: int, ends: tuple[int, int, int]) -> _Hallway:
    """The line grown from ``(row, col)`` towards boundary ``direction`` (down, up, left, right)."""
    low, row_end, col_end = ends
    if direction == 0:
        return _Hallway(False, col, row, row_end)
    if direction == 1:
        return _Hallway(False, col, low, row)
    if direction == 2:
        return _Hallway(True, row, low, col)
    return _Hallway(True, row, col, col_end)


def _direction(
    row: int,
    col: int,
    ends: tuple[int, int, int],
    barred_rows: np.ndarray,
    barred_cols: np.ndarray,
    accepted: list[_Hallway],
) -> int:
    """The direction a try that :func:`_acceptable` passed grows: the farthest boundary first.

    Of the directions whose line runs in no barred row (horizontal) or column (vertical)
    and touches an accepted line (any, for the first line), the one with the most room
    to the boundary; ties go to the order down, up, left, right.
    """
    low, row_end, col_end = ends
    room = (row_end - row, row - low + 1, col - low + 1, col_end - col)
    for direction in sorted(range(4), key=room.__getitem__, reverse=True):  # stable
        vertical = direction < 2
        if barred_cols[col] if vertical else barred_rows[row]:
            continue
        line = _line(direction, row, col, ends)
        # The lines must stay one 8-connected network.
        if not accepted or any(_touches(line, other) for other in accepted):
            return direction
    raise AssertionError(f"try ({row}, {col}) passed the screen but no direction accepts it")


def _bar(
    direction: int,
    row: int,
    col: int,
    spacing: int,
    ends: tuple[int, int, int],
    barred_rows: np.ndarray,
    barred_cols: np.ndarray,
) -> None:
    """Bar the rows or columns an accepted line keeps parallel lines out of, and its back band."""
    low, row_end, col_end = ends
    if direction < 2:  # vertical
        barred_cols[max(col - spacing, low) : min(col + spacing + 1, col_end)] = True
        if direction == 0:
            barred_rows[max(row - spacing, low) : row] = True
        else:
            barred_rows[row : min(row + spacing, row_end)] = True
    else:
        barred_rows[max(row - spacing, low) : min(row + spacing + 1, row_end)] = True
        if direction == 2:
            barred_cols[col : min(col + spacing, col_end)] = True
        else:
            barred_cols[max(col - spacing, low) : col] = True
