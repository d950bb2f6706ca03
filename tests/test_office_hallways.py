"""The office hallway stage, screened a block of tries at a time, against the one-try loop.

:func:`reference_hallways` is the obvious loop the stage was first written as: one pair of
scalar draws per try, each direction checked in turn. The block version must give the same
lines and leave the generator where this loop leaves it, since the later stages draw from
the same generator.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mrlsp_env.maps.office_config import OfficeConfig
from mrlsp_env.maps.office_hallways import _draw_points, _Hallway, _hallways, _touches


def reference_hallways(rng: np.random.Generator, cfg: OfficeConfig) -> list[_Hallway]:
    spacing = cfg.min_hallway_spacing_cells
    low = cfg.boundary_margin_cells + 1
    row_end = cfg.rows - cfg.boundary_margin_cells - 1
    col_end = cfg.cols - cfg.boundary_margin_cells - 1
    barred_rows: set[int] = set()
    barred_cols: set[int] = set()
    accepted: list[_Hallway] = []
    for _ in range(cfg.hallway_tries):
        if len(accepted) >= cfg.max_hallways:
            break
        row = int(rng.integers(low, row_end))
        col = int(rng.integers(low, col_end))
        room = (row_end - row, row - low + 1, col - low + 1, col_end - col)
        for direction in sorted(range(4), key=lambda d: -room[d]):
            vertical = direction < 2
            if (col in barred_cols) if vertical else (row in barred_rows):
                continue
            cand = [
                _Hallway(False, col, row, row_end),
                _Hallway(False, col, low, row),
                _Hallway(True, row, low, col),
                _Hallway(True, row, col, col_end),
            ][direction]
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


SMALL = OfficeConfig.small()
CONFIGS = {
    "full": OfficeConfig(),
    "small": SMALL,
    # Few tries: the network stops short inside the first block.
    "small, 40 tries": dataclasses.replace(SMALL, hallway_tries=40),
    # More than one block of tries, ending part-way through a block.
    "small, 1300 tries": dataclasses.replace(SMALL, hallway_tries=1300),
    # Two hallways at most: full after a few tries.
    "small, 2 hallways": dataclasses.replace(SMALL, max_hallways=2),
    "small, spacing 6": dataclasses.replace(SMALL, min_hallway_spacing_cells=6),
}


@pytest.mark.parametrize("seeds", [range(10), pytest.param(range(10, 100), marks=pytest.mark.slow)])
@pytest.mark.parametrize("name", list(CONFIGS))
def test_block_screen_gives_the_one_try_loops_lines_and_generator_state(name, seeds):
    cfg = CONFIGS[name]
    for seed in seeds:
        fast, slow = np.random.default_rng(seed), np.random.default_rng(seed)
        assert _hallways(fast, cfg) == reference_hallways(slow, cfg), (name, seed)
        assert fast.bit_generator.state == slow.bit_generator.state, (name, seed)


def test_a_broadcast_draw_is_the_scalar_draws():
    # The premise of _draw_points, over ranges both inside and at the edge of 32 bits.
    for seed, (low, row_end, col_end) in enumerate(
        [(13, 51, 35), (31, 469, 269), (0, 2, 3), (5, 2**31, 7), (1, 2**32 + 5, 2**40)]
    ):
        fast, slow = np.random.default_rng(seed), np.random.default_rng(seed)
        rows, cols = _draw_points(fast, 300, low, row_end, col_end)
        expected = [
            (int(slow.integers(low, row_end)), int(slow.integers(low, col_end))) for _ in rows
        ]
        assert list(zip(rows.tolist(), cols.tolist(), strict=True)) == expected
        assert fast.bit_generator.state == slow.bit_generator.state


@pytest.mark.slow  # 400 random configs (about 6 s)
def test_block_screen_matches_the_one_try_loop_on_random_configs():
    rng = np.random.default_rng(123)
    checked = 0
    while checked < 400:
        changes = {
            "rows": int(rng.integers(30, 200)),
            "cols": int(rng.integers(30, 200)),
            "boundary_margin_cells": int(rng.integers(1, 14)),
            "min_hallway_spacing_cells": int(rng.integers(5, 30)),
            "max_hallways": int(rng.integers(1, 9)),
            "hallway_tries": int(rng.integers(1, 3000)),
        }
        try:
            cfg = dataclasses.replace(SMALL, **changes)
        except ValueError:
            continue  # a config the generator refuses
        seed = int(rng.integers(0, 10**6))
        fast, slow = np.random.default_rng(seed), np.random.default_rng(seed)
        assert _hallways(fast, cfg) == reference_hallways(slow, cfg), (changes, seed)
        assert fast.bit_generator.state == slow.bit_generator.state, (changes, seed)
        checked += 1
