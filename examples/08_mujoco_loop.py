"""A repeatable controller driving a simulated Panda: the loop closed through MuJoCo.

The fixed-rate controller (1 kHz) tracks a 5 cm circle of the hand, orientation held,
one loop a second; a computed-torque law (kp = 400, kd = 40) makes a MuJoCo Panda built
from the same model follow the commanded joints. Prints the simulated joints' loop-to-
loop difference ‖q(kT) − q((k−1)T)‖ after each loop for the fitted design, the
pseudo-inverse and the posture baseline, and writes them to OUT/mujoco_loop.json.
Needs the ``sim`` extra.

    python examples/08_mujoco_loop.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import extjac
from extjac.bench.run import fitted_panda_map
from extjac.controller import Controller, ControllerOptions, Posture
from extjac.paths import CirclePath
from extjac.sim import run_simulated_loop

RATE = 1000  # Hz, one tick a MuJoCo step


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 loops instead of 10")
    parser.add_argument("--out", type=Path, default=Path("examples-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    loops = 3 if args.quick else 10

    panda = extjac.load_robot("panda", tip="panda_hand")  # fingers locked
    hand = extjac.FrameTaskMap(panda, "panda_hand", "zxz")  # full pose: m = 6 on n = 7
    x0 = hand.reference
    targets, _ = CirclePath(hand.value(x0), 0.05, 1.0, (0, 0, 1)).sample(np.arange(1, loops * RATE + 1) / RATE)
    designs = {"fitted": extjac.ExtendedJacobian(fitted_panda_map(panda, points=1 << 12)[0]),
               "pinv": extjac.PseudoInverse(), "posture": Posture()}
    report = {}
    for name, design in designs.items():
        controller = Controller(hand, design, ControllerOptions(rate=float(RATE)), x0)
        run = run_simulated_loop(controller, targets, RATE, kp=400.0, kd=40.0)
        report[name] = [float(d) for d in run.loop_differences]
        print(f"{name:8} loop-to-loop {' '.join(f'{d:.1e}' for d in report[name])} rad;"
              f" tracking {run.tracking_error[-1]:.1e} rad")
    (args.out / "mujoco_loop.json").write_text(json.dumps({"rate_hz": RATE, "loops": loops, **report}, indent=1))


if __name__ == "__main__":
    main()
