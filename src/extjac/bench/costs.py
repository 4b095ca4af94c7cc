"""Per-step and design costs, each with its ratio to a baseline measured in the same run.

Per-step costs: one step of the solvers' loop, dx = J#(x)(−(k(x) − y_d)) — the task
map at one configuration (one Pinocchio call, the chart) and the right inverse —
for the pseudo-inverse, an extended Jacobian with a polynomial h, and the geometric
design with both ways of computing Dh. The baseline is a minimal hand-written
Pinocchio step: the frame Jacobian, the placement error (position, log3) and
Jᵀ (J Jᵀ)⁻¹ e with numpy — what a Pinocchio user writes first, with no checks (a
test checks that it is a Newton step).

Timings are medians over repeats of the mean of many calls (the machine is shared).
"""

from __future__ import annotations

import contextlib
import gc
import statistics
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import pinocchio as pin

    from ..augmenters import Augmenter
    from ..inverses import RightInverse
    from ..robot import Robot
    from ..task_maps import FrameTaskMap, TaskMap

__all__ = ["batch_costs", "design_costs", "interleaved_times", "step_costs", "table1_costs", "tracking_costs"]


def _minimal_pinocchio_step(robot: Robot, frame_id: int, q: np.ndarray, target: pin.SE3) -> Callable[[], np.ndarray]:
    """The baseline: frame Jacobian + placement error + numpy solve."""
    import pinocchio as pin

    model, data = robot.model, robot.model.createData()
    p_d, R_d = target.translation.copy(), target.rotation.copy()
    LWA = pin.LOCAL_WORLD_ALIGNED

    def step() -> np.ndarray:
        J = pin.computeFrameJacobian(model, data, q, frame_id, LWA)
        M = data.oMf[frame_id]
        # world-frame error log3(R R_dᵀ), matching the world-aligned Jacobian's rows
        e = np.concatenate([M.translation - p_d, pin.log3(M.rotation @ R_d.T)])
        return -J.T @ np.linalg.solve(J @ J.T, e)

    return step


def _extjac_step(task: TaskMap, inverse: RightInverse, x: np.ndarray, y: np.ndarray,
                 python: bool = False) -> Callable[[], np.ndarray]:
    """One step of the solvers (:func:`extjac.solver.step.one_step`), with the backend
    in use or the Python reference."""
    from .. import backend
    from ..solver.step import one_step

    if not python:
        return lambda: one_step(task, inverse, x, y)[0].dx

    def step() -> np.ndarray:
        with backend.use("python"):
            return one_step(task, inverse, x, y)[0].dx

    return step


