r"""The continuous algorithm's accepted steps taken in the compiled core.

``_core.track`` runs scipy's DOP853 (the same tableau, error norm and step-size
control as :class:`scipy.integrate.DOP853`) on z = (x, ∫‖dx/dθ‖² dθ) with

.. math::  \frac{dz}{d\theta} = \big(\dot x,\ \|\dot x\|^2\big),\qquad
           \dot x = J^{\#}(x)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x) - y_d(\theta))\Big),

the path y_d in the core too, and does after every step what
:func:`~extjac.solver.continuous._integrate` does: finiteness of the step and of its
dense output, the condition number at its end (and the sign of det, whose change
hands over too). It returns the steps it accepted; the first step that needs more
(a singularity to locate, a chart that fails, a non-finite trial to reject, a step
too small) is left to the Python stepper, restarted where the core stopped: scipy's
state between two steps is (t, y, f = dz/dθ(t, y), h_abs), so the restart is exact.

The samples of the run (dx/dθ and the task error) are computed there too.
Used only when the core holds the task map, the inverse and the path
(:class:`~extjac.paths.ConstantTarget`, :class:`~extjac.paths.CirclePath`) and no
velocity projection (limits "clamp") is on.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import backend
from ..paths import CirclePath, ConstantTarget
from .pieces import Pieces

if TYPE_CHECKING:
    from .system import Budget, IKSystem

__all__ = ["CHUNK_SECONDS", "CorePiece", "CoreTracker", "power_coefficients", "tracker"]

#: The longest one call of the core runs (s) before Python looks again: the progress
#: callback and Ctrl-C are served between calls (the GIL is released during one).
CHUNK_SECONDS = 0.2

#: Rows of Dop853DenseOutput's F (scipy's INTERPOLATOR_POWER).
_POWER = 7


class CoreTracker:
    """The core's objects for one run of :class:`~extjac.solver.system.IKSystem`."""

    def __init__(self, module: Any, system: IKSystem, core_task: Any, core_inverse: Any, path: tuple[Any, ...]):
        self._module, self._system = module, system
        self._task, self._inverse, self._path = core_task, core_inverse, path

    def advance(self, stepper: Any, pieces: Pieces, steps_left: int, budget: Budget) -> int:
        """Take accepted steps of ``stepper`` (a running scipy DOP853) in the core, add them
        to ``pieces`` and leave ``stepper`` where the core stopped. Returns the steps taken."""
        if np.ndim(stepper.rtol) != 0 or steps_left <= 0:
            return 0
        system, size = self._system, stepper.y.size
        seconds = min(CHUNK_SECONDS, budget.deadline - time.monotonic())
        if not seconds > 0:
            return 0
        atol = np.broadcast_to(np.asarray(stepper.atol, dtype=float), (size,)).copy()
        t_old, t, y_old, f, F, t_end, y_end, f_end, h_abs, _, evaluations = self._module.track(
            self._task, self._inverse, *self._path, system.gamma, float(stepper.t), stepper.y, stepper.f,
            float(stepper.h_abs), float(stepper.t_bound), float(stepper.rtol), atol, min(steps_left, 2**62),
            seconds)
        system.evaluations += evaluations
        count = t.size
        if count == 0:
            return 0
        n = size - 1
        C = power_coefficients(F.reshape(count, _POWER, size))
        for k, (start, end) in enumerate(zip(t_old.tolist(), t.tolist(), strict=True)):
            pieces.add(end, CorePiece(start, end, y_old[k], C[k]), f[k, :n])
            system.reached(end)
        # scipy's RungeKutta state between two steps, as its own _step_impl leaves it
        stepper.t_old, stepper.y_old = float(t_old[-1]), y_old[-1].copy()
        stepper.t, stepper.y, stepper.f, stepper.h_abs = float(t_end), y_end, f_end, float(h_abs)
        if stepper.direction * (stepper.t - stepper.t_bound) >= 0:
            stepper.status = "finished"
        return count

    def sample(self, theta: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """dx/dθ and task errors at many samples (:meth:`IKSystem.sample` in the core); the
        Python method's where a chart or the inverse is singular at one of them (its
        ChartError and its handling of a singular inverse)."""
        system = self._system
        out = self._module.track_sample(self._task, self._inverse, *self._path, system.gamma,
                                        np.ascontiguousarray(theta, dtype=float), X)
        return system.sample(theta, X) if out is None else out


class CorePiece:
    """One step's dense output, z(θ) = z_old + Σ_{p=1..7} C_p s^p with s = (θ − θ_old)/h:
    scipy's Dop853DenseOutput in the power basis (one product per call, not seven)."""

    __slots__ = ("C", "h", "t_old", "y_old")

    def __init__(self, t_old: float, t: float, y_old: np.ndarray, C: np.ndarray):
        self.t_old, self.h, self.y_old, self.C = t_old, t - t_old, y_old, C

    def __call__(self, theta: np.ndarray | float) -> np.ndarray:
        """z at θ: shape (N,) for a scalar θ, (N, K) for K values."""
        s = (np.asarray(theta, dtype=float) - self.t_old) / self.h
        if s.ndim == 0:
            return self.y_old + (s ** _POWERS) @ self.C
        return self.y_old[:, None] + self.C.T @ (s[None, :] ** _POWERS[:, None])


#: The powers of s in :class:`CorePiece`.
_POWERS = np.arange(1, _POWER + 1, dtype=float)


def power_coefficients(F: np.ndarray) -> np.ndarray:
    """C (S, 7, N) of :class:`CorePiece` from Dop853DenseOutput's F (S, 7, N): its nested
    form (((F₆ s + F₅)(1 − s) + F₄) s + ...) + F₀) s expanded in powers of s."""
    S, rows, N = F.shape
    P = np.zeros((S, rows + 1, N))  # P[:, p] multiplies s^p
    for i in range(rows):
        P[:, 0] += F[:, rows - 1 - i]
        shifted = np.zeros_like(P)
        shifted[:, 1:] = P[:, :-1]
        P = shifted if i % 2 == 0 else P - shifted  # times s, or times (1 − s)
    return P[:, 1:]


def tracker(system: IKSystem) -> CoreTracker | None:
    """A :class:`CoreTracker` for ``system`` when the core is active and holds its task map,
    inverse and path, and no velocity projection is on; else None (the Python stepper runs)."""
    module = backend.core()
    if module is None or not hasattr(module, "track") or system._project is not None:
        return None
    path = _core_path(system.path)
    if path is None:
        return None
    core_task = system.task_map.core_task()
    core_inverse = None if core_task is None else system.inverse.core_inverse()
    if core_inverse is None:
        return None
    return CoreTracker(module, system, core_task, core_inverse, path)


def _core_path(path: object) -> tuple[Any, ...] | None:
    """(circle, start, radius, period, u, v) of the paths the core computes; None for others
    (a subclass may override the formulas, so exact types only)."""
    if type(path) is ConstantTarget:
        zero = np.zeros(3)
        return False, np.asarray(path.y, dtype=float), 0.0, 1.0, zero, zero
    if type(path) is CirclePath:
        return True, path.start, float(path.radius), float(path.period), path.u, path.v
    return None
