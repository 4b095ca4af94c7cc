"""Bad-input cases: the command line's parsing and messages (run by tests/test_bad_inputs.py).

The numeric options are checked when the command line is parsed, by the converters
of :mod:`extjac.cli.values` (the "API" of these cases: the converter each option
uses); the message names the option (argparse's ``argument --flag:``) and the
parameter. The output options are checked before any work by
:func:`~extjac.cli.outputs.check_output_files` and
:func:`~extjac.cli.outputs.check_output_directory`.
"""

from __future__ import annotations

import argparse

from corpus import Case, write
from extjac import errors
from extjac.cli import options, outputs, repeat, values
from extjac.cli.fit import MAX_DEGREE
from extjac.cyclic import MAX_CYCLES
from extjac.inverses import MAX_DAMPING
from extjac.paths import MAX_PATH_SIZE
from extjac.solver import MAX_GAMMA, MAX_STEPS_LIMIT, RTOL_RANGE, THETA_MAX_RANGE

CONVERT = argparse.ArgumentTypeError
COND_MAX = values.real_option("cond_max", low=1.0, low_open=True)
RTOL = values.real_option("rtol", low=RTOL_RANGE[0], high=RTOL_RANGE[1], high_open=True)
LONG_NUMBER = "9" * 400
LONG_EXPRESSION = "+".join(["1"] * 50_000)


def _fit(t, *extra):
    return ["fit", "--rule", "sobol", "--points", "1024", "--out", str(t / "h.json"), *extra]


