"""``extjac bench`` (and ``scripts/bench.py``): every measurement in one run.

Prints a table and writes JSON (``--json``): the local and global IK scenarios on
the Panda against the peers, per-step costs on POLYCRANK and the Panda with their
ratios to a minimal Pinocchio step, design costs, Table 1 wall times, how a fit
scales (chunk-sum throughput against degree and dof, 1 against 2 Dask workers) and
the whole ``extjac reproduce``; then each performance target, met or missed, from
the ratios of this run.
"""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import backend
from ..augmenters import Augmenter, MonomialBasis, fit_variational
from ..augmenters.geometric import GeometricAugmenter
from ..augmenters.geometric_settings import DH_CHOICES, GeometricSettings
from ..errors import InvalidValueError
from ..paper import polycrank as pc
from ..quadrature import Region, SobolRule
from ..robot import Robot, load_robot
from ..task_maps import FrameTaskMap
from . import costs
from .controller import controller_costs, controller_report, controller_targets
from .fit_scale import FitScaleConfig, fit_scale
from .peers import EXTJAC_NAMES, PEER_NAMES, PeerUnavailable, make_solver
from .problems import PANDA_LOCKED, make_problems
from .scenarios import run_scenario

__all__ = ["PANDA_LOCKED", "SCENARIOS", "WORKING_HALF_WIDTH", "BenchConfig", "fitted_panda_map", "run"]

#: The IK scenarios on the Panda.
SCENARIOS = ("local", "global", "controller")
#: Half-width (rad) of the box around the Panda's home posture the map is fitted on
#: (and the local scenario's working box): a wider box contains configurations
#: where the automatic leaf normalisation of ω is singular, which the fit refuses.
WORKING_HALF_WIDTH = 1.0


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def fitted_panda_map(robot: Robot, points: int = 1 << 16) -> tuple[Augmenter, Region, float]:
    """A degree-2 variational map for the Panda hand on the working box; (map, box, seconds)."""
    task = FrameTaskMap(robot, "panda_hand", "log")
    region = Region.around(robot.x_reference, WORKING_HALF_WIDTH, robot.lower_limits, robot.upper_limits)
    t0 = time.perf_counter()
    fit = fit_variational(task, region, MonomialBasis.full(7, 2), SobolRule(points))
    return fit.augmenter, region, time.perf_counter() - t0


def _machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "date": datetime.date.today().isoformat(),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "system": f"{platform.system()} {platform.release()}",
    }


@dataclass(frozen=True)
class BenchConfig:
    """What one ``extjac bench`` run measures.

    Attributes:
        problems: Problems per scenario.
        seed: Seed of the problem sets.
        scenarios: IK scenarios on the Panda (``SCENARIOS``; empty: only the costs).
        solvers: Solvers to compare (``EXTJAC_NAMES + PEER_NAMES``).
        steps: Measure the per-step costs.
        design: Measure the fits and Table 1.
        reproduce: Time the whole ``extjac reproduce``.
        tracking: Time ``repeat`` with the compiled core and with the Python reference.
        fit_scale: Measure how a fit scales (:mod:`~extjac.bench.fit_scale`), with ``design``
            only: these are fit timings too, so ``--skip-design`` skips them.
        fit_scale_sizes: Its sizes.
    """

    problems: int = 200
    seed: int = 0
    scenarios: tuple[str, ...] = SCENARIOS
    solvers: tuple[str, ...] = EXTJAC_NAMES + PEER_NAMES
    steps: bool = True
    design: bool = True
    reproduce: bool = True
    tracking: bool = True
    fit_scale: bool = True
    fit_scale_sizes: FitScaleConfig = field(default_factory=FitScaleConfig)

    def __post_init__(self) -> None:
        if self.problems < 1:
            raise InvalidValueError(f"--problems must be at least 1, got {self.problems}")
        unknown = [s for s in self.solvers if s not in EXTJAC_NAMES + PEER_NAMES]
        if unknown:
            raise InvalidValueError(
                f"unknown solver {unknown[0]!r}; solvers: {', '.join(EXTJAC_NAMES + PEER_NAMES)}"
            )


