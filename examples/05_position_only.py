"""A partial task: the position of the Panda's hand only.

With the `position` chart the task is 3-D on 7 joints, redundancy r = 4: the design's
h has four components. The script fits one over a box around the reference, then
tracks a 2 cm circle of the hand with it and with the pseudo-inverse.

    python examples/05_position_only.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import extjac
from extjac.quadrature import GaussRule


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a coarser rule and fewer loops")
    parser.add_argument("--out", type=Path, default=Path("examples-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    panda = extjac.load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    where = extjac.FrameTaskMap(panda, "panda_hand", chart="position")
    print(f"task m = {where.m} on n = {where.n} joints: r = {where.redundancy}")
    x0 = panda.x_reference
    box = extjac.Region.around(x0, 0.3, panda.lower_limits, panda.upper_limits)
    fit = extjac.fit_variational(where, box, extjac.MonomialBasis.full(7, 2), GaussRule(3 if args.quick else 5))
    loop = extjac.circle(where, x0, radius=0.02)
    report = {}
    for inverse in (extjac.PseudoInverse(), extjac.ExtendedJacobian(fit.augmenter)):
        r = extjac.repeat(where, inverse, x0, loop, cycles=2 if args.quick else 5)
        report[r.method] = {"status": r.status.value, "velocity_norm": r.velocity_norm, "drift": r.drift.tolist()}
        print(f"{r.method:12} {r.status:10} velocity norm {r.velocity_norm:.6f}  drift {r.drift[-1]:.1e} rad")
    (args.out / "position_only.json").write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
