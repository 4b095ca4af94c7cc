"""Worked example: make the Panda repeatable around a pick-and-place loop.

The hand goes from a pick pose up, over and down to a place pose 20 cm away and
back, orientation held, cycle after cycle. With the pseudo-inverse the arm drifts
in its null space every cycle; an extended Jacobian with an augmenting map fitted
around the loop comes back to the same joints, at about the pseudo-inverse's joint
velocity.

    python scripts/panda_pick_and_place.py [--out DIR] [--cycles 10]

Steps: load the robot (fingers locked), describe the loop as a closed task path,
run one pseudo-inverse cycle to see where the joints go, fit a degree-2 map on a box
around that, then compare drift and velocity norm over the cycles, and write a
figure and an animation page.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import extjac
from extjac.augmenters import MonomialBasis, fit_variational
from extjac.cyclic import repeat
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.methods import MethodOptions, make_inverse
from extjac.paths import FunctionPath
from extjac.quadrature import GaussRule, Region
from extjac.viz.meshcat import write_animation_html
from extjac.viz.plots import plot_repeatability


def pick_and_place_loop(task, x0, width=0.20, lift=0.10, period=10.0) -> FunctionPath:
    """A closed, smooth loop of the hand: pick (start) → over → place (+width in y) → back lower.

    With φ = 2π θ / period: y = (width/2)(1 − cos φ), z = lift (0.65 sin² φ + 0.35 sin φ):
    the hand carries the part over an arc of height ``lift`` and returns empty along a
    lower arc (0.3 lift), so the loop encloses an area. (A loop that retraces its own
    way out would not show drift: the pseudo-inverse retraces it too.)
    """
    y0 = task.value(x0)
    w = 2 * np.pi / period

    def loop(theta):
        phi = w * theta
        y, dy = y0.copy(), np.zeros_like(y0)
        y[1] += 0.5 * width * (1 - np.cos(phi))
        y[2] += lift * (0.65 * np.sin(phi) ** 2 + 0.35 * np.sin(phi))
        dy[1] = 0.5 * width * w * np.sin(phi)
        dy[2] = lift * w * (0.65 * np.sin(2 * phi) + 0.35 * np.cos(phi))
        return y, dy

    return FunctionPath(loop, m=task.m, period=period)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="panda-example", help="output directory")
    parser.add_argument("--cycles", type=int, default=10)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    robot = extjac.load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    task = extjac.FrameTaskMap(robot, "panda_hand", "zxz")
    x0 = robot.x_reference
    loop = pick_and_place_loop(task, x0)

    # Where do the joints go along the loop? One pseudo-inverse cycle, plus a margin.
    first = repeat(task, PseudoInverse(), x0, loop, cycles=1)
    visited = first.trajectory.x
    region = Region.around(0.5 * (visited.min(0) + visited.max(0)),
                           0.5 * (visited.max(0) - visited.min(0)) + 0.15,
                           robot.lower_limits, robot.upper_limits)
    fit = fit_variational(task, region, MonomialBasis.full(7, 2), GaussRule(4))
    fit.augmenter.save(out / "panda_loop.json")

    methods = {
        "pinv": PseudoInverse(),
        "fitted": ExtendedJacobian(fit.augmenter, name="fitted"),
        "nonoptimal": make_inverse("nonoptimal", task, MethodOptions(seed=3)),
    }
    results = {name: repeat(task, inv, x0, loop, args.cycles) for name, inv in methods.items()}

    print(f"Panda, pick-and-place loop (20 cm, lift 10 cm), {args.cycles} cycles")
    print(f"fitted map: {len(fit.augmenter.basis)} monomials over {region}, E(h)/|omega|^2 = {fit.relative_error:.3g}")
    print(f"{'method':<11s} {'status':<10s} {'velocity norm':>14s} {'vs pinv':>8s} {'drift after last cycle':>23s}")
    pinv_norm = results["pinv"].velocity_norm
    for name, r in results.items():
        last = f"{r.drift[-1]:.2e} rad" if r.drift.size else "-"
        relative = r.velocity_norm / pinv_norm - 1
        print(f"{name:<11s} {r.status:<10s} {r.velocity_norm:14.4f} {relative:+8.1%} {last:>23s}")
    plot_repeatability({k: v.drift for k, v in results.items() if v.drift.size}, out / "panda_drift.png",
                       title="Panda pick-and-place: drift after each cycle")
    two = {k: repeat(task, methods[k], x0, loop, 2).trajectory for k in ("pinv", "fitted")}
    write_animation_html(robot, two, out / "panda_loop.html", frame="panda_hand", layout="side-by-side")
    print(f"wrote {out / 'panda_drift.png'}, {out / 'panda_loop.html'}, {out / 'panda_loop.json'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
