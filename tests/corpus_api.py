"""Bad-input cases: inverses, task maps, quadrature, region checks, method options.

The argparse checks of the CLI may answer some of these before the library does:
``cli_fragment`` then holds the part both messages share (the parameter's name).
"""

from __future__ import annotations

import argparse

import numpy as np

import extjac
from corpus import P1, Case, d_with, region_args, task
from extjac import errors
from extjac.augmenters import MonomialBasis, fit_variational
from extjac.augmenters.geometric import GeometricAugmenter
from extjac.cli import animate
from extjac.cli.fit import _leaf_option
from extjac.inverses import PseudoInverse
from extjac.methods import MethodOptions
from extjac.quadrature import GaussRule, Region, SobolRule, get_rule


def _chain15(tmp):
    from chain_robot import write_chain

    write_chain(tmp, 15)


def _gauss_fit_on_chain15(tmp):
    """A tensor Gauss rule of 8 nodes a coordinate over the 13 coordinates ω depends on."""
    robot = extjac.load_robot(str(tmp / "chain15.urdf"))
    chain_task = extjac.FrameTaskMap(robot, "tool", "zxz")
    region = Region.around(chain_task.reference, 0.2, robot.lower_limits, robot.upper_limits)
    return fit_variational(chain_task, region, MonomialBasis.full(15, 2), GaussRule(8))


BOUND = "must be within ±1000 (MAX_COORDINATE; joint coordinates in rad or m)"


def _out(tmp):
    return ["--out", str(tmp / "h.json")]


