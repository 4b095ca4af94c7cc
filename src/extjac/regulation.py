r"""Point-to-point inverse kinematics: the discrete algorithm run until it converges.

:func:`regulate` iterates Eq. 3 with a constant target,

.. math::  x_{k+1} = x_k - \gamma\, J^{\#}(x_k)\,\big(k(x_k) - y_d\big),

for any right inverse J# (the pseudo-inverse, or an extended Jacobian), and stops
as soon as the task error is within tolerance. With γ = 1 this is Newton's method
on k(x) = y_d (Gauss–Newton in the minimum-norm sense for the pseudo-inverse), so it
converges quadratically from a nearby start; with an extended Jacobian every step
also keeps Dh Δx = 0, so the answer stays (to second order in the step) on the leaf
h(x) = h(x0): the same start and target give the same answer whatever came before.

It is the lean sibling of :func:`extjac.solver.solve` (``SolveOptions(discrete=True)``): no
trajectory is kept, one Pinocchio call and a few LAPACK calls per iteration.

With the ``log`` chart the angular error is Log(R_dᵀ R), so the orientation
tolerance is an angle (rad); with an Euler chart it bounds the angle differences.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from . import backend
from ._validation import as_point, describe, integer, plain_vector
from ._validation import positive as _positive
from .errors import BackendError, ChartError, InvalidValueError
from .inverses import RightInverse
from .paths import check_task_values
from .robot import JointLimits
from .solver.limit_checks import check_limit_mode, first_violation
from .solver.system import check_operands
from .status import LimitViolation, Status
from .task_maps import TaskMap

__all__ = ["MAX_ITERATIONS", "STATUSES", "RegulateOptions", "Regulation", "regulate"]

#: The most iterations a regulation may be allowed (Newton's method needs a handful).
MAX_ITERATIONS = 10_000_000

#: What :attr:`Regulation.status` can be.
STATUSES = (
    Status.CONVERGED,
    Status.NOT_CONVERGED,
    Status.KINEMATIC_SINGULARITY,
    Status.ALGORITHMIC_SINGULARITY,
    Status.CHART_SINGULARITY,
    Status.OUTSIDE_LIMITS,
)


def _gain(gain: float) -> float:
    """γ, checked to lie in (0, 2) (a float 1 needs no check: the common case)."""
    if type(gain) is float and gain == 1.0:
        return gain
    gain = _positive(gain, "gain")
    if gain >= 2:
        raise InvalidValueError(f"gain must be in (0, 2) for the iteration to converge, got {gain}")
    return gain


@dataclass(frozen=True)
class RegulateOptions:
    """When :func:`regulate` (and :func:`~extjac.batch.regulate_many`) stop, and how they
    step; every field is checked when the options are made, with a message naming it,
    its value and its valid range.

    Attributes:
        tolerance: Bound on the position error (m), > 0.
        orientation_tolerance: Bound on the angle error (rad), > 0; None (default):
            ``tolerance``.
        max_iterations: Largest number of steps, 0 to :data:`MAX_ITERATIONS`.
        gain: γ in (0, 2); 1 is Newton's step.
        limits: What to do with the task map's ``joint_limits``: ``"report"`` (default)
            iterates freely and reports ``"outside_limits"`` if the answer is outside
            them; ``"clamp"`` projects every iterate onto the limits (as KDL's
            joint-limited Newton solver does), which keeps the answer inside but
            leaves the leaf of h at the steps where a joint is clamped; ``"ignore"``
            does neither.

    Raises:
        InvalidValueError: A field out of its range.
    """

    tolerance: float = 1e-6
    orientation_tolerance: float | None = None
    max_iterations: int = 100
    gain: float = 1.0
    limits: str = "report"

    def __post_init__(self) -> None:
        checked = (
            ("tolerance", _positive(self.tolerance, "tolerance")),
            ("orientation_tolerance", None if self.orientation_tolerance is None
             else _positive(self.orientation_tolerance, "orientation_tolerance")),
            ("gain", _gain(self.gain)),
            ("max_iterations", integer(self.max_iterations, "max_iterations", minimum=0, maximum=MAX_ITERATIONS)),
            ("limits", check_limit_mode(self.limits)),
        )
        for name, value in checked:
            object.__setattr__(self, name, value)

    @property
    def angle_tolerance(self) -> float:
        """The bound on the angle error (rad): ``orientation_tolerance``, else ``tolerance``."""
        return self.tolerance if self.orientation_tolerance is None else self.orientation_tolerance


_DEFAULT_OPTIONS = RegulateOptions()


class Regulation(NamedTuple):
    """The answer of :func:`regulate`.

    Attributes:
        x: The last configuration (rad), shape (n,).
        status: One of :data:`STATUSES`; only ``CONVERGED`` is a solution
            (``NOT_CONVERGED``: ``max_iterations`` steps did not reach the tolerance,
            or the iteration diverged: ``x`` is then its last finite iterate).
        iterations: Steps taken.
        position_error: ‖position part of k(x) − y_d‖ at ``x`` (m).
        orientation_error: ‖angle part of k(x) − y_d‖ at ``x`` (rad).
        condition: Condition number of the inverted matrix at the last step (an
            estimate far from singular, exact near ``cond_max``; inf if no step).
    """

    x: np.ndarray
    status: Status
    iterations: int
    position_error: float
    orientation_error: float
    condition: float
    limit_violation: LimitViolation | None = None

    @property
    def success(self) -> bool:
        """Whether the task error is within tolerance (and x within the limits)."""
        return self.status is Status.CONVERGED

    def to_dict(self) -> dict[str, Any]:
        """The answer, JSON-ready."""
        return {
            "x": self.x.tolist(),
            "status": self.status.value,
            "iterations": self.iterations,
            "position_error": self.position_error,
            "orientation_error": self.orientation_error,
            "condition": self.condition,
            "limit_violation": None if self.limit_violation is None else self.limit_violation.to_dict(),
        }


def regulate(
    task_map: TaskMap,
    inverse: RightInverse,
    x0: ArrayLike,
    target: ArrayLike,
    options: RegulateOptions | None = None,
) -> Regulation:
    """Drive k(x) to a fixed target with the discrete algorithm (Eq. 3).

    Args:
        task_map: k and J (for a 6-d target, a ``FrameTaskMap`` with the ``log``
            chart; :meth:`~extjac.task_maps.FrameTaskMap.target` turns a placement
            into y_d).
        inverse: The right inverse (``PseudoInverse()``, ``ExtendedJacobian(h)``).
        x0: Start (rad), one point of shape (n,).
        target: y_d, one point of shape (m,), every |value| ≤ :data:`~extjac.paths.MAX_TASK_VALUE`.
        options: When to stop and how to step (:class:`RegulateOptions`: the
            position and angle tolerances, the most iterations, the gain γ, what to
            do with the joint limits); default ``RegulateOptions()``: 1e-6 m and rad,
            100 Newton steps, the limits reported.

    Returns:
        A :class:`Regulation`; never NaN: a singular step stops with the singularity
        status and the last regular configuration.

    Raises:
        ShapeError, InvalidValueError: Bad x0, target or options.
        AugmenterError: The inverse's augmenter was made for another task.
    """
    check_operands(task_map, inverse)
    x = _one_point(x0, task_map.n, "x0").copy()
    y = check_task_values(_one_point(target, task_map.m, "target"), "target")
    settings = check_regulation_settings(task_map, inverse, options)
    core_task = task_map.core_task()
    core_inverse = None if core_task is None else inverse.core_inverse()
    if core_inverse is not None:
        return _core_regulation(task_map, core_task, core_inverse, x, y, settings)
    return _python_regulation(task_map, inverse, x, y, settings)


class RegulationSettings(NamedTuple):
    """The checked settings of a regulation.

    Attributes:
        tol_p: Position tolerance (m).
        tol_o: Angle tolerance (rad).
        max_iterations: Largest number of steps.
        gain: γ in (0, 2).
        box: The joint limits the answer is checked against, or None (``limits="ignore"``).
        clamp: Whether every iterate is projected onto ``box``.
    """

    tol_p: float
    tol_o: float
    max_iterations: int
    gain: float
    box: JointLimits | None
    clamp: bool


def check_regulation_settings(task_map: TaskMap, inverse: RightInverse,
                              options: RegulateOptions | None) -> RegulationSettings:
    """The settings of a regulation: ``options`` (default ``RegulateOptions()``) for
    this task and inverse.

    Raises:
        InvalidValueError: ``options`` is not a :class:`RegulateOptions` (or None).
        AugmenterError: The inverse's augmenter was made for another task.
    """
    if options is None:
        options = _DEFAULT_OPTIONS
    elif not isinstance(options, RegulateOptions):
        raise InvalidValueError(f"options must be RegulateOptions(...) or None, got {describe(options)}")
    inverse.check_task(task_map)
    box = task_map.joint_limits if options.limits != "ignore" else None
    return RegulationSettings(options.tolerance, options.angle_tolerance, options.max_iterations, options.gain, box,
                              box is not None and options.limits == "clamp")


def _python_regulation(task_map: TaskMap, inverse: RightInverse, x: np.ndarray, y: np.ndarray,
                       settings: RegulationSettings) -> Regulation:
    """The regulation loop in Python: the reference the compiled core follows step for step."""
    tol_p, tol_o, max_iterations, gain, box, clamping = settings
    clamp = box.clamp if box is not None and clamping else None
    cond_max = inverse.cond_max
    p_rows = task_map.position_rows
    status, cond, sign, k_iter = Status.NOT_CONVERGED, math.inf, None, 0
    err_p = err_o = math.inf
    kinematics, apply_one = task_map.value_and_jacobian_one, inverse.apply_one
    while True:
        try:
            k, J = kinematics(x, y)
        except ChartError:
            status = Status.CHART_SINGULARITY
            err_p, err_o = _errors(task_map, x, y, p_rows)
            break
        e = k - y
        err = e.tolist()  # plain floats: cheaper than numpy slices for a handful of values
        err_p, err_o = math.hypot(*err[:p_rows]), math.hypot(*err[p_rows:])
        if err_p <= tol_p and err_o <= tol_o:
            status = Status.CONVERGED
            break
        if k_iter >= max_iterations:
            break
        dx, cond, new_sign = apply_one(x, J, e)
        if not cond <= cond_max:
            status = Status.of_singularity(inverse.classify(x, J))
            break
        if new_sign != sign and sign is not None and new_sign is not None:
            status = Status.ALGORITHMIC_SINGULARITY  # det changed sign: the step jumped over one
            break
        sign = new_sign
        x_new = x - dx if gain == 1.0 else x - gain * dx
        if clamp is not None:
            x_new = clamp(x_new)
        if not np.isfinite(x_new @ x_new):
            break  # diverged: NOT_CONVERGED, with the last finite iterate
        x = x_new
        k_iter += 1
    return _finish(Regulation(x, status, k_iter, float(err_p), float(err_o), float(cond)), box)


#: The core's regulation codes (core/include/extjac/regulate.hpp), in order.
_CORE_STATUS = (Status.CONVERGED, Status.NOT_CONVERGED, Status.KINEMATIC_SINGULARITY,
                Status.ALGORITHMIC_SINGULARITY, Status.CHART_SINGULARITY)


def _finish(result: Regulation, box: JointLimits | None, inside: bool | None = None) -> Regulation:
    """``result``, as ``OUTSIDE_LIMITS`` if it converged outside the joint limits
    (``inside``: whether it is within them, when the core has said; else asked of ``box``)."""
    if result.status is not Status.CONVERGED or box is None:
        return result
    if not (box.contains(result.x) if inside is None else inside):
        return result._replace(status=Status.OUTSIDE_LIMITS, limit_violation=first_violation(box, result.x[None]))
    return result


def _core_regulation(task_map: TaskMap, task: Any, inverse: Any, x: np.ndarray, y: np.ndarray,
                     settings: RegulationSettings) -> Regulation:
    """The regulation loop in the compiled core (:func:`_python_regulation`, step for step)."""
    module = backend.core()
    if module is None:  # only if another thread switched the backend between two looks
        raise BackendError("the compiled core was switched off during a regulation")
    box = settings.box
    lower, upper = (None, None) if box is None else (box.v_lower, box.v_upper)
    x, code, k_iter, err_p, err_o, cond, inside = module.regulate(task, inverse, x, y, *settings[:4], lower, upper,
                                                                  settings.clamp)
    return core_answer(task_map, x, y, code, k_iter, (err_p, err_o, cond), inside, box)


def core_answer(task_map: TaskMap, x: np.ndarray, y: np.ndarray, code: int, iterations: int,
                errors: tuple[float, float, float], inside: bool, box: JointLimits | None) -> Regulation:
    """A :class:`Regulation` from the core's answer: its status code, and at a chart
    singularity the errors measured on the chart's branch, as the Python path does."""
    status = _CORE_STATUS[code]
    err_p, err_o, cond = errors
    if status is Status.CHART_SINGULARITY:
        err_p, err_o = _errors(task_map, x, y, task_map.position_rows)
    return _finish(Regulation(x, status, iterations, err_p, err_o, cond), box, inside)


def _errors(task_map: TaskMap, x: np.ndarray, y: np.ndarray, p_rows: int) -> tuple[float, float]:
    """The position and angle errors at x where the chart is singular (its angles are
    then one of the triples describing the rotation)."""
    with warnings.catch_warnings():  # the gimbal lock is the status already
        warnings.filterwarnings("ignore", message=".*gimbal lock")  # scipy's, or the chart's own
        e = task_map.value(x, reference=y) - y
    return float(np.linalg.norm(e[:p_rows])), float(np.linalg.norm(e[p_rows:]))


def _one_point(value: ArrayLike, size: int, name: str) -> np.ndarray:
    """One finite point of ``size`` values (quick for a float array, else checked)."""
    quick = plain_vector(value, size)
    if quick is not None:
        return quick
    return as_point(value, size, name)