CASES: list[Case] = [
    # ------------------------------------------------------------------ numbers themselves
    Case("a 400-digit number", CONVERT, "(400 characters; the limit is 100)",
         lambda t: values.number(LONG_NUMBER), lambda t: ["solve", "--x0", LONG_NUMBER, *["0"] * 6]),
    Case("a 50,000-term expression", CONVERT, "(99999 characters; the limit is 100)",
         lambda t: values.number(LONG_EXPRESSION), lambda t: ["solve", "--target", LONG_EXPRESSION]),
    Case("a word where a number goes", CONVERT, "not a number: 'fast' (numbers, pi and + - * / are accepted)",
         lambda t: values.number("fast"), lambda t: ["solve", "--gamma", "fast"]),
    Case("a boolean is not a number", CONVERT, "not a number: 'True'",
         lambda t: values.number("True"), lambda t: ["fk", "--x", "True"]),
    Case("an interval of three ends", CONVERT, "expected lo,hi for one coordinate, got '-1,0,1'",
         lambda t: values.interval("-1,0,1"), lambda t: _fit(t, "--region", "-1,0,1")),
    # ------------------------------------------------------------ ranges of the numeric options
    Case("--cond-max nan", CONVERT, "cond_max must be finite and above 1, got nan",
         lambda t: COND_MAX("nan"), lambda t: ["solve", "--cond-max", "nan"]),
    Case("--cond-max 0", CONVERT, "cond_max must be finite and above 1, got 0",
         lambda t: COND_MAX("0"), lambda t: ["solve", "--cond-max", "0"]),
    Case("--cond-max -1 in the = form", CONVERT, "cond_max must be finite and above 1, got -1",
         lambda t: COND_MAX("-1"), lambda t: ["repeat", "--cond-max=-1"]),
    Case("--seed -1", CONVERT, "seed must be at least 0, got -1",
         lambda t: values.integer_option("seed", 0, values.MAX_SEED)("-1"),
         lambda t: ["solve", "--method", "nonoptimal", "--seed", "-1"]),
    Case("--seed beyond 32 bits", CONVERT, f"seed must be at most {2**32 - 1}, got {2**32}",
         lambda t: values.integer_option("seed", 0, values.MAX_SEED)(str(2**32)),
         lambda t: ["solve", "--seed", str(2**32)]),
    Case("fit --points -5", CONVERT, "points must be at least 2, got -5",
         lambda t: values.integer_option("points", 2)("-5"),
         lambda t: ["fit", "--rule", "gauss", "--points", "-5", "--out", str(t / "h.json")]),
    Case("--degree above its limit", CONVERT, f"degree must be at most {MAX_DEGREE}, got 99",
         lambda t: values.integer_option("degree", 1, MAX_DEGREE)("99"), lambda t: _fit(t, "--degree", "99")),
    Case("a fractional --max-steps", CONVERT, "max_steps must be an integer, got '1.5'",
         lambda t: values.integer_option("max_steps", 1)("1.5"), lambda t: ["solve", "--max-steps", "1.5"]),
    Case("--max-steps 0", CONVERT, "max_steps must be at least 1, got 0",
         lambda t: values.integer_option("max_steps", 1)("0"), lambda t: ["solve", "--max-steps", "0"]),
    Case("--max-steps beyond the solver's limit", CONVERT,
         f"max_steps must be at most {MAX_STEPS_LIMIT}, got 200000000",
         lambda t: values.integer_option("max_steps", 1, MAX_STEPS_LIMIT)("2e8"),
         lambda t: ["solve", "--max-steps", "2e8"]),
    Case("--rtol 0", CONVERT, "rtol must be finite and in [2.22045e-14, 1), got 0",
         lambda t: RTOL("0"), lambda t: ["solve", "--rtol", "0"]),
    Case("--rtol below what the ODE solver honours", CONVERT, "rtol must be finite and in [2.22045e-14, 1), got 1e-20",
         lambda t: RTOL("1e-20"), lambda t: ["solve", "--rtol", "1e-20"]),
    Case("--step -pi/4", CONVERT, "step must be positive and finite, got -0.785398",
         lambda t: values.positive_option("step")("-pi/4"), lambda t: ["solve", "--discrete", "--step", "-pi/4"]),
    Case("--damping -1e-3", CONVERT, "damping must be finite and in [0, 1e+06], got -0.001",
         lambda t: values.real_option("damping", low=0.0, high=MAX_DAMPING)("-1e-3"),
         lambda t: ["solve", "--damping", "-1e-3"]),
    Case("--theta-max inf", CONVERT, "theta_max must be positive and finite, got inf",
         lambda t: values.bounded_option("theta_max", *THETA_MAX_RANGE)("inf"),
         lambda t: ["solve", "--theta-max", "inf"]),
    Case("--theta-max beyond the solver's range", CONVERT, "theta_max must be in [1e-06, 1e+06], got 2e+06",
         lambda t: values.bounded_option("theta_max", *THETA_MAX_RANGE)("2e6"),
         lambda t: ["solve", "--theta-max", "2e6"], cli_fragment="argument --theta-max: theta_max must be in"),
    Case("--time-budget 0", CONVERT, "time_budget must be positive and finite, got 0",
         lambda t: values.positive_option("time_budget")("0"), lambda t: ["solve", "--time-budget", "0"]),
    Case("--gamma -3*pi/4", CONVERT, "gamma must be positive and finite, got -2.35619",
         lambda t: values.bounded_option("gamma", 0.0, MAX_GAMMA)("-3*pi/4"),
         lambda t: ["repeat", "--gamma", "-3*pi/4"]),
    Case("--gamma beyond the solver's range", CONVERT, "gamma must be in (0, 1e+06], got 1e+07",
         lambda t: values.bounded_option("gamma", 0.0, MAX_GAMMA)("1e7"),
         lambda t: ["repeat", "--gamma", "1e7"], cli_fragment="argument --gamma: gamma must be in (0, 1e+06]"),
    Case("--radius 0", CONVERT, "radius must be positive and finite, got 0",
         lambda t: values.bounded_option("radius", 0.0, MAX_PATH_SIZE, "m")("0"),
         lambda t: ["repeat", "--radius", "0"]),
    Case("--radius of a figure eight beyond the paths' range", CONVERT, "radius must be in (0, 1000] m, got 2000",
         lambda t: values.bounded_option("radius", 0.0, MAX_PATH_SIZE, "m")("2000"),
         lambda t: ["repeat", "--path", "figure8", "--radius", "2000"],
         cli_fragment="argument --radius: radius must be in (0, 1000] m, got 2000"),
    Case("--cycles 0", CONVERT, "cycles must be at least 1, got 0",
         lambda t: values.integer_option("cycles", 1, MAX_CYCLES)("0"), lambda t: ["repeat", "--cycles", "0"]),
    Case("--half-width -0.1", CONVERT, "half_width must be positive and finite, got -0.1",
         lambda t: values.positive_option("half_width")("-0.1"), lambda t: _fit(t, "--half-width", "-0.1")),
    Case("bench --problems 0", CONVERT, "problems must be at least 1, got 0",
         lambda t: values.integer_option("problems", 1)("0"),
         lambda t: ["bench", "--problems", "0", "--json", str(t / "b.json")]),
    # ------------------------------------------------------- 1-based coordinates, checked on n
    Case("--leaf 0 (1-based)", errors.InvalidValueError, "--leaf must be in 1..7 (1-based joint coordinates), got 0",
         lambda t: options.one_based([0], 7, "--leaf"), lambda t: ["solve", "--method", "geometric", "--leaf", "0"]),
    Case("fit --leaf 8", errors.InvalidValueError, "--leaf must be in 1..7 (1-based joint coordinates), got 8",
         lambda t: options.one_based([4, 8], 7, "--leaf"), lambda t: _fit(t, "--leaf", "4", "8")),
    # ------------------------------------------------------------------- outputs, before any work
    Case("fit --out ''", errors.OutputError, "--out: the path is empty; give a file name",
         lambda t: outputs.check_output_files(out=""), lambda t: ["fit", "--out", ""]),
    Case("bench --json ''", errors.OutputError, "--json: the path is empty; give a file name",
         lambda t: outputs.check_output_files(json=""), lambda t: ["bench", "--problems", "1", "--json", ""]),
    Case("solve --plot X --animate X", errors.OutputError, "--plot and --animate are the same file",
         lambda t: outputs.check_output_files(plot=str(t / "x"), animate=str(t / "x")),
         lambda t: ["solve", "--plot", str(t / "x"), "--animate", str(t / "x")]),
    Case("repeat --plot X --animate X", errors.OutputError, "--plot and --animate are the same file",
         lambda t: outputs.check_output_files(plot=str(t / "x"), animate=str(t / "x")),
         lambda t: ["repeat", "--plot", str(t / "x"), "--animate", str(t / "x")]),
    Case("reproduce --out ''", errors.OutputError, "--out: the path is empty; give a directory name",
         lambda t: outputs.check_output_directory("--out", ""), lambda t: ["reproduce", "--quiet", "--out", ""]),
    Case("reproduce --out an existing file", errors.OutputError, "exists and is not a directory",
         lambda t: outputs.check_output_directory("--out", str(t / "file")),
         lambda t: ["reproduce", "--quiet", "--out", str(t / "file")], inputs=lambda t: write(t / "file", "x")),
    Case("solve --plot into /proc", errors.OutputError, "is in /proc, a kernel or device file system",
         lambda t: outputs.check_output_files(plot="/proc/self/p.png"),
         lambda t: ["solve", "--plot", "/proc/self/p.png"]),
    Case("fit --out /dev/null", errors.OutputError, "--out /dev/null: is in /dev, a kernel or device file system",
         lambda t: outputs.check_output_files(out="/dev/null"), lambda t: ["fit", "--out", "/dev/null"]),
    Case("fit --out under a file", errors.OutputError, "file is not a directory",
         lambda t: outputs.check_output_files(out=str(t / "file" / "h.json")),
         lambda t: ["fit", "--out", str(t / "file" / "h.json")], inputs=lambda t: write(t / "file", "x")),
    # ------------------------------------------------------------------- options the path does not use
    Case("--waypoints without --path polygon", errors.InvalidValueError,
         "--waypoints is for --path polygon, but the path is circle",
         lambda t: repeat.check_path_options(argparse.Namespace(path="circle", waypoints=[0.4, 0.5, 1.6], csv=None)),
         lambda t: ["repeat", "--waypoints", "0.4", "0.5", "1.6"]),
    Case("--csv without --path csv", errors.InvalidValueError, "--csv is for --path csv, but the path is figure8",
         lambda t: repeat.check_path_options(argparse.Namespace(path="figure8", waypoints=None, csv="p.csv")),
         lambda t: ["repeat", "--path", "figure8", "--csv", str(t / "p.csv")]),
]
