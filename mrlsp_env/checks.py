"""Argument checks: one family for the whole project (env, generators, planners, tools).

Each check returns the value in its plain Python (or numpy) form, or raises with a
message that names the argument, says what is allowed and shows what was given:

- :func:`check_int`: an integer (never a ``bool``) in a range;
- :func:`check_number`: a finite real number (never a ``bool``) in a range;
- :func:`check_flag`: ``True`` or ``False``;
- :func:`check_seed`: a non-negative integer seed;
- :func:`int8_grid`, :func:`cell_array`: the arrays the Rust core takes.

A value of the wrong type raises :class:`ArgumentTypeError`, a ``TypeError`` that is
also a ``ValueError`` (what several callers raised for every bad value before this
module existed, so their callers' ``except ValueError`` still works); a value of the right
type outside its range raises ``ValueError``.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

__all__ = [
    "ArgumentTypeError",
    "cell_array",
    "check_flag",
    "check_int",
    "check_number",
    "check_seed",
    "int8_grid",
]


class ArgumentTypeError(TypeError, ValueError):
    """An argument of the wrong type (both a ``TypeError`` and a ``ValueError``)."""


def _unit(unit: str | None) -> str:
    return f" [{unit}]" if unit else ""


def _int_range(minimum: int | None, maximum: int | None) -> str:
    if minimum is not None and maximum is not None:
        return f"an integer from {minimum} to {maximum}"
    if minimum == 1:
        return "a positive integer"
    if minimum == 0:
        return "a non-negative integer"
    if minimum is not None:
        return f"an integer >= {minimum}"
    if maximum is not None:
        return f"an integer <= {maximum}"
    return "an integer"


def check_int(
    name: str,
    value: object,
    minimum: int | None = None,
    maximum: int | None = None,
    unit: str | None = None,
) -> int:
    """Return ``value`` as an ``int``; raise unless it is an integer in the range.

    Args:
        name: The argument's name, for the message.
        value: What was given.
        minimum: Smallest allowed value (``None``: no bound).
        maximum: Largest allowed value (``None``: no bound).
        unit: The unit, for the message (``"cells"``).

    Raises:
        ArgumentTypeError: not an integer (``bool`` included).
        ValueError: outside ``[minimum, maximum]``.
    """
    allowed = _int_range(minimum, maximum) + _unit(unit)
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ArgumentTypeError(f"{name} must be {allowed}, got {type(value).__name__} {value!r}")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return int(value)


def check_number(
    name: str,
    value: object,
    minimum: float | None = None,
    maximum: float | None = None,
    *,
    above: float | None = None,
    below: float | None = None,
    unit: str | None = None,
) -> float:
    """Return ``value`` as a ``float``; raise unless it is a finite number in the range.

    Args:
        name: The argument's name, for the message.
        value: What was given.
        minimum: Smallest allowed value (inclusive; ``None``: no bound).
        maximum: Largest allowed value (inclusive).
        above: ``value`` must be greater than this (exclusive).
        below: ``value`` must be less than this (exclusive).
        unit: The unit, for the message.

    Raises:
        ArgumentTypeError: not a real number (``bool`` included).
        ValueError: NaN, infinite, or outside the range.
    """
    bounds = [
        f">= {minimum}" if minimum is not None else "",
        f"> {above}" if above is not None else "",
        f"<= {maximum}" if maximum is not None else "",
        f"< {below}" if below is not None else "",
    ]
    allowed = " and ".join(b for b in bounds if b)
    allowed = ("a finite number" + (f" {allowed}" if allowed else "")) + _unit(unit)
    if above == 0 and not any(bounds[k] for k in (0, 2, 3)):
        allowed = "a positive finite number" + _unit(unit)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ArgumentTypeError(f"{name} must be {allowed}, got {type(value).__name__} {value!r}")
    number = float(value)
    if (
        not math.isfinite(number)
        or (minimum is not None and number < minimum)
        or (maximum is not None and number > maximum)
        or (above is not None and number <= above)
        or (below is not None and number >= below)
    ):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return number


def check_flag(name: str, value: object) -> bool:
    """Return ``value``; raise :class:`ArgumentTypeError` unless it is ``True`` or ``False``."""
    if not isinstance(value, bool):
        raise ArgumentTypeError(
            f"{name} must be True or False, got {type(value).__name__} {value!r}"
        )
    return value


def check_seed(seed: object) -> int:
    """Return ``seed`` as an ``int``; raise unless it is a non-negative integer."""
    return check_int("seed", seed, minimum=0)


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