def run(config: BenchConfig) -> dict[str, Any]:
    """Run what ``config`` asks for; returns the JSON-ready results."""
    results: dict[str, Any] = {"machine": _machine(), "backend": backend.active(), "scenarios": {}, "skipped": {}}
    panda = load_robot("panda", lock_joints=list(PANDA_LOCKED))
    _log("fitting the Panda's degree-2 map on the working box ...")
    fitted, region, fit_seconds = fitted_panda_map(panda)
    results["panda_map"] = {"half_width": WORKING_HALF_WIDTH, "fit_seconds": fit_seconds,
                            "lower": region.lower.tolist(), "upper": region.upper.tolist()}
    _log("import time ...")
    results["import"] = time_import()
    if set(config.scenarios) - {"controller"}:
        _run_scenarios(config, panda, fitted, region, results)
    if "controller" in config.scenarios:
        _log("controller: fixed-rate loops against a minimal Python step and pink ...")
        results["controller"] = controller_costs(panda)
    if config.steps:
        _log("per-step costs ...")
        results["steps"] = _step_costs(panda, fitted)
    if config.tracking:
        _log("tracking (repeat, 10 loops), compiled core and Python ...")
        results["tracking"] = costs.tracking_costs()
    if config.design:
        _log("design costs and Table 1 ...")
        results["design"] = costs.design_costs()
        results["table1_seconds"] = costs.table1_costs()
    if config.design and config.fit_scale:
        _log("fit scale: chunk-sum throughput, 1 and 2 workers ...")
        results["fit_scale"] = fit_scale(config.fit_scale_sizes, log=_log)
    if config.reproduce:
        _log("the whole 'extjac reproduce' ...")
        results["reproduce"] = _time_reproduce()
    results["targets"] = targets(results)
    return results


def _run_scenarios(config: BenchConfig, panda: Robot, fitted: Augmenter, region: Region,
                   results: dict[str, Any]) -> None:
    with tempfile.TemporaryDirectory(prefix="extjac-bench-") as workdir:
        solvers = []
        for name in config.solvers:
            try:
                solvers.append(make_solver(name, panda, "panda_hand", 1e-6, workdir, fitted))
            except PeerUnavailable as exc:
                results["skipped"][name] = str(exc)
                _log(f"skipping {name}: {exc}")
        for scenario in (s for s in config.scenarios if s != "controller"):
            problems = make_problems(panda, "panda_hand", scenario, config.problems, config.seed,
                                     working_box=(region.lower, region.upper))
            _log(f"{scenario}: {problems.description}")
            runs = run_scenario(problems, solvers, progress=_log)
            results["scenarios"][scenario] = {
                "description": problems.description,
                "tolerance": problems.tolerance,
                "runs": [r.to_dict() for r in runs],
                "batch": {name: _batch(problems, panda, aug) for name, aug in (("pinv", None), ("fitted", fitted))},
            }


def _batch(problems: Any, panda: Robot, augmenter: Augmenter | None) -> dict[str, Any]:
    """The batched entry point on a problem set, every answer verified like the peers'."""
    from ..inverses import ExtendedJacobian, PseudoInverse
    from .problems import verify

    task = FrameTaskMap(panda, problems.frame, "log")
    inverse = PseudoInverse() if augmenter is None else ExtendedJacobian(augmenter)
    targets = np.array([task.target(t) for t in problems.targets])
    out = costs.batch_costs(task, inverse, np.array(problems.seeds), targets, problems.tolerance)
    fid = panda.frame_id(problems.frame)
    answers = out.pop("answers")
    out["success_rate"] = float(np.mean([verify(panda, fid, panda.q_from_x(x), t, problems.tolerance).success
                                         for x, t in zip(answers, problems.targets, strict=True)]))
    return out


