"""The shared checks of user-given values: what each accepts, and the message that names what it refused."""

import math
import re

import numpy as np
import pytest

from backlash_envs.checks import check_choice, check_finite, check_int_at_least, check_positive, check_range, check_vector


def test_a_number_is_returned_as_a_float_and_anything_else_is_refused_by_name():
    assert check_positive("dt", 0.5) == 0.5 and type(check_positive("dt", np.float32(2.0))) is float
    # A number's text is not a number (float() would take it): refused as every other non-number.
    for text in ("0.5", b"0.5"):
        with pytest.raises(ValueError, match=r"^dt must be a finite number, got b?'0.5'$"):
            check_positive("dt", text)
    assert check_finite("offset", -3) == -3.0
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match=r"^dt must be a finite number > 0, got " if bad <= 0 else "^dt must be a finite number, got "):
            check_positive("dt", bad)
    with pytest.raises(ValueError, match=r"^offset must be a finite number, got 'a'$"):
        check_finite("offset", "a")
    for other in (None, [1.0, 2.0]):  # what float() refuses: the same message
        with pytest.raises(ValueError, match=rf"^offset must be a finite number, got {re.escape(repr(other))}$"):
            check_finite("offset", other)


def test_an_integer_bound_is_inclusive_and_bools_are_not_integers():
    assert check_int_at_least("history", 0, 0) == 0 and check_int_at_least("history", np.int64(3), 0) == 3
    for bad in (-1, 1.0, True, "2"):
        with pytest.raises(ValueError, match=rf"^history must be an integer >= 0, got {bad!r}$"):
            check_int_at_least("history", bad, 0)


def test_a_vector_must_have_its_size_and_finite_entries():
    np.testing.assert_array_equal(check_vector("x0", [[1, 2]], 2), [1.0, 2.0])
    for bad in ([1.0], [1.0, math.nan], "ab"):
        with pytest.raises(ValueError, match=r"^x0 must be 2 finite numbers, got "):
            check_vector("x0", bad, 2)
    with pytest.raises(ValueError, match=r"^x0 must be 2 finite numbers, got \['a', 'b'\]$"):
        check_vector("x0", ["a", "b"], 2)  # of the right size, but no numbers


def test_a_range_may_be_a_single_value_and_is_refused_with_its_shape_or_order_named():
    assert check_range("frequency", (1, 2)) == (1.0, 2.0)
    assert check_range("frequency", [0.5, 0.5]) == (0.5, 0.5)  # a fixed value is a range of width 0
    for bad in (3.0, (1.0,), (1.0, 2.0, 3.0), ("a", 1.0)):
        with pytest.raises(ValueError, match=r"^frequency must be a \(low, high\) pair of numbers, got "):
            check_range("frequency", bad)
    for bad in ((2.0, 1.0), (0.0, math.inf), (math.nan, 1.0)):
        with pytest.raises(ValueError, match=r"^frequency must be a finite \(low, high\) pair with low <= high, got "):
            check_range("frequency", bad)


def test_a_choice_is_returned_and_a_wrong_one_lists_every_accepted_value():
    assert check_choice("split", "test", ("validation", "test")) == "test"
    with pytest.raises(ValueError) as raised:
        check_choice("split", "train", ("validation", "test"))
    assert str(raised.value) == "unknown split 'train'; valid: validation, test"
    with pytest.raises(ValueError) as raised:
        check_choice("period", 3, [1, 2])
    assert str(raised.value) == "unknown period 3; valid: 1, 2"
