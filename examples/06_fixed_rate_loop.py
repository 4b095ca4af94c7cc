"""A fixed-rate loop: the Panda's hand around a 5 cm circle (one loop a second) at RATE Hz,
run by extjac's controller for the pseudo-inverse, the posture baseline and a fitted
design. Each tick is a Newton solve to the next target with feedback on the task and
on h, so the fitted design comes back to its start after every loop. Writes
OUT/fixed_rate.json.

    python examples/06_fixed_rate_loop.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import extjac
from extjac.controller import Controller, ControllerOptions, Posture
from extjac.controller.loop import run_loop
from extjac.quadrature import GaussRule


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 Hz, two loops")
    parser.add_argument("--out", type=Path, default=Path("examples-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rate, loops = (100.0, 2) if args.quick else (1000.0, 3)

    panda = extjac.load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    hand = extjac.FrameTaskMap(panda, "panda_hand", "log")  # zxz is at its gimbal lock at the reference
    x0 = panda.x_reference
    box = extjac.Region.around(x0, 0.3, panda.lower_limits, panda.upper_limits)
    fit = extjac.fit_variational(hand, box, extjac.MonomialBasis.full(7, 2), GaussRule(4))
    loop = extjac.circle(hand, x0, radius=0.05, period=1.0)  # θ in seconds
    report = {}
    for name, design in (("pinv", extjac.PseudoInverse()), ("posture", Posture()),
                         ("fitted", extjac.ExtendedJacobian(fit.augmenter))):
        result = run_loop(Controller(hand, design, ControllerOptions(rate=rate), x0), loop, loops)
        report[name] = {"status": result.status.value, "drift": result.drift.tolist(),
                        "velocity_norm": result.velocity_norm, "max_position_error": result.max_position_error}
        print(f"{name:8} {result.status}: drift after each loop " + " ".join(f"{d:.1e}" for d in result.drift)
              + f" rad, velocity norm {result.velocity_norm:.4f}")
    (args.out / "fixed_rate.json").write_text(json.dumps({"rate_hz": rate, "loops": loops, **report}, indent=1))


if __name__ == "__main__":
    main()
