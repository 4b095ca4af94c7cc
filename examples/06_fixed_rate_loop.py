"""A fixed-rate loop, as extjac has it today: the discrete algorithm, one step a tick.

There is no controller object yet. This script runs a Panda's hand around a 5 cm
circle (one loop a second) at RATE Hz in the two ways that exist: `solve(...,
discrete=True, step=1/RATE)` simulates the loop (Eq. 3 with feed-forward, the
error feedback γ = 0.2 / step), and a Python
loop calls `regulate` once a tick (two Newton iterations to the next target, warm-
started). Neither feeds back on h, so a finite step leaves the leaf at second order:
the drift is small, not zero. Writes OUT/fixed_rate.json.

    python examples/06_fixed_rate_loop.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import extjac
from extjac.quadrature import GaussRule

#: γ Δθ of the discrete loop: the share of the task error corrected in one tick (below 2).
GAIN_PER_TICK = 0.2
#: A tick run as a regulation: two Newton iterations to the next target.
TICK = extjac.RegulateOptions(max_iterations=2, tolerance=1e-12)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 Hz, one loop")
    parser.add_argument("--out", type=Path, default=Path("examples-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rate, loops = (100, 1) if args.quick else (1000, 3)
    dt = 1.0 / rate

    panda = extjac.load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    hand = extjac.FrameTaskMap(panda, "panda_hand", "log")  # zxz is at its gimbal lock here
    x0 = panda.x_reference
    box = extjac.Region.around(x0, 0.3, panda.lower_limits, panda.upper_limits)
    fit = extjac.fit_variational(hand, box, extjac.MonomialBasis.full(7, 2), GaussRule(4))
    loop = extjac.circle(hand, x0, radius=0.05, period=1.0)
    report = {}
    for inverse in (extjac.PseudoInverse(), extjac.ExtendedJacobian(fit.augmenter)):
        options = extjac.SolveOptions(gamma=GAIN_PER_TICK / dt, theta_max=float(loops), discrete=True, step=dt)
        traj = extjac.solve(hand, inverse, x0, loop, options)
        x = x0.copy()
        for tick in range(1, rate * loops + 1):
            x = extjac.regulate(hand, inverse, x, loop(tick * dt)[0], TICK).x
        report[inverse.name] = {"solve_status": traj.status.value,
                                "solve_drift": float(np.linalg.norm(traj.x_final - x0)),
                                "regulate_drift": float(np.linalg.norm(x - x0))}
        print(f"{inverse.name:12} solve: {traj.status} drift {report[inverse.name]['solve_drift']:.1e} rad;"
              f" a regulate a tick: drift {report[inverse.name]['regulate_drift']:.1e} rad")
    (args.out / "fixed_rate.json").write_text(json.dumps({"rate_hz": rate, "loops": loops, **report}, indent=1))


if __name__ == "__main__":
    main()