def _step_costs(panda: Robot, fitted: Augmenter) -> dict[str, Any]:
    polycrank = load_robot("polycrank")
    p1 = pc.PROBLEM_1
    tool = FrameTaskMap(polycrank, "tool", "zxz")
    # the paper's leaf coordinate x4 with ω through Pinocchio (what the core runs); the
    # zero-leaf through Problem 1's start: the paper's (x3 = x6 = x7 = 0) lies where the
    # chart-free Jacobian loses rank and ω through Pinocchio cannot be normalised
    steps = {
        "polycrank": costs.step_costs(
            tool, np.array(p1.x0), np.array(p1.target), pc.eq28_augmenter(),
            {dh: GeometricAugmenter(tool, np.array(p1.x0), pc.LEAF_COORDINATE, GeometricSettings(dh=dh))
             for dh in DH_CHOICES},
        )
    }
    hand = FrameTaskMap(panda, "panda_hand", "log")
    x = panda.x_reference + 0.1
    y = hand.value(panda.x_reference + 0.3)
    geo: dict[str, Augmenter] = {dh: GeometricAugmenter(hand, panda.x_reference, settings=GeometricSettings(dh=dh))
                                 for dh in DH_CHOICES}
    steps["panda"] = costs.step_costs(hand, x, y, fitted, geo, inner=120)
    return steps


#: What ``import extjac`` loads besides itself: its share of the import time is the difference.
_DEPENDENCIES = "import numpy, scipy.linalg, scipy.integrate, scipy.optimize, scipy.spatial.transform, pinocchio"


def time_import(runs: int = 5) -> dict[str, float]:
    """Median wall time (s) of ``import extjac`` in a new interpreter, of importing its
    heavy dependencies alone, and of an empty interpreter, over ``runs`` runs each."""
    def median_of(code: str) -> float:
        times = []
        for _ in range(runs):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
        return float(np.median(times))

    return {"extjac": median_of("import extjac"), "dependencies": median_of(_DEPENDENCIES),
            "interpreter": median_of("pass")}


def _time_reproduce() -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="extjac-reproduce-") as out:
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "extjac", "reproduce", "--out", out],
                              capture_output=True, text=True, check=False)
        return {"seconds": time.perf_counter() - t0, "exit_code": done.returncode}


def _run_of(results: dict[str, Any], scenario: str, name: str) -> dict[str, Any] | None:
    for r in results.get("scenarios", {}).get(scenario, {}).get("runs", []):
        if r["solver"] == name:
            return r
    return None


def _fastest_peer(results: dict[str, Any], scenario: str) -> dict[str, Any] | None:
    """The peer with the smallest median among those that solved every problem."""
    runs = [r for r in results.get("scenarios", {}).get(scenario, {}).get("runs", [])
            if r["solver"] in PEER_NAMES and r["success_rate"] == 1.0]
    return min(runs, key=lambda r: r["median_us"]) if runs else None


def targets(results: dict[str, Any]) -> list[dict[str, Any]]:
    """Each performance target: the measured value, the bound, met or not."""
    out: list[dict[str, Any]] = []

    def add(what: str, value: float, bound: float, met: bool, unit: str = "") -> None:
        out.append({"target": what, "measured": value, "bound": bound, "met": bool(met), "unit": unit})

    _ik_targets(results, add)
    if "controller" in results:
        controller_targets(results["controller"], add)
    for robot, st in results.get("steps", {}).items():
        geometric_bound = 10.0 if robot == "polycrank" else 50.0
        for name in ("pinv", "extended_polynomial"):
            add(f"{robot}: {name} step / minimal Pinocchio step", st[f"{name}_ratio"], 0.3,
                st[f"{name}_ratio"] <= 0.3, "x")
        # judged on the default ("auto": the sensitivity in the core); fd and sensitivity are reported too
        ratio = st["geometric_auto_ratio"]
        add(f"{robot}: geometric (default Dh) step / minimal Pinocchio step", ratio, geometric_bound,
            ratio <= geometric_bound, "x")
    for case, tr in results.get("tracking", {}).items():
        add(f"tracking {case}: Python time / core time (repeat, {tr['cycles']} loops)", tr["speedup"], 10.0,
            tr["speedup"] >= 10.0, "x")
    design = results.get("design")
    if design:
        t = design["eq28_fit"]["seconds"]
        add("Eq. 28 fit", t, 5.0, t <= 5.0, "s")
        if "panda_degree2_fit_python" in design:
            gain = design["panda_degree2_fit"]["points_per_second"] / design["panda_degree2_fit_python"][
                "points_per_second"]
            add("Panda degree-2 fit: core points/s / Python points/s", gain, 5.0, gain >= 5.0, "x")
    _fit_scale_targets(results, add)
    rep = results.get("reproduce")
    if rep:
        add("extjac reproduce", rep["seconds"], 60.0, rep["seconds"] <= 60.0 and rep["exit_code"] == 0, "s")
    return out