def step_costs(task: FrameTaskMap, x: np.ndarray, y_goal: np.ndarray, polynomial: Augmenter,
               geometric: dict[str, Augmenter], repeats: int = 21, inner: int = 200) -> dict[str, Any]:
    """Median cost of one step of each algorithm and its ratio to the minimal step.

    Args:
        task: The robot's tool frame and the task's chart (POLYCRANK: the paper's
            ``zxz``; Panda: ``log``); the baseline steps the same frame of the same robot.
        x: The configuration of the step (rad).
        y_goal: The task target y_d.
        polynomial: A polynomial augmenter for the extended-Jacobian step.
        geometric: {"fd": augmenter, "sensitivity": augmenter} for the geometric steps.
        repeats, inner: Timing repeats and calls per repeat (geometric: inner / 40);
            the functions are timed in turn within each repeat (:func:`interleaved_times`).

    Returns:
        {"minimal_pinocchio_us", "<name>_us", "<name>_ratio", ...}.
    """
    from ..inverses import ExtendedJacobian, PseudoInverse

    robot = task.robot
    q = robot.q_from_x(x)
    target = _se3_of_target(task, y_goal)  # the baseline regulates toward the same placement
    fns: dict[str, tuple[Callable[[], object], int]] = {
        "minimal_pinocchio": (_minimal_pinocchio_step(robot, task.frame_id, q, target), inner),
        "pinv": (_extjac_step(task, PseudoInverse(), x, y_goal), inner),
        "extended_polynomial": (_extjac_step(task, ExtendedJacobian(polynomial), x, y_goal), inner),
        "pinv_python": (_extjac_step(task, PseudoInverse(), x, y_goal, python=True), inner),
        "extended_polynomial_python": (_extjac_step(task, ExtendedJacobian(polynomial), x, y_goal, python=True),
                                       inner),
    }
    for dh, aug in geometric.items():
        fns[f"geometric_{dh}"] = (_extjac_step(task, ExtendedJacobian(aug), x, y_goal), max(3, inner // 20))
        fns[f"geometric_{dh}_python"] = (_extjac_step(task, ExtendedJacobian(aug), x, y_goal, python=True),
                                         max(3, inner // 40))
    samples = interleaved_times(fns, repeats)
    base = samples["minimal_pinocchio"]
    out: dict[str, Any] = {"minimal_pinocchio_us": 1e6 * statistics.median(base)}
    for name in list(fns)[1:]:
        out[f"{name}_us"] = 1e6 * statistics.median(samples[name])
        # the ratio of each repeat, then the median: a burst of load shifts both
        out[f"{name}_ratio"] = statistics.median(t / b for t, b in zip(samples[name], base, strict=True))
    out["geometric_over_pinv"] = {
        dh: statistics.median(t / p for t, p in zip(samples[f"geometric_{dh}"], samples["pinv"], strict=True))
        for dh in geometric
    }
    return out


def tracking_costs(repeats: int = 3, cycles: int = 10) -> dict[str, dict[str, float]]:
    """``repeat`` (``cycles`` loops of a 5 cm circle) with the backend in use and with the
    Python reference, same run: median seconds of each and their ratio, per case."""
    from .. import backend
    from ..cyclic import circle, repeat
    from ..inverses import PseudoInverse
    from ..methods import make_inverse
    from ..paper import polycrank as pc
    from ..robot import load_robot
    from ..task_maps import FrameTaskMap
    from .problems import PANDA_LOCKED

    poly = FrameTaskMap(load_robot("polycrank"), "tool", "zxz")
    panda = load_robot("panda", lock_joints=list(PANDA_LOCKED))
    hand = FrameTaskMap(panda, "panda_hand", "log")
    x_poly, x_panda = np.array(pc.PROBLEM_1.x0), panda.x_reference
    cases = {
        "polycrank_eq28": (poly, make_inverse("eq28", poly), x_poly),
        "polycrank_pinv": (poly, PseudoInverse(), x_poly),
        "panda_pinv": (hand, PseudoInverse(), x_panda),
    }
    out: dict[str, dict[str, float]] = {}
    for name, (task, inverse, x0) in cases.items():
        path = circle(task, x0, 0.05)
        times: dict[str, list[float]] = {"core": [], "python": []}
        drift: dict[str, float] = {}
        for _ in range(repeats):
            for which in ("core", "python"):
                with backend.use(which) if which == "python" or backend.available() else contextlib.nullcontext():
                    t0 = time.perf_counter()
                    result = repeat(task, inverse, x0, path, cycles)
                    times[which].append(time.perf_counter() - t0)
                drift[which] = float(result.drift[-1])
        core, python = statistics.median(times["core"]), statistics.median(times["python"])
        out[name] = {"core_seconds": core, "python_seconds": python, "speedup": python / core,
                     "drift_core": drift["core"], "drift_python": drift["python"], "cycles": cycles}
    return out


def batch_costs(task: FrameTaskMap, inverse: RightInverse, seeds: np.ndarray, targets: np.ndarray,
                tol: float) -> dict[str, Any]:
    """:func:`extjac.batch.regulate_many` over a problem set: solves per second per core,
    with one thread and with one per core; every answer is returned for verification."""
    import os

    from ..batch import regulate_many
    from ..regulation import RegulateOptions

    options = RegulateOptions(tolerance=tol)
    out: dict[str, Any] = {"problems": int(seeds.shape[0])}
    for threads in sorted({1, os.cpu_count() or 1}):
        regulate_many(task, inverse, seeds[:4], targets[:4], options, threads=threads)  # warm-up
        t0 = time.perf_counter()
        batch = regulate_many(task, inverse, seeds, targets, options, threads=threads)
        seconds = time.perf_counter() - t0
        out[f"threads_{threads}"] = {"seconds": seconds, "solves_per_second": seeds.shape[0] / seconds,
                                     "solves_per_second_per_core": seeds.shape[0] / seconds / threads,
                                     "converged": float(np.mean(batch.success))}
        out["answers"] = batch.x
    return out



def interleaved_times(fns: dict[str, tuple[Callable[[], object], int]], repeats: int) -> dict[str, list[float]]:
    """{name: [mean seconds of its calls, one per repeat]}: each repeat times every
    function in turn (calls given per function), so they share the machine's state."""
    for fn, _ in fns.values():
        fn()
    samples: dict[str, list[float]] = {name: [] for name in fns}
    gc.collect()
    gc.disable()
    try:
        for _ in range(repeats):
            for name, (fn, calls) in fns.items():
                t0 = time.perf_counter()
                for _ in range(calls):
                    fn()
                samples[name].append((time.perf_counter() - t0) / calls)
    finally:
        gc.enable()
    return samples


def _se3_of_target(task: FrameTaskMap, y: np.ndarray) -> pin.SE3:
    """The placement whose task coordinates are y (position, then the chart's angles)."""
    import pinocchio as pin
    from scipy.spatial.transform import Rotation

    chart = task.chart
    if chart.name == "log":
        R = pin.exp3(np.asarray(y[3:], float))
    elif chart.n_angles:
        R = Rotation.from_euler(chart.name.upper(), y[3:]).as_matrix()
    else:
        R = np.eye(3)
    return pin.SE3(R, np.asarray(y[:3], float))


def design_costs(repeats: int = 3) -> dict[str, dict[str, float]]:
    """The Eq. 28 fit (closed-form ω, default graded rule) and a Panda degree-2 fit
    through Pinocchio (2^17 Sobol points) with the compiled core and with the Python
    reference, interleaved: median seconds and points per second."""
    from .. import backend
    from ..augmenters import MonomialBasis, fit_variational
    from ..paper import polycrank as pc
    from ..quadrature import Region, SobolRule
    from ..robot import load_robot
    from ..task_maps import FrameTaskMap
    from .problems import PANDA_LOCKED

    out: dict[str, dict[str, float]] = {}
    basis = MonomialBasis.full(7, 2)
    task = FrameTaskMap(load_robot("polycrank"), "tool", "zxz")
    times, points = [], 0
    for _ in range(repeats):
        fit = fit_variational(task, pc.region_d(), basis, codistribution=pc.codistribution())
        times.append(fit.wall_time)
        points = fit.system.n_points
    t = statistics.median(times)
    out["eq28_fit"] = {"seconds": t, "points": points, "points_per_second": points / t}
    panda = load_robot("panda", lock_joints=list(PANDA_LOCKED))
    hand = FrameTaskMap(panda, "panda_hand", "zxz")
    region = Region.around(panda.x_reference, 0.5, panda.lower_limits, panda.upper_limits)
    fit_variational(hand, region, basis, SobolRule(1 << 12))  # warm-up: the core's threads and caches
    fits: dict[str, list[float]] = {"panda_degree2_fit": [], "panda_degree2_fit_python": []}
    for _ in range(repeats):  # interleaved, so that both see the same machine
        for name in fits:
            with backend.use("python") if name.endswith("_python") else contextlib.nullcontext():
                fit = fit_variational(hand, region, basis, SobolRule(1 << 17))
            fits[name].append(fit.wall_time)
    for name, samples in fits.items():
        t = statistics.median(samples)
        out[name] = {"seconds": t, "points": fit.system.n_points, "points_per_second": fit.system.n_points / t}
    return out


def table1_costs(repeats: int = 3) -> dict[str, float]:
    """Wall time (s) of each Table 1 column, both problems, median of repeats."""
    from ..methods import make_inverse
    from ..paper import polycrank as pc
    from ..robot import load_robot
    from ..solver import solve
    from ..task_maps import FrameTaskMap

    task = FrameTaskMap(load_robot("polycrank"), "tool", "zxz")
    out: dict[str, float] = {}
    for method in ("pinv", "eq28", "geometric", "nonoptimal"):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            for p in pc.PROBLEMS.values():
                solve(task, make_inverse(method, task), p.x0, p.target)
            times.append(time.perf_counter() - t0)
        out[method] = statistics.median(times)
    return out
