"""How close ``extjac fit --plan`` comes to the fit it plans: estimate against measurement.

For each configuration the script runs ``extjac fit ... --plan --json`` (its estimate
of the whole command's wall time and peak resident set, and how long the plan itself
took), then the same fit for real ``--repeats`` times in fresh processes, each timed
from the parent (wall time, and the child's own peak resident set from ``wait4``),
and prints a table of the estimates, the medians measured and their ratios
(estimate / measured; 1 is exact, within 0.5 to 2 is the goal): the whole command's,
and the fit's alone (the plan's estimate on 1 worker against the ``wall_time`` the
fit reports, its own time without the start-up, the robot, the region and the leaf). The load average of
the machine before and after is printed too: on a shared machine the medians absorb
some of it, not all.

``--calibrate`` measures instead the constants the model stores
(:mod:`extjac.augmenters.fit_timing`): M's solve, t_K = α K² + β K³ + γ K, as the fit
runs it (assembly, Cholesky factor, eigenvalues, solve, E(h), the map back to
monomials) for full bases of degree 2 to 5 in 7 to 14 coordinates, fitted by least
squares on the relative error; σ per element of the exact monomial assembly; and ε,
the tear-down after the fit over the time before it (the three robots' defaults).

    python scripts/plan_accuracy.py [--repeats 3] [--only panda baxter talos] [--json out.json]
    python scripts/plan_accuracy.py --calibrate
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

PANDA = ["--robot", "panda", "--tip", "panda_hand"]
BAXTER = ["--robot", "baxter", "--tip", "left_gripper", "--tip", "right_gripper"]
TALOS = ["--robot", "talos", "--tip", "gripper_left_base_link"]

#: (name, robot options, fit options): the defaults, and a fit that costs seconds.
CONFIGS: list[tuple[str, list[str], list[str]]] = [
    ("panda", PANDA, []),
    ("panda", PANDA, ["--degree", "4", "--rule", "sobol", "--points", "262144"]),
    ("baxter", BAXTER, []),
    ("baxter", BAXTER, ["--degree", "3"]),
    ("talos", TALOS, []),
    ("talos", TALOS, ["--degree", "3"]),
    ("baxter", BAXTER, ["--degree", "4"]),
]


def _run(argv: list[str]) -> tuple[float, int, str]:
    """Wall time (s), peak resident set (bytes) and stdout of ``extjac`` in a fresh process."""
    started = time.perf_counter()
    child = subprocess.Popen([sys.executable, "-m", "extjac", *argv], stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL, text=True)
    assert child.stdout is not None
    out = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    wall = time.perf_counter() - started
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise SystemExit(f"extjac {' '.join(argv)} exited {child.returncode}")
    return wall, int(usage.ru_maxrss) * 1024, out  # ru_maxrss is in KiB on Linux


def measure(robot: list[str], options: list[str], repeats: int, directory: Path) -> dict[str, Any]:
    """The plan's estimate and the medians of ``repeats`` real fits."""
    plan_wall, _, out = _run(["fit", *robot, *options, "--plan", "--json"])
    plan = json.loads(out)["plan"]
    walls, peaks, fits = [], [], []
    for _ in range(repeats):
        wall, peak, out = _run(["fit", *robot, *options, "--out", str(directory / "fit.json"), "--json"])
        walls.append(wall)
        peaks.append(peak)
        fits.append(json.loads(out)["wall_time"])  # fit_variational's own wall time
    # a plan of before the whole command was estimated: its estimate was the fit's, its memory the working set
    seconds = plan.get("command_seconds", plan["seconds"]["1"])
    peak_bytes = plan.get("peak_rss_bytes", plan["total_bytes"])
    wall, peak, fit = statistics.median(walls), statistics.median(peaks), statistics.median(fits)
    return {"options": " ".join(options) or "defaults", "K": plan["basis_size"], "points": plan["points"],
            "estimate_seconds": seconds, "seconds": wall, "seconds_all": walls,
            "time_ratio": seconds / wall, "estimate_fit_seconds": plan["seconds"]["1"], "fit_seconds": fit,
            "fit_ratio": plan["seconds"]["1"] / fit, "estimate_peak_bytes": peak_bytes, "peak_bytes": peak,
            "memory_ratio": peak_bytes / peak, "plan_seconds": plan_wall,
            "sample_seconds": (plan.get("times") or {}).get("sample_seconds")}


def _samples(row: dict[str, Any]) -> str:
    return "" if row.get("sample_seconds") is None else f" ({row['sample_seconds']:.2f} s)"


def table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    lines = ["| robot | options | K | points | command est. / measured | ratio | fit alone | ratio "
             "| peak RSS est. / measured | ratio | --plan (its samples) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['robot']} | {r['options']} | {r['K']} | {r['points']} | "
                     f"{r['estimate_seconds']:.2f} s / {r['seconds']:.2f} s | {r['time_ratio']:.2f} | "
                     f"{r['estimate_fit_seconds']:.2f} s / {r['fit_seconds']:.2f} s | {r['fit_ratio']:.2f} | "
                     f"{r['estimate_peak_bytes'] / 2**20:.0f} / {r['peak_bytes'] / 2**20:.0f} MiB | "
                     f"{r['memory_ratio']:.2f} | {r['plan_seconds']:.2f} s{_samples(r)} |")
    return "\n".join(lines)