def _fit_scale_targets(results: dict[str, Any], add: Any) -> None:
    """The fit on 2 workers at least 1.5x faster than on 1 (judged as measured, on a shared machine too:
    the report's worker CPU utilisation says whether the cores were free), and the same sums."""
    speedup = results.get("fit_scale", {}).get("speedup", {})
    if "2" in speedup.get("speedup", {}):
        s = speedup["speedup"]["2"]
        add("fit on 2 workers / on 1 (speed-up of the chunk sums)", s, 1.5, s >= 1.5, "x")
    if "max_relative_difference" in speedup:
        diff = speedup["max_relative_difference"]
        add("fit on workers: sums / this process's sums (max relative difference)", diff, 1e-12, diff <= 1e-12)


def _ik_targets(results: dict[str, Any], add: Any) -> None:
    """The local IK targets: every answer right, and extjac at most half the fastest peer's median."""
    fastest = _fastest_peer(results, "local")
    for name in EXTJAC_NAMES:
        mine = _run_of(results, "local", name)
        if mine is None or name.endswith("-python"):
            continue
        add(f"local: {name} success", mine["success_rate"], 1.0, mine["success_rate"] == 1.0)
        if fastest:
            ratio = mine["median_us"] / fastest["median_us"]
            add(f"local: {name} median / fastest peer ({fastest['solver']}) median", ratio, 0.5, ratio <= 0.5, "x")
    for name, batch in results.get("scenarios", {}).get("local", {}).get("batch", {}).items():
        add(f"local: batched {name} success", batch["success_rate"], 1.0, batch["success_rate"] == 1.0)


