"""The one family of argument checks (mrlsp_env.checks)."""

import math

import numpy as np
import pytest

from mrlsp_env.checks import ArgumentTypeError, check_flag, check_int, check_number, check_seed


def test_a_wrong_type_is_both_a_type_error_and_a_value_error():
    for bad in (True, 1.5, "3", None):
        with pytest.raises(ArgumentTypeError) as info:
            check_int("samples", bad, 1)
        assert isinstance(info.value, TypeError) and isinstance(info.value, ValueError)
        assert "samples must be a positive integer" in str(info.value)


@pytest.mark.parametrize(
    ("minimum", "maximum", "value", "message"),
    [
        (1, None, 0, "samples must be a positive integer, got 0"),
        (0, None, -1, "samples must be a non-negative integer, got -1"),
        (2, None, 1, "samples must be an integer >= 2 [steps], got 1"),
        (1, 8, 9, "samples must be an integer from 1 to 8 [steps], got 9"),
    ],
)
def test_int_ranges_name_what_is_allowed(minimum, maximum, value, message):
    unit = None if minimum in (0, 1) and maximum is None else "steps"
    with pytest.raises(ValueError) as info:
        check_int("samples", value, minimum, maximum, unit=unit)
    assert not isinstance(info.value, TypeError)
    assert str(info.value) == message


def test_ints_and_numbers_come_back_plain():
    assert check_int("n", np.int64(3), 1) == 3 and type(check_int("n", np.int64(3))) is int
    assert type(check_number("x", np.float32(0.5))) is float
    assert check_seed(0) == 0
    assert check_flag("camera", False) is False


@pytest.mark.parametrize(
    ("kwargs", "value", "allowed"),
    [
        ({"above": 0}, 0.0, "a positive finite number"),
        ({"minimum": 0}, -0.1, "a finite number >= 0"),
        ({"above": 0, "below": 1}, 1.0, "a finite number > 0 and < 1"),
        ({}, math.inf, "a finite number"),
        ({}, math.nan, "a finite number"),
    ],
)
def test_numbers_must_be_finite_and_in_range(kwargs, value, allowed):
    with pytest.raises(ValueError, match=f"x must be {allowed}"):
        check_number("x", value, **kwargs)
    with pytest.raises(ArgumentTypeError):
        check_number("x", True, **kwargs)


def test_flags_and_seeds():
    with pytest.raises(ArgumentTypeError, match="camera must be True or False"):
        check_flag("camera", 1)
    with pytest.raises(ValueError, match="seed must be a non-negative integer"):
        check_seed(-1)
