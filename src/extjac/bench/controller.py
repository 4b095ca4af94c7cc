"""The controller scenario of ``extjac bench``: one fixed-rate tick of extjac against a
minimal Python Pinocchio step and against pink with a posture task, on the same loop.

The loop: the Panda's hand, full pose, a 5 cm horizontal circle of 1 s at 1 kHz, two
loops. The fitted design is the one ``extjac fit`` makes with its defaults for that task
(:func:`~extjac.augmenters.fit_plan.plan_fit`'s box, rule, degree and ω), the design a
user runs. Every solver starts at the same configuration and steps to the same targets; its
drift ‖q(kT) − q(0)‖ after each loop, its velocity norm Σ‖Δq‖²/Δt and its step times
(median and 99.9th percentile, through the Python call a user's loop makes) are
reported, and the ratios of the medians from this one run.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..augmenters.base import Augmenter
from ..augmenters.fit_plan import PlanOptions, plan_fit
from ..controller import Controller, ControllerOptions, Posture
from ..controller.loop import run_loop
from ..inverses import ExtendedJacobian, PseudoInverse
from ..methods import default_fit
from ..paths import CirclePath
from ..robot import Robot
from ..task_maps import FrameTaskMap

__all__ = ["controller_costs", "controller_report", "controller_targets"]

_RATE, _LOOPS, _FRAME = 1000.0, 2, "panda_hand"


def default_design(task: FrameTaskMap) -> tuple[Augmenter, dict[str, Any]]:
    """The variational design ``extjac fit`` makes for ``task`` with its defaults
    (:func:`~extjac.methods.default_fit`), and what it was fitted on (degree, rule, box
    half-width, seconds)."""
    start = time.perf_counter()
    plan = plan_fit(task, PlanOptions())  # once: the design is fitted on it, and it is reported
    design = default_fit(task, plan)
    assert plan.rule is not None
    return design, {"degree": plan.degree, "rule": plan.rule.name, "half_width": plan.half_width,
                    "fit_seconds": time.perf_counter() - start}


def controller_costs(panda: Robot) -> dict[str, Any]:
    """Step times, drift and motion of extjac's controller (pinv, posture, the default fitted
    design), of a minimal Python Pinocchio step and of pink with a posture task (where installed)."""
    task = FrameTaskMap(panda, _FRAME, "log")  # the default chart: zxz is near its gimbal lock at the reference
    x0 = task.reference
    path = CirclePath(task.value(x0), 0.05, 1.0, (0.0, 0.0, 1.0))
    fitted, fitted_on = default_design(task)
    out: dict[str, Any] = {"rate": _RATE, "loops": _LOOPS, "radius": 0.05, "period": 1.0, "fitted": fitted_on,
                           "runs": {}}
    for name, design in (("pinv", PseudoInverse()), ("posture", Posture()), ("fitted", ExtendedJacobian(fitted))):
        result = run_loop(Controller(task, design, ControllerOptions(rate=_RATE), x0), path, _LOOPS)
        out["runs"][name] = {"median_step_us": result.median_step_us, "p999_step_us": result.p999_step_us,
                             "drift": result.drift.tolist(), "velocity_norm": result.velocity_norm,
                             "status": result.status.value}
    ticks = np.arange(1, int(_RATE * _LOOPS) + 1) / _RATE
    positions = path.sample(ticks)[0][:, :3]
    q0 = panda.q_from_x(x0)
    out["runs"]["python_step"] = _python_step(panda, q0, positions)
    pink_run = _pink(panda, q0, positions)
    if pink_run is not None:
        out["runs"]["pink_posture"] = pink_run
    runs = out["runs"]
    fitted_us = runs["fitted"]["median_step_us"]
    out["ratios"] = {"fitted_over_python_step": fitted_us / runs["python_step"]["median_step_us"]}
    if "pink_posture" in runs:
        out["ratios"]["pink_over_fitted"] = runs["pink_posture"]["median_step_us"] / fitted_us
    return out


def _summary(Q: np.ndarray, times: list[float], q0: np.ndarray) -> dict[str, Any]:
    per_loop = int(_RATE)
    drift = [float(np.linalg.norm(Q[k * per_loop] - q0)) for k in range(1, _LOOPS + 1)]
    us = np.array(times) * 1e6
    return {"median_step_us": float(np.median(us)), "p999_step_us": float(np.percentile(us, 99.9)),
            "drift": drift, "velocity_norm": float(np.sum(np.diff(Q, axis=0) ** 2) * _RATE)}


def _python_step(panda: Robot, q0: np.ndarray, positions: np.ndarray) -> dict[str, Any]:
    """One Newton step a tick in plain Python on Pinocchio: the frame's Jacobian and
    placement, the log of the orientation error, a least-squares solve."""
    import pinocchio as pin

    model, data = panda.model, panda.model.createData()
    fid = model.getFrameId(_FRAME)
    pin.framesForwardKinematics(model, data, q0)
    R0 = data.oMf[fid].rotation.copy()
    q, Q, times = q0.copy(), [q0.copy()], []
    for p in positions:
        start = time.perf_counter()
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        M = data.oMf[fid]
        e = np.concatenate((M.translation - p, pin.log3(M.rotation @ R0.T)))
        q = q - np.linalg.lstsq(J, e, rcond=None)[0]
        times.append(time.perf_counter() - start)
        Q.append(q.copy())
    return _summary(np.array(Q), times, q0)


def _pink(panda: Robot, q0: np.ndarray, positions: np.ndarray) -> dict[str, Any] | None:
    """pink (daqp) with a FrameTask and a PostureTask of cost 1e-3, one solve a tick; None
    where pink is not installed."""
    try:
        import pink
        import pinocchio as pin
        from pink.tasks import FrameTask, PostureTask
    except ImportError:
        return None
    config = pink.Configuration(panda.model, panda.model.createData(), q0.copy())
    frame = FrameTask(_FRAME, position_cost=1.0, orientation_cost=1.0)
    posture = PostureTask(cost=1e-3)
    frame.set_target_from_configuration(config)
    posture.set_target(q0.copy())
    R0 = frame.transform_target_to_world.rotation.copy()
    Q, times = [q0.copy()], []
    dt = 1.0 / _RATE
    for p in positions:
        start = time.perf_counter()
        frame.set_target(pin.SE3(R0, p))
        v = pink.solve_ik(config, [frame, posture], dt, solver="daqp")
        config.integrate_inplace(v, dt)
        times.append(time.perf_counter() - start)
        Q.append(config.q.copy())
    return _summary(np.array(Q), times, q0)


def controller_report(data: dict[str, Any]) -> list[str]:
    """The controller scenario's table: per solver its step times, drift and motion."""
    f = data["fitted"]
    box = "its known box" if f["half_width"] is None else f"half-width {f['half_width']:g} rad"
    lines = ["", f"controller: the Panda's hand, full pose, {data['radius']:g} m circle of {data['period']:g} s at "
                 f"{data['rate']:g} Hz, {data['loops']} loops; step time through the Python call; fitted: "
                 f"extjac fit's defaults (degree {f['degree']}, {f['rule']}, {box})",
             f"  {'solver':<14s} {'median':>10s} {'p99.9':>10s} {'drift, last loop':>17s} {'velocity norm':>14s}"]
    for name, r in data["runs"].items():
        lines.append(f"  {name:<14s} {r['median_step_us']:8.2f}us {r['p999_step_us']:8.2f}us {r['drift'][-1]:17.2e} "
                     f"{r['velocity_norm']:14.6f}")
    lines.append("  ratios of the medians: " + ", ".join(f"{k} {v:.3g}x" for k, v in data["ratios"].items()))
    return lines


def controller_targets(data: dict[str, Any], add: Any) -> None:
    """The controller's targets: a step of at most 5 µs, at most 0.1× a minimal Python step,
    at least 50× faster than pink with a posture task, and no more motion than pink's."""
    fitted = data["runs"]["fitted"]
    add("controller: fitted design's step (median, Python call)", fitted["median_step_us"], 5.0,
        fitted["median_step_us"] <= 5.0, "us")
    ratio = data["ratios"]["fitted_over_python_step"]
    add("controller: fitted step / minimal Python Pinocchio step", ratio, 0.1, ratio <= 0.1, "x")
    if "pink_posture" in data["runs"]:
        pink = data["ratios"]["pink_over_fitted"]
        add("controller: pink (posture task) step / fitted step", pink, 50.0, pink >= 50.0, "x")
        more = 100.0 * (fitted["velocity_norm"] / data["runs"]["pink_posture"]["velocity_norm"] - 1.0)
        add("controller: fitted velocity norm above pink posture task's", more, 0.0, more <= 0.0, "%")