def format_report(results: dict[str, Any]) -> str:
    """The printed tables."""
    m = results["machine"]
    lines = [f"extjac bench — {m['date']}, {m['cpu']}, {m['cores']} cores, Python {m['python']}, {m['system']}, "
             f"backend {results.get('backend', '?')}"]
    for scenario, data in results.get("scenarios", {}).items():
        runs = data["runs"]
        trac = next((r for r in runs if r["solver"] == "trac-ik"), None)
        lines += ["", f"{scenario} scenario: {data['description']}",
                  f"tolerance {data['tolerance']:g} m and rad, every answer checked with Pinocchio",
                  f"  {'solver':<17s} {'median':>10s} {'p90':>10s} {'success':>8s} {'vs trac-ik':>10s}  library"]
        for r in runs:
            rel = f"{r['median_us'] / trac['median_us']:9.2f}x" if trac else "         -"
            lines.append(f"  {r['solver']:<20s} {r['median_us']:8.1f}us {r['p90_us']:8.1f}us "
                         f"{100 * r['success_rate']:7.1f}% {rel}  {r['library']}")
        for name, b in data.get("batch", {}).items():
            per_core = ", ".join(f"{k.split('_')[1]} thread(s) {v['solves_per_second_per_core']:,.0f}/s per core"
                                 for k, v in b.items() if k.startswith("threads_"))
            lines.append(f"  batched regulate_many ({name}): {per_core}; verified {100 * b['success_rate']:.1f}%")
    for robot, st in results.get("steps", {}).items():
        lines += ["", f"one step on {robot} (median; ratio to the minimal Pinocchio step)",
                  f"  minimal Pinocchio step       {st['minimal_pinocchio_us']:9.1f} us"]
        for name in ("pinv", "extended_polynomial", "geometric_auto", "geometric_fd", "geometric_sensitivity"):
            for label in (name, f"{name}_python"):
                if f"{label}_us" in st:
                    lines.append(f"  {label:<28s} {st[label + '_us']:9.1f} us  {st[label + '_ratio']:7.2f}x")
    if results.get("tracking"):
        lines += ["", "tracking: repeat, 10 loops of a 5 cm circle (median)"]
        for case, tr in results["tracking"].items():
            lines.append(f"  {case:<18s} core {tr['core_seconds']:7.3f} s  Python {tr['python_seconds']:7.3f} s  "
                         f"{tr['speedup']:6.1f}x  (drift {tr['drift_core']:.2e} / {tr['drift_python']:.2e} rad)")
    if "design" in results:
        d = results["design"]
        lines += ["", "design costs (median of 3)"]
        for name, f in d.items():
            lines.append(f"  {name:<20s} {f['seconds']:7.2f} s  {f['points']:>9d} points  "
                         f"{f['points_per_second'] / 1e6:6.2f} M points/s")
        lines.append("  Table 1 columns (both problems): " + ", ".join(
            f"{k} {v:.3f} s" for k, v in results["table1_seconds"].items()))
    if "controller" in results:
        lines += controller_report(results["controller"])
    if "fit_scale" in results:
        lines += _fit_scale_report(results["fit_scale"])
    if "import" in results:
        imp = results["import"]
        lines.append(f"  import extjac: {imp['extjac']:.2f} s in a new interpreter (numpy, scipy and Pinocchio "
                     f"alone {imp['dependencies']:.2f} s, the interpreter {imp['interpreter']:.2f} s; medians)")
    if "reproduce" in results:
        lines.append(f"  extjac reproduce (whole job): {results['reproduce']['seconds']:.1f} s "
                     f"(exit {results['reproduce']['exit_code']})")
    if results.get("skipped"):
        lines += ["", "skipped: " + "; ".join(f"{k}: {v}" for k, v in results["skipped"].items())]
    if results.get("targets"):
        lines += ["", "targets (from this run)"]
        for t in results["targets"]:
            lines.append(f"  [{'met' if t['met'] else 'MISSED'}] {t['target']}: {t['measured']:.3g}{t['unit']} "
                         f"(bound {t['bound']:g}{t['unit']})")
    return "\n".join(lines)


def _fit_scale_report(fs: dict[str, Any]) -> list[str]:
    """The fit-scale table: throughput per (robot, degree), then 1 against 2 workers."""
    lines = ["", f"fit scale: chunk sums of the moments of ω, this process ({fs['threads']} thread(s) for ω), "
                 "median; flop rate = the cost model's flops of the chunks / seconds",
             f"  {'robot':<7s} {'deg':>3s} {'K':>5s} {'A':>5s} {'n':>3s} {'r':>2s} {'d':>3s} {'points':>7s} "
             f"{'seconds':>8s} {'points/s':>10s} {'GFlop/s':>8s}"]
    for t in fs["throughput"]:
        lines.append(f"  {t['robot']:<7s} {t['degree']:3d} {t['K']:5d} {t['A']:5d} {t['n']:3d} {t['r']:2d} {t['d']:3d} "
                     f"{t['points']:7d} {t['seconds']:8.3f} {t['points_per_second']:10,.0f} "
                     f"{t['flop_rate'] / 1e9:8.2f}")
    sp = fs["speedup"]
    if "skipped" in sp:
        return [*lines, f"  workers: skipped ({sp['skipped']})"]
    lines.append(f"  {sp['robot']} degree {sp['degree']} (K = {sp['K']}), {sp['points']} points in {sp['chunks']} "
                 f"chunks: this process {sp['in_process_seconds']:.2f} s")
    for r in sp["runs"]:
        lines.append(f"    {r['workers']} worker(s): {r['seconds']:6.2f} s  {sp['speedup'][str(r['workers'])]:5.2f}x  "
                     f"start-up {r['startup_seconds']:5.2f} s  CPU utilisation {r['worker_cpu_utilisation']:4.2f}  "
                     f"max rel. diff {r['max_relative_difference']:.1e}")
    return lines
