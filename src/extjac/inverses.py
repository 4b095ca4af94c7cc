r"""Right inverses J# of the task Jacobian: J J# = I_m.

* :class:`PseudoInverse` (Eq. 4): J^{P#} = Jᵀ (J Jᵀ)⁻¹, the minimum-norm solution of
  J ẋ = v in the x coordinates — minimum joint velocity, not repeatable.
* :class:`ExtendedJacobian` (Eq. 7): J^{E#} = the first m columns of [J; Dh]⁻¹ for an
  augmenting map h: R^n → R^r, r = n − m ≥ 1. It satisfies J J^{E#} = I_m (Eq. 8)
  and Dh J^{E#} = 0 (Eq. 9): h stays constant along every motion, which makes the
  algorithm repeatable.

Both work on one configuration (x of shape (n,), J of shape (m, n)) or a batch
((N, n) and (N, m, n)). Each has a singularity guard: :meth:`RightInverse.condition`
is the condition number of the matrix it inverts (J, or [J; Dh]), and
:meth:`RightInverse.check` raises :class:`~extjac.errors.SingularityError` above
``cond_max``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np
from scipy.linalg import lapack

from .augmenters.base import Augmenter
from .errors import InvalidValueError, SingularityError
from .status import Singularity
from .task_maps import TaskMap

__all__ = ["ExtendedJacobian", "OneStep", "PseudoInverse", "RightInverse"]

#: Default limit on the condition number before a configuration counts as singular.
DEFAULT_COND_MAX = 1e8

#: The one-point path screens with LAPACK's 1-norm condition estimate and computes the
#: exact 2-norm condition number (SVD) only when the estimate is within this factor of
#: ``cond_max``. κ₂ ≤ n κ₁ and the estimator is a lower bound on κ₁ that is in practice
#: within a factor of 3 (Higham 1988), so for n ≤ 100 an estimate below
#: cond_max / 3000 cannot hide a condition number above cond_max.
_SCREEN = 3000.0


class OneStep(NamedTuple):
    """J#(x) v at one configuration, with what the solver checks after each step.

    Attributes:
        dx: J#(x) v, shape (n,).
        condition: Condition number of the inverted matrix. Exact (2-norm, SVD) when
            it is within a factor 3000 of ``cond_max``; elsewhere LAPACK's 1-norm
            estimate, which then only serves to say "far from singular".
        sign: Sign of det of the inverted square matrix, or None.
    """

    dx: np.ndarray
    condition: float
    sign: float | None


def _condition(A: np.ndarray) -> np.ndarray:
    """Condition number σ_max/σ_min of each matrix (inf where σ_min = 0)."""
    s = np.linalg.svd(A, compute_uv=False)
    with np.errstate(divide="ignore"):
        return s[..., 0] / s[..., -1]


class RightInverse(ABC):
    """A right inverse J#(x) of the task Jacobian.

    Attributes:
        cond_max: Condition number above which a configuration counts as singular.
    """

    cond_max: float = DEFAULT_COND_MAX

    @property
    @abstractmethod
    def name(self) -> str:
        """A short name for reports (``"pinv"``, ``"eq28"``, ...)."""

    def check_task(self, task_map: TaskMap) -> None:  # noqa: B027 - accepting every task is the default
        """Refuse a task this inverse cannot serve (default: accept any)."""

    @property
    def fitted_region(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The box of x this inverse was designed for (its augmenter's), or None."""
        return None

    @abstractmethod
    def apply(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> np.ndarray:
        """J#(x) v: shape (n,) for one configuration or (N, n) for a batch."""

    @abstractmethod
    def matrix(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        """J#(x), shape (n, m) or (N, n, m)."""

    @abstractmethod
    def condition(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        """Condition number of the matrix this inverse inverts, shape () or (N,)."""

    def orientation(self, x: np.ndarray, J: np.ndarray) -> float | None:
        """Sign of det of the inverted square matrix, or None if it has none.

        A change of sign between two configurations means that a path between them
        crossed a singularity, even if no sample came close to it (discrete steps).
        """
        return None

    def apply_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        """J#(x) v at one configuration (x (n,), J (m, n), v (m,)), with its condition.

        The solvers' hot path: subclasses answer it with a few LAPACK calls. This
        default uses :meth:`apply`, :meth:`condition` and :meth:`orientation`.
        """
        return OneStep(self.apply(x, J, v), float(self.condition(x, J)), self.orientation(x, J))

    def _exact_if_close(self, estimate: float, A: np.ndarray) -> float:
        """The exact condition number of A when the estimate comes near ``cond_max``."""
        if estimate * _SCREEN <= self.cond_max:
            return estimate
        return float(_condition(A))

    def classify(self, x: np.ndarray, J: np.ndarray) -> str:
        """``"kinematic"`` if J itself is singular there, else ``"algorithmic"``."""
        return "kinematic" if np.max(_condition(J)) > self.cond_max else "algorithmic"

    def check(self, x: np.ndarray, J: np.ndarray, theta: float | None = None) -> None:
        """Raise :class:`SingularityError` where the condition number exceeds ``cond_max``."""
        cond = np.atleast_1d(self.condition(x, J))
        bad = ~(cond <= self.cond_max)
        if np.any(bad):
            i = int(np.argmax(bad))
            xi = np.atleast_2d(x)[i]
            Ji = J if J.ndim == 2 else J[i]
            raise SingularityError(Singularity(self.classify(xi, Ji), cond[i], xi, self.cond_max, theta))


class PseudoInverse(RightInverse):
    """The Jacobian pseudo-inverse J^{P#} = Jᵀ (J Jᵀ)⁻¹ (Eq. 4).

    Args:
        cond_max: Condition number of J above which x counts as singular.
        damping: λ ≥ 0 for damped least squares, Jᵀ (J Jᵀ + λ² I)⁻¹. Off (0) by
            default: damping keeps the motion bounded through singularities but breaks
            J J# = I, so the task error no longer decays exactly as e^{−γθ}. With
            λ > 0 the condition checked is that of J Jᵀ + λ² I (square-rooted).
    """

    def __init__(self, cond_max: float = DEFAULT_COND_MAX, damping: float = 0.0):
        self.cond_max = float(cond_max)
        if not (np.isfinite(damping) and damping >= 0):
            raise InvalidValueError(f"damping must be a non-negative number, got {damping}")
        self.damping = float(damping)

    @property
    def name(self) -> str:
        return "pinv" if self.damping == 0 else "dls"

    def __repr__(self) -> str:
        return "PseudoInverse()" if self.damping == 0 else f"PseudoInverse(damping={self.damping:g})"

    def _damped(self, J: np.ndarray) -> np.ndarray:
        m = J.shape[-2]
        return J @ np.swapaxes(J, -1, -2) + self.damping**2 * np.eye(m)

    # Through a QR factorisation Jᵀ = Q R, J^{P#} = Q R^{-T}: forming J Jᵀ would square
    # the condition number and lose J J^{P#} = I near singularities.
    def apply(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> np.ndarray:
        if self.damping:
            return np.einsum("...ij,...i->...j", J, np.linalg.solve(self._damped(J), v[..., None])[..., 0])
        Q, R = np.linalg.qr(np.swapaxes(J, -1, -2))
        w = np.linalg.solve(np.swapaxes(R, -1, -2), v[..., None])
        return (Q @ w)[..., 0]

    def apply_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        if self.damping:
            return super().apply_one(x, J, v)
        # One point through LAPACK directly: numpy's batched qr and solve cost several times
        # more for one small matrix; dgelss (SVD, one call) is slower too, as it copies J to
        # Fortran order (J.T here needs no copy).
        m, n = J.shape
        qr, tau, _, info = lapack.dgeqrf(J.T)
        R = qr[:m, :m]
        w, info_t = lapack.dtrtrs(R, v, lower=0, trans=1)
        rcond, _ = lapack.dtrcon(R, norm="1", uplo="U", diag="N")
        if info or info_t or not rcond > 0:
            return OneStep(np.full(n, np.nan), float("inf"), None)
        y = np.zeros((n, 1))
        y[:m, 0] = w
        dx, _, _ = lapack.dormqr("L", "N", qr, tau, y, n)
        return OneStep(dx[:, 0], self._exact_if_close(1.0 / rcond, J), None)

    def matrix(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        if self.damping:
            return np.swapaxes(np.linalg.solve(self._damped(J), J), -1, -2)
        Q, R = np.linalg.qr(np.swapaxes(J, -1, -2))
        return np.swapaxes(np.linalg.solve(R, np.swapaxes(Q, -1, -2)), -1, -2)

    def condition(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        if self.damping:
            return np.sqrt(_condition(self._damped(J)))
        return _condition(J)

    def classify(self, x: np.ndarray, J: np.ndarray) -> str:
        return "kinematic"


class ExtendedJacobian(RightInverse):
    """The extended Jacobian inverse J^{E#} = ([J; Dh]⁻¹)[:, :m] (Eq. 7).

    Args:
        augmenter: The augmenting map h (an :class:`~extjac.augmenters.base.Augmenter`).
        cond_max: Condition number of [J; Dh] above which x counts as singular.
        name: Name for reports (default: the augmenter's).
    """

    def __init__(self, augmenter: Augmenter, cond_max: float = DEFAULT_COND_MAX, name: str | None = None):
        self.augmenter = augmenter
        self.cond_max = float(cond_max)
        self._name = name

    @property
    def name(self) -> str:
        return self._name or self.augmenter.name

    def __repr__(self) -> str:
        return f"ExtendedJacobian({self.augmenter!r})"

    def check_task(self, task_map: TaskMap) -> None:
        self.augmenter.check_compatible(task_map)

    @property
    def fitted_region(self) -> tuple[np.ndarray, np.ndarray] | None:
        return self.augmenter.fitted_region

    def extended(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        """[J; Dh(x)], shape (n, n) or (N, n, n)."""
        return np.concatenate([J, self.augmenter.differential(x)], axis=-2)

    def apply(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> np.ndarray:
        JE = self.extended(x, J)
        r = JE.shape[-1] - J.shape[-2]
        rhs = np.concatenate([v, np.zeros(v.shape[:-1] + (r,))], axis=-1)
        return np.linalg.solve(JE, rhs[..., None])[..., 0]

    def apply_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        m, n = J.shape
        A = np.concatenate((J, self.augmenter.differential_one(x)))
        anorm = lapack.dlange("1", A)
        lu, piv, info = lapack.dgetrf(A)
        if info != 0 or not np.isfinite(anorm):  # an exactly zero pivot, or bad Dh
            return OneStep(np.full(n, np.nan), float("inf"), None)
        rcond, _ = lapack.dgecon(lu, anorm)
        rhs = np.zeros(n)
        rhs[:m] = v
        dx, _ = lapack.dgetrs(lu, piv, rhs)
        # det = Π u_ii times the sign of the row permutation (piv is 0-based)
        flips = 0  # plain-list loops: cheaper than numpy reductions for n of about 7
        for i, p in enumerate(piv.tolist()):
            if p != i:
                flips += 1
        for d in lu.diagonal().tolist():
            if d < 0:
                flips += 1
        sign = -1.0 if flips % 2 else 1.0
        cond = self._exact_if_close(1.0 / rcond, A) if rcond > 0 else float("inf")
        return OneStep(dx, cond, sign)

    def matrix(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        m = J.shape[-2]
        return np.linalg.inv(self.extended(x, J))[..., :, :m]

    def condition(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        return _condition(self.extended(x, J))

    def orientation(self, x: np.ndarray, J: np.ndarray) -> float | None:
        return float(np.sign(np.linalg.det(self.extended(x, J))))
