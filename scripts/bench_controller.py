"""The fixed-rate controller's step, timed call by call from Python.

The loop of the controller's example: the Franka Panda's hand (full pose, ZXZ angles
unless ``--chart`` says otherwise) on a 5 cm circle at 1 kHz from its reference pose,
each design stepping ``--steps`` targets; one ``Controller.step(y)`` per target, timed
alone. Beside it, one minimal step of plain Pinocchio from Python for comparison: the
frame Jacobian at one q and a numpy pseudo-inverse solve (no Newton, no checks)::

    python scripts/bench_controller.py [--steps 10000] [--chart zxz] [--repeat 3]

Prints, per design, the median and the 99.9th percentile of a step (µs) and the Newton
iterations a tick took (their mean and range). Each design runs its steps ``--repeat``
times from the start; the pass with the lowest median is shown (on a shared machine the
others measure its load).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import extjac
from extjac.bench.run import fitted_panda_map
from extjac.controller import Controller, ControllerOptions, Posture
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.paths import CirclePath


def timed(call: Callable[[int], object], count: int) -> np.ndarray:
    """Seconds of each of ``count`` calls call(0), call(1), …"""
    out = np.empty(count)
    clock = time.perf_counter_ns
    for i in range(count):
        start = clock()
        call(i)
        out[i] = clock() - start
    return out * 1e-9


def row(label: str, seconds: np.ndarray, note: str = "") -> str:
    us = seconds * 1e6
    return f"{label:<28} {np.median(us):9.2f} {np.quantile(us, 0.999):9.2f}  {note}"


def best(passes: list[np.ndarray]) -> np.ndarray:
    """The pass with the lowest median."""
    return min(passes, key=lambda seconds: float(np.median(seconds)))


def controller_steps(ctl: Controller, x0: np.ndarray, Y: np.ndarray, repeat: int) -> np.ndarray:
    """Seconds of each ctl.step(y) over the targets Y from x0, the best of ``repeat`` passes."""
    passes = []
    for _ in range(repeat):
        ctl.reset(x0)
        passes.append(timed(lambda i: ctl.step(Y[i]), len(Y)))
    return best(passes)


def pinocchio_step(robot: extjac.Robot, frame: str, count: int, repeat: int) -> np.ndarray:
    """The minimal Python step: J at one q (computeFrameJacobian) and dq = pinv(J) e."""
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(frame)
    q = robot.q_from_x(robot.x_reference)
    e = np.full(6, 1e-4)

    def step(_: int) -> object:
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        return np.linalg.pinv(J) @ e

    step(0)
    return best([timed(step, count) for _ in range(repeat)])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10_000, help="steps timed per design (default 10000)")
    parser.add_argument("--chart", default="zxz", help="the orientation chart (default zxz, as the example)")
    parser.add_argument("--repeat", type=int, default=3, help="passes per design, the best shown (default 3)")
    args = parser.parse_args(argv)
    robot = extjac.load_robot("panda", tip="panda_hand")
    task = extjac.FrameTaskMap(robot, "panda_hand", args.chart)
    x0 = task.reference
    augmenter = fitted_panda_map(robot, points=1 << 12)[0]
    path = CirclePath(task.value(x0), 0.05, 1.0, (0, 0, 1))
    Y = path.sample(np.arange(1, args.steps + 1) / 1000.0)[0]
    print(f"Panda hand, {args.chart} angles, 5 cm circle at 1 kHz, {args.steps} steps; core: "
          f"{extjac.backend.core() is not None}")
    print(f"{'':<28} {'median':>9} {'p99.9':>9}  (µs a step)")
    designs = {"pinv": PseudoInverse(), "posture": Posture(), "fitted (extended Jacobian)": ExtendedJacobian(augmenter)}
    for label, design in designs.items():
        ctl = Controller(task, design, ControllerOptions(rate=1000.0), x0)
        it = ctl.run(Y).iterations  # the ticks' iteration counts, and every buffer sized
        seconds = controller_steps(ctl, x0, Y, args.repeat)
        print(row(label, seconds, f"iterations {it.mean():.2f} a tick ({it.min()} to {it.max()})"))
    print(row("pinocchio + numpy pinv", pinocchio_step(robot, "panda_hand", args.steps, args.repeat),
              "one J and one solve"))


if __name__ == "__main__":
    main()
