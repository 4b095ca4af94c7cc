"""Benchmarks of the inverse-kinematics core on POLYCRANK.

Reports medians over repeats measured in one run (the machine is shared and noisy):

* one IK step: one evaluation of dx/dθ = −γ J#(x)(k(x) − y_d), i.e. the task map
  (Pinocchio placement, Jacobian, ZXZ chart) plus the right inverse, for the
  pseudo-inverse and the extended Jacobian with Eq. 28; and its parts;
* the wall time of each Table 1 column that exists (both problems, γ = 1, θmax = 10)
  and of the whole table (pinv + Eq. 28: the target is under 2 s);
* the variational fits: Eq. 28 over D with the closed-form ω and the default graded
  rule (target ≤ 5 s), and a degree-2 fit for Panda through Pinocchio with 2^17 Sobol
  points (target ≤ 30 s), with points per second for both.

Usage::

    python scripts/bench.py [--repeats 7] [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time


import extjac
from extjac import polycrank as pc
from extjac.augmenters import MonomialBasis, fit_variational
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.quadrature import Region, SobolRule
from extjac.methods import make_inverse
from extjac.solver import solve


def _median_time(fn, repeats: int, inner: int) -> float:
    """Median over ``repeats`` of the mean time of ``inner`` calls (s)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner)
    return statistics.median(times)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="extjac benchmarks on POLYCRANK")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--inner", type=int, default=500, help="calls per repeat for per-step timings")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--skip-fits", action="store_true", help="only the IK core")
    args = parser.parse_args(argv)

    robot = extjac.load_robot("polycrank")
    task = extjac.FrameTaskMap(robot, "tool", "zxz")
    x, y = pc.PROBLEM_1.x0, pc.PROBLEM_1.target
    pinv, ext = PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter())
    k, J = task.value_and_jacobian(x, reference=y)
    e = k - y

    def step(inv):
        kk, JJ = task.value_and_jacobian(x, reference=y)
        return inv.apply(x, JJ, -(kk - y))

    results = {
        "task_map_us": 1e6 * _median_time(lambda: task.value_and_jacobian(x, reference=y), args.repeats, args.inner),
        "pinv_apply_us": 1e6 * _median_time(lambda: pinv.apply(x, J, e), args.repeats, args.inner),
        "eq28_apply_us": 1e6 * _median_time(lambda: ext.apply(x, J, e), args.repeats, args.inner),
        "pinv_step_us": 1e6 * _median_time(lambda: step(pinv), args.repeats, args.inner),
        "eq28_step_us": 1e6 * _median_time(lambda: step(ext), args.repeats, args.inner),
    }
    results["eq28_over_pinv_step"] = results["eq28_step_us"] / results["pinv_step_us"]
    # the geometric design: one IK step needs Dh, i.e. the characteristic ODE at 2n
    # points (fd) or with its variational equation (sensitivity); paper: 19.6 / 7.8 ms
    for dh in ("fd", "sensitivity"):
        geo = ExtendedJacobian(pc.geometric_augmenter(dh=dh))
        results[f"geometric_{dh}_step_us"] = 1e6 * _median_time(lambda: step(geo), args.repeats, max(5, args.inner // 20))

    columns = {}
    for method in ("pinv", "geometric", "eq28", "nonoptimal"):
        times = []
        for _ in range(max(3, args.repeats // 2)):
            t0 = time.perf_counter()
            for p in pc.PROBLEMS.values():
                traj = solve(task, make_inverse(method, task), p.x0, p.target)
                assert traj.status == "completed", traj.message
            times.append(time.perf_counter() - t0)
        columns[method] = statistics.median(times)
    results["table1_column_s"] = columns
    results["table1_pinv_eq28_s"] = columns["pinv"] + columns["eq28"]

    if not args.skip_fits:
        fits = {}
        basis = MonomialBasis.full(7, 2)
        times, points = [], 0
        for _ in range(3):
            fit = fit_variational(task, pc.region_d(), basis, codistribution=pc.codistribution())
            times.append(fit.wall_time)
            points = fit.system.n_points
        fits["eq28_closed_form"] = {"seconds": statistics.median(times), "points": points,
                                    "points_per_second": points / statistics.median(times)}
        panda = extjac.load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
        hand = extjac.FrameTaskMap(panda, "panda_hand", "zxz")
        region = Region.around(panda.x_reference, 0.5, panda.lower_limits, panda.upper_limits)
        times = []
        for _ in range(3):
            fit = fit_variational(hand, region, basis, SobolRule(1 << 17))
            times.append(fit.wall_time)
        t = statistics.median(times)
        fits["panda_pinocchio"] = {"seconds": t, "points": fit.system.n_points,
                                   "points_per_second": fit.system.n_points / t}
        results["fits"] = fits

    if args.json:
        print(json.dumps(results))
        return 0
    print("POLYCRANK, medians of repeats in this run")
    print(f"  task map k, J (Pinocchio + ZXZ)   {results['task_map_us']:8.1f} us")
    print(f"  pseudo-inverse apply              {results['pinv_apply_us']:8.1f} us")
    print(f"  extended Jacobian apply (Eq. 28)  {results['eq28_apply_us']:8.1f} us")
    print(f"  one IK step, pinv                 {results['pinv_step_us']:8.1f} us")
    print(f"  one IK step, Eq. 28               {results['eq28_step_us']:8.1f} us  "
          f"({results['eq28_over_pinv_step']:.2f} x pinv)")
    for dh in ("fd", "sensitivity"):
        print(f"  one IK step, geometric ({dh:<11s}) {results[f'geometric_{dh}_step_us'] / 1e3:8.2f} ms")
    for method, t in columns.items():
        print(f"  Table 1 column {method:<11s} (both problems)  {t:6.3f} s")
    print(f"  Table 1, pinv + Eq. 28            {results['table1_pinv_eq28_s']:6.3f} s  (target < 2 s)")
    for name, f in results.get("fits", {}).items():
        target = "5" if name.startswith("eq28") else "30"
        print(f"  fit {name:<18s} {f['seconds']:7.2f} s  {f['points']:>9d} points  "
              f"{f['points_per_second'] / 1e6:6.2f} M points/s  (target <= {target} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
