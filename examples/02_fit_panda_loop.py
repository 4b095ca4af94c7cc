"""Fit a variational design for a Panda and make a loop of its hand repeatable.

Fits a degree-2 augmenting map h over a box around the Panda's reference
configuration (Ritz minimisation of ∫ ‖Dh − ω‖²), saves it to OUT/panda_h.json (the
file `extjac solve|repeat --method` takes), loads it back and tracks a 5 cm circle of
the hand with it.

    python examples/02_fit_panda_loop.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import extjac
from extjac.methods import load_design
from extjac.quadrature import GaussRule


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a coarser rule and fewer loops")
    parser.add_argument("--out", type=Path, default=Path("examples-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    panda = extjac.load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    hand = extjac.FrameTaskMap(panda, "panda_hand", "log")  # 6-D task on 7 joints: r = 1
    x0 = panda.x_reference
    box = extjac.Region.around(x0, 0.3, panda.lower_limits, panda.upper_limits)
    rule = GaussRule(3 if args.quick else 6)
    fit = extjac.fit_variational(hand, box, extjac.MonomialBasis.full(7, 2), rule)
    saved = fit.augmenter.save(args.out / "panda_h.json")
    print(f"fitted {len(fit.augmenter.coefficients_by_name())} coefficients, saved {saved}")

    h = load_design(saved, hand)
    loop = extjac.circle(hand, x0, radius=0.05)
    result = extjac.repeat(hand, extjac.ExtendedJacobian(h), x0, loop, cycles=2 if args.quick else 10)
    print(f"{result.status}: drift after each loop {[f'{d:.1e}' for d in result.drift]} rad")


if __name__ == "__main__":
    main()
