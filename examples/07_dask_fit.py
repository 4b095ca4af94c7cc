"""A variational fit on Dask workers (a local cluster on 127.0.0.1).

Fits the same Panda design in this process and on WORKERS single-threaded Dask
worker processes (`extjac fit --workers N` on the command line; the `dask` extra);
the chunks' sums are added in the order of the chunks, so the coefficients agree to
rounding. The cluster is closed when the fit ends. Saves OUT/panda_h_dask.json.

    python examples/07_dask_fit.py [--quick] [--workers N] [--out DIR]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import extjac  # quick: its names load on first use

#: Seconds to wait for the local cluster's workers to start.
STARTUP_TIMEOUT = 120.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a coarser rule")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("examples-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    # imported here, not above: each worker process starts by importing this script, and
    # should not load numpy and Pinocchio twice on the way
    import numpy as np

    from extjac.cluster import open_runner
    from extjac.quadrature import GaussRule

    panda = extjac.load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    hand = extjac.FrameTaskMap(panda, "panda_hand", "log")
    box = extjac.Region.around(panda.x_reference, 0.5, panda.lower_limits, panda.upper_limits)
    basis, rule = extjac.MonomialBasis.full(7, 2), GaussRule(4 if args.quick else 8)

    started = time.perf_counter()
    here = extjac.fit_variational(hand, box, basis, rule)
    print(f"this process: {time.perf_counter() - started:.2f} s")
    started = time.perf_counter()
    # each worker process imports numpy and Pinocchio as it starts: on a busy machine that
    # takes longer than the default wait
    with open_runner(workers=args.workers, timeout=STARTUP_TIMEOUT) as runner:  # on 127.0.0.1
        on_dask = extjac.fit_variational(hand, box, basis, rule, runner=runner)
    print(f"{args.workers} Dask workers: {time.perf_counter() - started:.2f} s (starting the cluster included)")
    difference = float(np.max(np.abs(on_dask.augmenter.coefficients - here.augmenter.coefficients)))
    print(f"largest coefficient difference {difference:.1e}")
    print(f"saved {on_dask.augmenter.save(args.out / 'panda_h_dask.json')}")


if __name__ == "__main__":
    main()
