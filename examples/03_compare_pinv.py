"""Compare the pseudo-inverse with the fitted and the geometric designs on one loop.

A Panda's hand tracks a 5 cm circle several times with each right inverse; the script
prints the velocity norm ∫‖dx/dθ‖² dθ (the pseudo-inverse's is the least at every
instant) and the joint drift after the last loop (the extended Jacobians come back),
and draws the drift after each loop into OUT/drift.png.

    python examples/03_compare_pinv.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import extjac
from extjac.quadrature import GaussRule


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two loops")
    parser.add_argument("--out", type=Path, default=Path("examples-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    panda = extjac.load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    hand = extjac.FrameTaskMap(panda, "panda_hand", "log")
    x0 = panda.x_reference
    box = extjac.Region.around(x0, 0.3, panda.lower_limits, panda.upper_limits)
    fit = extjac.fit_variational(hand, box, extjac.MonomialBasis.full(7, 2), GaussRule(4))
    inverses = [extjac.PseudoInverse(), extjac.ExtendedJacobian(fit.augmenter),
                extjac.make_inverse("geometric", hand)]  # its zero-leaf through the reference
    loop = extjac.circle(hand, x0, radius=0.05)
    cycles = 2 if args.quick else 5
    results = [extjac.repeat(hand, inverse, x0, loop, cycles=cycles) for inverse in inverses]

    print(f"{'method':12} {'status':10} {'velocity norm':>14} {'drift':>10}")
    for r in results:
        print(f"{r.method:12} {r.status:10} {r.velocity_norm:14.6f} {r.drift[-1]:10.1e}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    for r in results:
        ax.semilogy(range(1, cycles + 1), r.drift, "o-", label=r.method)
    ax.set(xlabel="loop", ylabel="‖x − x0‖ after the loop [rad]", title="Panda, 5 cm circle of the hand")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "drift.png", dpi=100)
    print(f"wrote {args.out / 'drift.png'}")


if __name__ == "__main__":
    main()
