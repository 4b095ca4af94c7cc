"""The command line's values: numbers, intervals, and the ranges of the numeric options,
which are the library's own (checked at parse time, so the message names the option).

The bad-input corpus (``tests/corpus_cli.py``) holds a case for each converter's messages.
"""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from extjac.cli import get_parser, main
from extjac.cli.values import bounded_option, integer_option, interval, is_numeric_value, number, real_option
from extjac.cyclic import MAX_CYCLES
from extjac.paths import MAX_PATH_SIZE, MAX_PERIOD, MIN_PERIOD
from extjac.solver import MAX_GAMMA, MAX_STEPS_LIMIT, RTOL_RANGE, THETA_MAX_RANGE


def test_numbers_intervals_and_values_that_look_like_options():
    assert number("-3*pi/4") == pytest.approx(-3 * np.pi / 4) and number("1e-3") == 1e-3
    assert interval("-pi,pi") == (-np.pi, np.pi)
    assert is_numeric_value("-pi/2") and is_numeric_value("-2,-1") and not is_numeric_value("--json")
    assert not is_numeric_value("-x")
    with pytest.raises(argparse.ArgumentTypeError, match="not a number: 'fast'"):
        number("fast")


def test_the_converters_check_their_ranges():
    assert real_option("damping", low=0.0, high=1.0)("0.5") == 0.5
    assert integer_option("cycles", 1, 3)("1e0") == 1
    with pytest.raises(argparse.ArgumentTypeError, match="cycles must be at most 3, got 4"):
        integer_option("cycles", 1, 3)("4")
    radius = bounded_option("radius", 0.0, MAX_PATH_SIZE, "m")
    assert radius(f"{MAX_PATH_SIZE!r}") == MAX_PATH_SIZE
    with pytest.raises(argparse.ArgumentTypeError, match="radius must be positive and finite, got -1"):
        radius("-1")
    with pytest.raises(argparse.ArgumentTypeError, match=r"radius must be in \(0, 1000\] m, got 2000"):
        radius("2000")


@pytest.mark.parametrize("argv, high, beyond", [
    (["solve", "--gamma"], MAX_GAMMA, 2 * MAX_GAMMA),
    (["repeat", "--gamma"], MAX_GAMMA, 2 * MAX_GAMMA),
    (["solve", "--theta-max"], THETA_MAX_RANGE[1], 2 * THETA_MAX_RANGE[1]),
    (["solve", "--max-steps"], MAX_STEPS_LIMIT, MAX_STEPS_LIMIT + 1),
    (["repeat", "--radius"], MAX_PATH_SIZE, 2 * MAX_PATH_SIZE),
    (["repeat", "--period"], MAX_PERIOD, 2 * MAX_PERIOD),
    (["repeat", "--cycles"], MAX_CYCLES, MAX_CYCLES + 1),
], ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_the_upper_ends_are_the_librarys(capsys, argv, high, beyond):
    """The library's largest value parses; the next one is refused at parse time, naming the flag."""
    flag = argv[1]
    args = get_parser().parse_args([*argv, repr(high)])
    assert getattr(args, flag[2:].replace("-", "_")) == high
    assert main([*argv, repr(beyond)]) == 2
    assert f"argument {flag}: " in capsys.readouterr().err


@pytest.mark.parametrize("argv, low, below", [
    (["solve", "--theta-max"], THETA_MAX_RANGE[0], THETA_MAX_RANGE[0] / 2),
    (["solve", "--rtol"], RTOL_RANGE[0], RTOL_RANGE[0] / 2),
    (["repeat", "--period"], MIN_PERIOD, MIN_PERIOD / 2),
], ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_the_lower_ends_are_the_librarys(capsys, argv, low, below):
    flag = argv[1]
    assert getattr(get_parser().parse_args([*argv, repr(low)]), flag[2:].replace("-", "_")) == low
    assert main([*argv, repr(below)]) == 2
    assert f"argument {flag}: " in capsys.readouterr().err


def test_a_figure_eight_too_large_names_radius(capsys):
    """The library calls the figure eight's size ``size``; the CLI's own check answers first."""
    assert main(["repeat", "--path", "figure8", "--radius", "2000"]) == 2
    err = capsys.readouterr().err
    assert "argument --radius: radius must be in (0, 1000] m, got 2000" in err and "size" not in err
