"""Bad-input cases: solve, repeat, paths and their numeric options (run by tests/test_bad_inputs.py).

Each numeric parameter out of its range is refused with one line naming it, the value
and the valid range, before anything is computed. Where the CLI's own argparse check
answers first, ``cli_fragment`` holds what both messages share.
"""

from __future__ import annotations

import numpy as np

from corpus import P1, TARGET, X0, Case, task, write
from extjac import errors
from extjac.cyclic import circle, repeat
from extjac.inverses import PseudoInverse
from extjac.paths import Figure8Path, PolygonPath, SampledPath
from extjac.solver import SolveOptions, solve


def _pinv(**kwargs):
    """Problem 1 with the pseudo-inverse and ``SolveOptions(**kwargs)``."""
    return solve(task(), PseudoInverse(), P1.x0, P1.target, SolveOptions(**kwargs))


def _start():
    return task().value(np.asarray(P1.x0))


def _csv(tmp, value="1e308"):
    write(tmp / "loop.csv", f"0.3,0.5,1.6,1,0,1\n0.31,0.5,1.6,1,0,1\n0.3,{value},1.6,1,0,1\n")


CASES: list[Case] = [
    Case("gamma so large that gamma (k - y_d) overflows", errors.InvalidValueError,
         "gamma must be in (0, 1e+06], got 1e+308",
         lambda t: _pinv(gamma=1e308), lambda t: ["solve", "--gamma", "1e308"]),
    Case("theta_max beyond any run", errors.InvalidValueError, "theta_max must be in [1e-06, 1e+06], got 1e+09",
         lambda t: _pinv(theta_max=1e9), lambda t: ["solve", "--theta-max", "1e9"]),
    Case("theta_max below any step", errors.InvalidValueError, "theta_max must be in [1e-06, 1e+06], got 1e-09",
         lambda t: _pinv(theta_max=1e-9), lambda t: ["solve", "--theta-max", "1e-9"]),
    Case("rtol NaN", errors.InvalidValueError, "rtol must be a finite number in [2.22e-14, 1), got nan",
         lambda t: _pinv(rtol=float("nan")), lambda t: ["solve", "--rtol", "nan"], cli_fragment="rtol"),
    Case("rtol inf", errors.InvalidValueError, "rtol must be a finite number in [2.22e-14, 1), got inf",
         lambda t: _pinv(rtol=float("inf")), lambda t: ["solve", "--rtol", "inf"], cli_fragment="rtol"),
    Case("discrete step so small that max_steps never reach theta_max", errors.InvalidValueError,
         "reaching theta_max = 10 takes inf steps, more than max_steps = 100000; use step >= theta_max / max_steps",
         lambda t: _pinv(discrete=True, step=1e-320), lambda t: ["solve", "--discrete", "--step", "1e-320"]),
    Case("discrete steps more than max_steps", errors.InvalidValueError,
         "step 0.1 is too small: reaching theta_max = 10 takes 100 steps, more than max_steps = 10",
         lambda t: _pinv(discrete=True, step=0.1, max_steps=10),
         lambda t: ["solve", "--discrete", "--step", "0.1", "--max-steps", "10"]),
    Case("discrete gamma * step of 2 or more", errors.InvalidValueError,
         "gamma * step must be below 2 for the discrete algorithm to converge, got 1 * 2 = 2",
         lambda t: _pinv(discrete=True, step=2.0), lambda t: ["solve", "--discrete", "--step", "2"]),
    Case("discrete step longer than the run", errors.InvalidValueError, "step must be at most theta_max = 0.5, got 1",
         lambda t: _pinv(discrete=True, gamma=0.5, theta_max=0.5),
         lambda t: ["solve", "--discrete", "--gamma", "0.5", "--theta-max", "0.5"]),
    Case("a 400-digit x0", errors.InvalidValueError, "x0: expected numbers",
         lambda t: solve(task(), PseudoInverse(), [10**400] + list(P1.x0[1:]), P1.target),
         lambda t: ["solve", "--x0", "9" * 400] + X0[1:] + ["--target"] + TARGET, cli_fragment="x0"),
    Case("target kilometres away", errors.InvalidValueError,
         "target: task values must lie within ±1000 (m or rad), got 10000 at index 0",
         lambda t: solve(task(), PseudoInverse(), P1.x0, [1e4, 0, 0, 0, 0, 0]),
         lambda t: ["solve", "--target", "1e4", "0", "0", "0", "0", "0"]),
    Case("circle radius 1e308", errors.InvalidValueError, "radius must be in (0, 1000] m, got 1e+308",
         lambda t: circle(task(), P1.x0, 1e308), lambda t: ["repeat", "--radius", "1e308"]),
    Case("figure eight of size 1e308", errors.InvalidValueError, "size must be in (0, 1000] m, got 1e+308",
         lambda t: Figure8Path(_start(), 1e308), lambda t: ["repeat", "--path", "figure8", "--radius", "1e308"],
         cli_fragment="1e+308"),
    Case("period of 1e-9", errors.InvalidValueError, "period must be in [1e-06, 1e+06], got 1e-09",
         lambda t: circle(task(), P1.x0, 0.05, period=1e-9), lambda t: ["repeat", "--period", "1e-9"]),
    Case("period of 1e300", errors.InvalidValueError, "period must be in [1e-06, 1e+06], got 1e+300",
         lambda t: circle(task(), P1.x0, 0.05, period=1e300), lambda t: ["repeat", "--period", "1e300"]),
    Case("a zero normal", errors.InvalidValueError, "normal must be a non-zero 3-vector, got",
         lambda t: circle(task(), P1.x0, 0.05, normal=(0, 0, 0)),
         lambda t: ["repeat", "--normal", "0", "0", "0"]),
    Case("polygon waypoint at 1e308", errors.InvalidValueError,
         "waypoints: task values must lie within ±1000 (m or rad), got 1e+308 at index (0, 0)",
         lambda t: PolygonPath(_start(), [[1e308, 0, 0]]),
         lambda t: ["repeat", "--path", "polygon", "--waypoints", "1e308", "0", "0"]),
    Case("polygon corner equal to the start (to the digits given): a zero-length side",
         errors.InvalidValueError, "start and waypoint 1 coincide",
         lambda t: PolygonPath(_start(), [[0.234528591, 0.5968926695, 1.631200681]]),
         lambda t: ["repeat", "--path", "polygon", "--waypoints", "0.234528591", "0.5968926695", "1.631200681"]),
    Case("CSV path point at 1e308", errors.InvalidValueError,
         "points: task values must lie within ±1000 (m or rad), got 1e+308 at index (2, 1)",
         lambda t: SampledPath.from_csv(t / "loop.csv", 6),
         lambda t: ["repeat", "--path", "csv", "--csv", str(t / "loop.csv")], inputs=_csv),
    Case("period * cycles beyond any run", errors.InvalidValueError,
         "period * cycles (the run's theta_max) must be at most 1e+06, got 1e+06 * 2 = 2e+06",
         lambda t: repeat(task(), PseudoInverse(), P1.x0, circle(task(), P1.x0, 0.05, period=1e6), 2),
         lambda t: ["repeat", "--period", "1e6", "--cycles", "2"]),
]