#: Full bases (n, degree) the K-side constants are fitted over.
BASES = [(7, 2), (14, 2), (7, 3), (9, 3), (7, 4), (14, 3), (9, 4), (7, 5), (9, 5), (14, 4)]

_EXIT = """
import sys, time
from extjac.cli import main
code = main(sys.argv[1:])
sys.stdout.flush()
print(f"ENDED {time.time()!r}", file=sys.stderr)
raise SystemExit(code)
"""


def _median_seconds(f: Any, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        f()
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def _k_side_row(n: int, degree: int, repeats: int) -> dict[str, float]:
    """The K-side of a fit of a full basis, timed as the fit runs it, and the monomial assembly."""
    import numpy as np

    from extjac.augmenters.fit_timing import stiffness_elements
    from extjac.augmenters.legendre import legendre_stiffness
    from extjac.augmenters.monomials import MonomialBasis
    from extjac.augmenters.ritz import RitzSystem, _exact_stiffness
    from extjac.quadrature import Region

    basis = MonomialBasis.full(n, degree)
    region = Region(-0.5 * np.ones(n), 0.5 * np.ones(n))
    E, K = basis.exponents, len(basis)
    N = np.random.default_rng(0).standard_normal((2, K))

    def solve() -> None:
        M = legendre_stiffness(E, region.lower, region.upper)
        system = RitzSystem(basis, M, N, 1.0, region, {}, 0, None, "legendre")  # type: ignore[arg-type]
        f = system.solve()
        system.error(f)
        system.monomial_coefficients(f)

    S = stiffness_elements(E)
    monomial = _median_seconds(lambda: _exact_stiffness(E, region.lower, region.upper), 1 if S > 1e7 else repeats)
    return {"n": n, "degree": degree, "K": K, "seconds": _median_seconds(solve, repeats), "S": S,
            "monomial_seconds": monomial}


def _exit_fraction(robot: list[str], directory: Path) -> float:
    """The tear-down after a default fit (s) over the time before it (the plan's time so far)."""
    _, _, out = _run(["fit", *robot, "--plan", "--json"])
    so_far = json.loads(out)["plan"]["times"]["so_far_seconds"]
    argv = [sys.executable, "-c", _EXIT, "fit", *robot, "--out", str(directory / "fit.json"), "--json"]
    done = subprocess.run(argv, capture_output=True, text=True, check=True)
    ended = time.time()
    mark = [line for line in done.stderr.splitlines() if line.startswith("ENDED ")][-1]
    return (ended - float(mark.split()[1])) / so_far


def calibrate(repeats: int) -> None:
    """Print the measurements and the constants fitted to them."""
    import numpy as np
    import scipy.optimize

    rows = [_k_side_row(n, d, repeats) for n, d in BASES]
    K = np.array([r["K"] for r in rows], dtype=float)
    t = np.array([r["seconds"] for r in rows])
    design = np.stack([K**2, K**3, K], axis=1) / t[:, None]  # relative error: each row over its time
    coefficients, _ = scipy.optimize.nnls(design, np.ones(K.size))
    sigma = statistics.median(r["monomial_seconds"] / r["S"] for r in rows)
    print("| n | degree | K | t_K measured | model | S | monomial assembly | model |")
    print("|---|---|---|---|---|---|---|---|")
    for r, k, model in zip(rows, K, design @ coefficients * t, strict=True):
        print(f"| {r['n']} | {r['degree']} | {int(k)} | {r['seconds']:.4f} s | {model:.4f} s | {r['S']:.3g} | "
              f"{r['monomial_seconds']:.4f} s | {sigma * r['S']:.4f} s |")
    with tempfile.TemporaryDirectory() as tmp:
        exits = [_exit_fraction(robot, Path(tmp)) for _, robot, options in CONFIGS if not options]
    print(f"\nK_SECONDS = ({coefficients[0]:.2g}, {coefficients[1]:.2g}, {coefficients[2]:.2g})")
    print(f"MONOMIAL_STIFFNESS_SECONDS = {sigma:.2g}")
    print(f"EXIT_FRACTION = {statistics.median(exits):.2g}  (each: {', '.join(f'{e:.3f}' for e in exits)})")
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; medians of {repeats}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--only", nargs="*", default=None, help="robots to run (default: all)")
    p.add_argument("--json", default=None, help="also write the rows to this JSON file")
    p.add_argument("--calibrate", action="store_true", help="measure the model's stored constants instead")
    args = p.parse_args()
    if args.calibrate:
        calibrate(args.repeats)
        return
    rows = []
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory() as tmp:
        for name, robot, options in CONFIGS:
            if args.only and name not in args.only:
                continue
            row = {"robot": name, **measure(robot, options, args.repeats, Path(tmp))}
            rows.append(row)
            print(f"{name} {row['options']}: {row['time_ratio']:.2f} (time), {row['memory_ratio']:.2f} (memory)",
                  file=sys.stderr, flush=True)
    print(table(rows))
    print(f"\nload average {load:.2f} before, {os.getloadavg()[0]:.2f} after, on {os.cpu_count()} cores; "
          f"medians of {args.repeats}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
