r"""A fixed-rate loop closed through a simulated arm: the controller commands joint
positions tick by tick, a computed-torque law makes the MuJoCo arm follow them.

At tick k the controller steps to the k-th target and commands q_k. The torque held
over the step from t_{k−1} to t_k tracks the command at t_{k−1} with the velocity
and acceleration of the commanded positions' differences (h the tick),

.. math::  q_d = q_{k-1}, \quad \dot q_d = \frac{q_{k-1} - q_{k-2}}{h}, \quad
           \ddot q_d = \frac{q_k - 2 q_{k-1} + q_{k-2}}{h^2},

so only commands already given are used, and the arm starts at rest at the
controller's x with q_{−1} = q_0. A repeatable design commands the same q at the end
of every loop; the arm's joint positions there then come back too, once the start's
transient (e^{−t √K_p} for critical damping) has died out.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_points, integer
from ..controller import Controller
from ..errors import InvalidValueError, SimulationError
from .mujoco_arm import MujocoArm, computed_torque, mujoco_module

__all__ = ["SimulatedLoop", "run_simulated_loop"]


class SimulatedLoop(NamedTuple):
    """What a loop closed through the simulated arm did.

    Attributes:
        q_ends: The simulated joint positions (rad, m; Pinocchio's joint order, an
            unbounded joint's angle unwrapped) at the start and at each loop's end,
            shape (L + 1, n).
        commanded_ends: The controller's commanded joint positions at the same ticks,
            shape (L + 1, n).
        tracking_error: The largest ‖q_sim(t_k) − q_k‖ of each loop (rad, m),
            shape (L,): how far the arm is from the command of the tick it ends.
        peak_torque: The largest |τ_i| of each loop (N·m, N), shape (L,).
    """

    q_ends: np.ndarray
    commanded_ends: np.ndarray
    tracking_error: np.ndarray
    peak_torque: np.ndarray

    @property
    def loop_differences(self) -> np.ndarray:
        """‖q_sim(k T) − q_sim((k − 1) T)‖ for k = 1 … L (rad, m), shape (L,)."""
        return np.linalg.norm(np.diff(self.q_ends, axis=0), axis=1)

    @property
    def commanded_differences(self) -> np.ndarray:
        """The same for the commanded positions: the controller's own loop-to-loop difference."""
        return np.linalg.norm(np.diff(self.commanded_ends, axis=0), axis=1)


def _unwrapped(qpos: np.ndarray, previous: np.ndarray, hinge_unbounded: np.ndarray) -> np.ndarray:
    """qpos with each unbounded joint's angle moved by 2π turns to the one nearest ``previous``."""
    turn = 2.0 * np.pi
    near = previous + np.remainder(qpos - previous + np.pi, turn) - np.pi
    return np.where(hinge_unbounded, near, qpos)


def run_simulated_loop(controller: Controller, targets: ArrayLike, ticks_per_loop: int, kp: ArrayLike = 400.0,
                       kd: ArrayLike = 40.0, arm: MujocoArm | None = None) -> SimulatedLoop:
    """Run the controller through ``targets`` at its rate, closing each tick through
    the simulated arm (one MuJoCo step a tick, the computed torque held over it).

    Args:
        controller: The controller, at its start (the arm starts at rest at its x).
        targets: The task targets, one a tick, shape (K, m); K a multiple of ``ticks_per_loop``.
        ticks_per_loop: Ticks in one loop of the path (≥ 1).
        kp: Position gain of :func:`computed_torque` (s⁻²).
        kd: Velocity gain (s⁻¹).
        arm: The simulated arm (default: a :class:`MujocoArm` of the controller's robot
            with the controller's tick as its step).

    Returns:
        The simulated and commanded joint positions at each loop's end, with the
        tracking errors and peak torques.

    Raises:
        InvalidValueError: Targets that are not whole loops, or an arm of another
            robot or another step than the controller's tick.
        SimulationError: MuJoCo is missing, or the simulated state stopped being finite.
        TrackingError, SingularityError, ChartError: As the controller's tick raises them.
    """
    mujoco = mujoco_module()
    robot = controller.task_map.robot
    period = controller.options.period
    arm = MujocoArm(robot, timestep=period) if arm is None else arm
    _check_arm(arm, controller)
    per_loop = integer(ticks_per_loop, "ticks_per_loop", minimum=1)
    Y, _ = as_points(targets, controller.task_map.m, "targets")
    if Y.shape[0] == 0 or Y.shape[0] % per_loop:
        raise InvalidValueError(f"targets must be whole loops of {per_loop} ticks, got {Y.shape[0]} targets")
    unbounded = np.zeros(robot.nx, dtype=bool)
    unbounded[arm.dof_index[robot.q_layout[1]]] = robot.q_layout[2]
    h = period
    previous = before = arm.qpos_of(robot.q_from_x(controller.state.x))
    arm.reset(robot.q_from_x(controller.state.x))
    q_ends, commanded = [arm.joint_positions()], [previous[arm.dof_index]]
    lag, peak = np.zeros(Y.shape[0]), np.zeros(Y.shape[0])
    for k, y in enumerate(Y):
        command = _unwrapped(arm.qpos_of(controller.step(y)), previous, unbounded)
        tau = computed_torque(arm.model, arm.data, previous, (previous - before) / h,
                              (command - 2.0 * previous + before) / h**2, kp, kd)
        arm.data.qfrc_applied[:] = tau
        mujoco.mj_step(arm.model, arm.data)
        if not np.all(np.isfinite(arm.data.qpos)):
            raise SimulationError(f"the simulated arm's state is not finite after tick {k + 1} "
                                  f"(peak torque {np.max(np.abs(tau)):.3g}); lower the gains or the rate")
        lag[k], peak[k] = np.linalg.norm(arm.data.qpos - command), np.max(np.abs(tau))
        before, previous = previous, command
        if (k + 1) % per_loop == 0:
            q_ends.append(arm.joint_positions())
            commanded.append(previous[arm.dof_index])
    loops = Y.shape[0] // per_loop
    return SimulatedLoop(np.array(q_ends), np.array(commanded), lag.reshape(loops, per_loop).max(axis=1),
                         peak.reshape(loops, per_loop).max(axis=1))


def _check_arm(arm: MujocoArm, controller: Controller) -> None:
    """The arm must simulate the controller's robot with the controller's tick as its step."""
    if arm.robot is not controller.task_map.robot:
        raise InvalidValueError(f"the arm simulates {arm.robot.name}, the controller drives "
                                f"{controller.task_map.robot.name}: build the arm from the controller's robot")
    if not np.isclose(arm.timestep, controller.options.period, rtol=1e-12, atol=0.0):
        raise InvalidValueError(f"the arm steps {arm.timestep:g} s, the controller ticks every "
                                f"{controller.options.period:g} s: build the arm with timestep=1/rate")
