r"""An extjac augmenting map as a pink task: a repeatable replacement for pink's PostureTask.

pink (``pin-pink``) solves differential IK as one quadratic program a tick: each task
gives an error e(q) and its Jacobian J(q) = ∂e/∂v in the tangent space, and the step Δv
minimises Σ ‖W (J Δv + α e)‖² (W = diag(cost), α the gain). An extended Jacobian design
h: R^n → R^r (r = n − m) enters the same way, with

.. math::

    e(q) = h(x(q)) - h_0, \qquad J(q) = Dh(x(q)) \, T,

where x(q) = T v(q) + c are extjac's joint coordinates (:class:`~extjac.robot.JointMap`;
v(q) = q ⊖ q_neutral, so ∂x/∂v = T) and h₀ = h(x₀) the value the task holds. Beside a
pink FrameTask on the m = 6 pose rows, the stacked system [J_frame; Dh] is square and
regular: the motion is the extended Jacobian algorithm's, and q comes back to x₀
whenever the pose does (repeatable), where a PostureTask only pulls towards x₀.

This module imports pink (install the ``pink`` extra); ``import extjac`` does not.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pink.exceptions import TargetNotSet
from pink.tasks import Task

from .._validation import as_point, check_finite, describe, real
from ..augmenters.base import Augmenter
from ..errors import AugmenterError, ExtjacError, InvalidValueError, ShapeError
from ..robot import Robot

__all__ = ["ExtendedJacobianTask", "TargetNotSetError"]


class TargetNotSetError(ExtjacError, TargetNotSet):
    """The task's error was asked for before its target h₀ was set (an extjac error and
    pink's ``TargetNotSet`` both, so either ``except`` catches it)."""