CASES: list[Case] = [
    Case("region bound of 1e308", errors.RegionError, f"region bounds {BOUND}: x1 has [0, 1e+308]",
         lambda t: Region(*d_with(0, lo=0.0, hi=1e308)),
         lambda t: ["fit", *_out(t), *region_args(*d_with(0, lo=0.0, hi=1e308))]),
    Case("region bound of -1e200", errors.RegionError, f"region bounds {BOUND}: x3 has [-1e+200, 1.5]",
         lambda t: Region(*d_with(2, lo=-1e200, hi=1.5)),
         lambda t: ["fit", *_out(t), *region_args(*d_with(2, lo=-1e200, hi=1.5))]),
    Case("box centre beyond the coordinate bound", errors.InvalidValueError, f"center {BOUND}: x2 has 5000",
         lambda t: Region.around([0.5, 5000, 0.5, 0.5, 0.5, 0.5, 0.5], 0.1),
         lambda t: ["fit", *_out(t), "--center", "0.5", "5000", *["0.5"] * 5]),
    Case("zero-leaf of 1e308", errors.InvalidValueError, f"zero_leaf {BOUND}: x1 has 1e+308",
         lambda t: MethodOptions(zero_leaf=(1e308, 0, 0, 0, 0, 0, 0)),
         lambda t: ["solve", "--method", "geometric", "--zero-leaf", "1e308", *["0"] * 6]),
    Case("zero-leaf of a geometric augmenter beyond the bound", errors.InvalidValueError,
         f"zero_leaf {BOUND}: x7 has -2000",
         lambda t: GeometricAugmenter(task(), (*P1.x0[:6], -2000.0)),
         lambda t: ["solve", "--method", "geometric", "--zero-leaf", *[str(v) for v in P1.x0[:6]], "-2000"]),
    Case("animate with both --serve and --out", errors.InvalidValueError,
         "give --out FILE.html for a static page or --serve for a live viewer, not both",
         lambda t: animate.run(argparse.Namespace(serve=True, out=str(t / "both.html"))),
         lambda t: ["animate", "--serve", "--out", str(t / "both.html")]),
    Case("--leaf repeated", errors.InvalidValueError,
         "--leaf needs 1 distinct leaf coordinate(s) (the redundancy of the task, 1-based), got 4 4",
         lambda t: _leaf_option([4, 4], task().redundancy), lambda t: ["fit", *_out(t), "--leaf", "4", "4"]),
    Case("--leaf with more coordinates than the redundancy", errors.InvalidValueError,
         "--leaf needs 1 distinct leaf coordinate(s) (the redundancy of the task, 1-based), got 1 2",
         lambda t: _leaf_option([1, 2], task().redundancy),
         lambda t: ["fit", *_out(t), "--omega", "task", "--leaf", "1", "2"]),
    Case("cond_max not a number", errors.InvalidValueError, "cond_max must be a finite number > 1",
         lambda t: PseudoInverse(cond_max=float("nan")), lambda t: ["solve", "--cond-max", "nan"],
         cli_fragment="cond_max"),
    Case("cond_max of zero", errors.InvalidValueError, "cond_max must be a finite number > 1",
         lambda t: MethodOptions(cond_max=0.0), lambda t: ["solve", "--cond-max", "0"], cli_fragment="cond_max"),
    Case("cond_max negative", errors.InvalidValueError, "cond_max must be a finite number > 1",
         lambda t: MethodOptions(cond_max=-1.0), lambda t: ["solve", "--cond-max", "-1"], cli_fragment="cond_max"),
    Case("negative seed", errors.InvalidValueError, "seed must be an integer ≥ 0, got -1",
         lambda t: MethodOptions(seed=-1), lambda t: ["solve", "--method", "nonoptimal", "--seed", "-1"],
         cli_fragment="seed must be"),
    Case("damping that overflows", errors.InvalidValueError,
         "damping must be a finite number in [0.0, 1000000.0], got 1e+200",
         lambda t: MethodOptions(damping=1e200), lambda t: ["solve", "--method", "geometric", "--damping", "1e200"],
         cli_fragment="argument --damping: damping must be finite and in [0, 1e+06], got 1e+200"),
    Case("damping that overflows, pinv", errors.InvalidValueError,
         "damping must be a finite number in [0.0, 1000000.0]",
         lambda t: PseudoInverse(damping=1e200), lambda t: ["solve", "--damping", "1e200"],
         cli_fragment="argument --damping: damping must be finite and in [0, 1e+06], got 1e+200"),
    Case("RK4 steps above the limit", errors.InvalidValueError, "steps must be an integer in [1, 100000], got 500000",
         lambda t: MethodOptions(steps=500_000), lambda t: ["solve", "--method", "geometric", "--steps", "500000"],
         cli_fragment="steps must be"),
    Case("NaN in the zero-leaf", errors.InvalidValueError, "zero_leaf: all values must be finite, got nan",
         lambda t: MethodOptions(zero_leaf=(np.nan, *P1.x0[1:])),
         lambda t: ["solve", "--method", "geometric", "--zero-leaf", "nan"] + [str(v) for v in P1.x0[1:]]),
    Case("negative Gauss size", errors.InvalidValueError, "points must be an integer in [2, 2147483648], got -5",
         lambda t: get_rule("gauss", -5),
         lambda t: ["fit", "--rule", "gauss", "--points", "-5", "--out", str(t / "h.json")],
         cli_fragment="points must be"),
    Case("one Sobol point", errors.InvalidValueError, "points must be an integer in [2, 2147483648], got 1",
         lambda t: SobolRule(1), lambda t: ["fit", "--rule", "sobol", "--points", "1", "--out", str(t / "h.json")],
         cli_fragment="points must be at least 2, got 1"),
    Case("box centre of the wrong length", errors.ShapeError, "center: expected 7 values",
         lambda t: Region.around([0.5, 0.5, 0.5], 0.5, task().joint_limits.lower, task().joint_limits.upper),
         lambda t: ["fit", "--center", "0.5", "0.5", "0.5", "--out", str(t / "h.json")]),
    Case("tensor Gauss rule over 13 coordinates of a 15-joint chain", errors.InvalidValueError,
         "above the limit of 2147483648 (MAX_RULE_POINTS); use fewer points per axis, another rule (sobol)",
         _gauss_fit_on_chain15,
         lambda t: ["fit", "--robot", str(t / "chain15.urdf"), "--frame", "tool", "--rule", "gauss",
                    "--out", str(t / "h.json")],
         inputs=_chain15),
]
