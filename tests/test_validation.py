"""The argument checks at the public boundary (``extjac._validation``)."""

from __future__ import annotations

import fractions

import numpy as np
import pytest

from extjac._validation import as_point, as_points, describe, integer, name_list, positive, real
from extjac.errors import InvalidValueError, ShapeError


def test_describe_is_one_short_line_whatever_the_value():
    assert describe(1e200) == "1e+200" and describe(np.float64(2.5)) == "2.5" and describe("a") == "'a'"
    assert describe(10**5000) == "an integer of about 5000 digits"  # str() of it raises
    assert "\n" not in describe(np.eye(5)) and len(describe(list(range(1000)))) == 60


@pytest.mark.parametrize("value", [2, 2.0, np.float32(2.0), np.int64(2), np.array(2.0), fractions.Fraction(2)])
def test_real_numbers_of_every_kind_are_accepted(value):
    assert positive(value, "gamma") == 2.0 and real(value, "x", minimum=0, maximum=3) == 2.0


@pytest.mark.parametrize("value, fragment", [
    (True, "gamma must be a number, got True"),
    ("2", "gamma must be a number, got '2'"),
    (None, "gamma must be a number, got None"),
    (-1, "gamma must be positive and finite, got -1"),
    (0.0, "gamma must be positive and finite, got 0.0"),
    (float("nan"), "gamma must be positive and finite, got nan"),
    (10**400, "gamma must be positive and finite, got 1000"),
    (10**5000, "gamma must be positive and finite, got an integer of about 5000 digits"),
], ids=["bool", "str", "None", "negative", "zero", "nan", "400 digits", "5000 digits"])
def test_positive_refuses_with_one_line(value, fragment):
    with pytest.raises(InvalidValueError) as err:
        positive(value, "gamma")
    assert str(err.value).startswith(fragment) and len(str(err.value)) < 120


def test_real_states_its_range():
    with pytest.raises(InvalidValueError, match=r"damping must be a finite number in \[0.0, 1.0\], got 2"):
        real(2, "damping", minimum=0.0, maximum=1.0)
    with pytest.raises(InvalidValueError, match="x must be a finite number ≥ 0, got -inf"):
        real(-np.inf, "x", minimum=0)


@pytest.mark.parametrize("value, expected", [(3, 3), (3.0, 3), (np.int32(3), 3), (np.array(3), 3)])
def test_integers_of_every_kind_are_accepted(value, expected):
    got = integer(value, "cycles", minimum=1, maximum=5)
    assert got == expected and type(got) is int


@pytest.mark.parametrize("value, fragment", [
    (True, "cycles must be an integer in [1, 5], got True"),
    (2.5, "cycles must be an integer in [1, 5], got 2.5"),
    ("a", "cycles must be an integer in [1, 5], got 'a'"),
    (0, "cycles must be an integer in [1, 5], got 0"),
    (10**5000, "cycles must be an integer in [1, 5], got an integer of about 5000 digits"),
], ids=["bool", "fraction", "str", "zero", "5000 digits"])
def test_integer_refuses_with_its_range(value, fragment):
    with pytest.raises(InvalidValueError) as err:
        integer(value, "cycles", minimum=1, maximum=5)
    assert str(err.value) == fragment


def test_name_lists():
    assert name_list(("a", "b"), "lock_joints") == ["a", "b"]
    assert name_list(iter(["a"]), "lock_joints") == ["a"]
    for bad, fragment in [("joint1", "not the single string 'joint1' (write ['joint1'])"),
                          ([1], "must be a list of names (strings), got 1 in it"),
                          (["a", "a"], "names 'a' more than once"), (None, "must be a list of names, got None")]:
        with pytest.raises(InvalidValueError) as err:
            name_list(bad, "lock_joints")
        assert fragment in str(err.value)


def test_points():
    assert as_point([1, 2], 2, "x0").tolist() == [1.0, 2.0]
    batch, single = as_points([[1, 2], [3, 4]], 2)
    assert batch.shape == (2, 2) and not single
    with pytest.raises(ShapeError, match=r"x0: expected 2 values, got \(2, 2\)"):
        as_point([[1, 2], [3, 4]], 2, "x0")  # a batch is not cut to its first row
    with pytest.raises(InvalidValueError, match="x0: expected real numbers, got complex values"):
        as_point(np.array([1 + 1j, 2]), 2, "x0")
    with pytest.raises(InvalidValueError, match="x0: all values must be finite, got nan at index 1"):
        as_point([1, np.nan], 2, "x0")
    with pytest.raises(InvalidValueError, match="target: expected numbers, got 'abc'"):
        as_point("abc", 2, "target")


def test_a_duration_is_no_real_number():
    """numpy's timedelta64 is an integer type; as a number it is refused with the usual
    message, not a TypeError from float()."""
    from extjac._validation import real

    with pytest.raises(InvalidValueError, match=r"seconds must be a finite number in \[0.1, 600.0\], got"):
        real(np.timedelta64(6, "s"), "seconds", minimum=0.1, maximum=600.0)