class ExtendedJacobianTask(Task):
    r"""Hold an augmenting map h(x) at its value h₀: the extended Jacobian rows of pink's QP.

    Error and Jacobian (pink's convention: the QP asks J Δv = −α e):

    .. math::

        e(q) = h(x(q)) - h_0 \in \mathbb{R}^r, \qquad
        J(q) = Dh(x(q)) \, T \in \mathbb{R}^{r \times n_v}.

    Use it in place of pink's ``PostureTask`` beside a ``FrameTask`` of the frame the map
    was designed for, with the target taken at the start configuration::

        task = ExtendedJacobianTask(augmenter, robot)
        task.set_target_from_configuration(configuration)
        for target in poses:
            frame_task.set_target(target)
            for _ in range(2):  # two Newton iterations a tick
                v = pink.solve_ik(configuration, [frame_task, task], dt, solver="daqp")
                configuration.integrate_inplace(v, dt)

    One ``solve_ik`` a tick is one linearisation of the square system [e_frame; e_h] = 0
    (one Newton iteration from the last tick's configuration): it leaves a residual of
    order ‖Δv‖² each tick: at a loop's end q is about 5e-7 rad from its start (on a 5 cm
    circle of the Panda hand a second at 1 kHz), the same after every loop. The
    recommended use is two ``solve_ik`` a tick to the same target (a second Newton
    iteration, what extjac's :class:`~extjac.controller.Controller` does): the residual
    falls to round-off: q comes back to ~1e-13 rad and the pose is tracked to ~1e-13.

    Args:
        augmenter: The map h (r × n), e.g. a fit's ``augmenter`` or
            ``ExtendedJacobian(aug).augmenter``; its n is the robot's.
        robot: The extjac robot whose Pinocchio model pink's configurations use (for the
            joint coordinates x(q) and the map T of ∂x/∂v).
        cost: Weight per row of e, [cost] per unit of h: a number, or r numbers, ≥ 0.
        gain: Task gain α ∈ [0, 1] (1: dead-beat).
        lm_damping: pink's Levenberg–Marquardt damping scale, ≥ 0 (unitless).

    Attributes:
        augmenter: The map h.
        robot: The robot.
        target: h₀, shape (r,), or None until set.

    Raises:
        InvalidValueError: Not an Augmenter or Robot, a map for another joint count, or a
            bad cost, gain or damping.
        AugmenterError: A map made for another robot (when it names one).
    """

    def __init__(self, augmenter: Augmenter, robot: Robot, cost: float | ArrayLike = 1.0, gain: float = 1.0,
                 lm_damping: float = 0.0) -> None:
        if not isinstance(augmenter, Augmenter):
            raise InvalidValueError(f"augmenter must be an extjac Augmenter (for an ExtendedJacobian: its .augmenter), "
                                    f"got {type(augmenter).__name__}")
        if not isinstance(robot, Robot):
            raise InvalidValueError(f"robot must be an extjac Robot, got {type(robot).__name__}")
        if augmenter.n != robot.nx:
            raise InvalidValueError(f"augmenter made for n = {augmenter.n} joints cannot serve robot {robot.name!r} "
                                    f"with n = {robot.nx}")
        if augmenter.info.robot and augmenter.info.robot != robot.name:
            raise AugmenterError(f"augmenter made for robot {augmenter.info.robot!r} cannot serve robot {robot.name!r}")
        super().__init__(cost=_cost(cost, augmenter.r), gain=real(gain, "gain", minimum=0.0, maximum=1.0),
                         lm_damping=real(lm_damping, "lm_damping", minimum=0.0))
        self.augmenter = augmenter
        self.robot = robot
        self.target: np.ndarray | None = None
        self._T = np.array(robot.joint_map.matrix, dtype=float)
        self._names = list(robot.model.names)
        # where q = q_neutral + T⁻¹ (x − c) exactly, x(q) is one product (the hot path)
        self._affine = robot.q_is_affine_in_x

    def set_target(self, target: ArrayLike) -> None:
        """Hold h at ``target``.

        Args:
            target: h₀, shape (r,), finite.

        Raises:
            ShapeError, InvalidValueError: Not r finite numbers.
        """
        h0 = as_point(target, self.augmenter.r, "target").copy()
        h0.setflags(write=False)
        self.target = h0

    def set_target_from_configuration(self, configuration: Any) -> None:
        """Hold h at its value at a pink configuration: h₀ = h(x(q)).

        Args:
            configuration: A ``pink.Configuration`` of the robot's model.
        """
        self.set_target(self.augmenter.value(self._x(configuration)))

    def compute_error(self, configuration: Any) -> np.ndarray:
        r"""The task error e(q) = h(x(q)) − h₀, shape (r,) (units of h).

        Raises:
            TargetNotSetError: No target was set.
            InvalidValueError: The configuration is of another model.
        """
        if self.target is None:
            raise TargetNotSetError("ExtendedJacobianTask has no target: call set_target_from_configuration "
                                    "(or set_target) first")
        return np.asarray(self.augmenter.value(self._x(configuration)), dtype=float) - self.target

    def compute_jacobian(self, configuration: Any) -> np.ndarray:
        r"""The task Jacobian J(q) = Dh(x(q)) T = ∂e/∂v, shape (r, n_v).

        Raises:
            TargetNotSetError: No target was set (as pink's tasks do).
            InvalidValueError: The configuration is of another model.
        """
        if self.target is None:
            raise TargetNotSetError("ExtendedJacobianTask has no target: call set_target_from_configuration "
                                    "(or set_target) first")
        x = self._x(configuration)
        return np.asarray(self.augmenter.differential_one(x), dtype=float) @ self._T

    def _x(self, configuration: Any) -> np.ndarray:
        """x(q) of a pink configuration, after checking it is of the robot's model."""
        model = configuration.model
        if model is not self.robot.model and (model.nq != self.robot.nq or model.nv != self.robot.nx
                                              or list(model.names) != self._names):
            raise InvalidValueError(f"configuration of a model with nq = {model.nq}, nv = {model.nv} cannot be "
                                    f"mapped to robot {self.robot.name!r} (nq = {self.robot.nq}, nv = "
                                    f"{self.robot.nx}, joints {self._names[1:]}): use the robot's model")
        if self._affine:
            return np.asarray(self._T @ (configuration.q - self.robot.q_neutral) + self.robot.joint_map.offset)
        return np.asarray(self.robot.x_from_q(configuration.q), dtype=float)

    def __repr__(self) -> str:
        return (f"ExtendedJacobianTask(augmenter={self.augmenter.name}, robot={self.robot.name!r}, "
                f"r={self.augmenter.r}, cost={self.cost}, gain={self.gain}, lm_damping={self.lm_damping})")


def _cost(cost: float | ArrayLike, r: int) -> float | np.ndarray:
    """The cost as pink takes it: a float (its test is ``isinstance(cost, float)``) or r
    non-negative floats."""
    try:
        arr = None if isinstance(cost, (str, bytes)) else np.asarray(cost, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim > 1:
        raise InvalidValueError(f"cost must be a number or {r} numbers, got {describe(cost)}")
    if arr.ndim == 1 and arr.shape != (r,):
        raise ShapeError("cost", f"a number or {r} values", arr.shape)
    check_finite(arr, "cost")
    if np.any(arr < 0):
        raise InvalidValueError(f"cost must be ≥ 0, got {describe(cost)}")
    return float(arr) if arr.ndim == 0 else arr.copy()
