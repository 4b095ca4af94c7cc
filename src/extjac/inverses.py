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

import contextlib
from abc import ABC, abstractmethod
from collections.abc import Iterator
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import lapack

from . import backend
from ._validation import as_points, check_finite, describe, real
from .augmenters.base import Augmenter
from .errors import InvalidValueError, ShapeError, SingularityError
from .status import Singularity
from .task_maps import TaskMap

__all__ = [
    "DEFAULT_COND_MAX",
    "MAX_DAMPING",
    "ExtendedJacobian",
    "OneStep",
    "PseudoInverse",
    "RightInverse",
    "check_cond_max",
    "check_damping",
]

#: Default limit on the condition number before a configuration counts as singular.
DEFAULT_COND_MAX = 1e8
#: Largest damping λ: λ² must stay far from overflow, and a λ far above the singular
#: values of J (of order 1 in m/rad) only makes every step vanish.
MAX_DAMPING = 1e6


def check_cond_max(value: object, name: str = "cond_max") -> float:
    """``value`` as a condition-number limit: a finite number > 1.

    A condition number is at least 1, so a limit of 1 or less would call every
    configuration singular, and NaN would compare false with everything.

    Raises:
        InvalidValueError: Not a finite number above 1, naming ``name``.
    """
    try:
        v = real(value, name)
    except InvalidValueError:
        v = float("nan")  # one message for every bad value: what is valid
    if not v > 1.0:
        raise InvalidValueError(f"{name} must be a finite number > 1 (a condition number is at least 1), "
                                f"got {describe(value)}")
    return v


def check_damping(value: object, name: str = "damping") -> float:
    """``value`` as a damping λ of damped least squares, in [0, :data:`MAX_DAMPING`].

    Raises:
        InvalidValueError: Not a finite number in that range, naming ``name``.
    """
    return real(value, name, minimum=0.0, maximum=MAX_DAMPING)

#: The one-point path screens with LAPACK's 1-norm condition estimate and computes the
#: exact 2-norm condition number (SVD) only when the estimate is within this factor of
#: ``cond_max``. κ₂ ≤ n κ₁ and the estimator is a lower bound on κ₁ that is in practice
#: within a factor of 3 (Higham 1988), so for n ≤ 100 an estimate below
#: cond_max / 3000 cannot hide a condition number above cond_max.
_SCREEN = 3000.0


class OneStep(NamedTuple):
    """J#(x) v at one configuration, with what the solver checks after each step.

    Attributes:
        dx: J#(x) v, shape (n,). Where the matrix cannot be inverted at all
            (``condition`` inf) it is not a step: the solvers read the infinite
            condition (or the non-finite dx) as the singularity status.
        condition: Condition number of the inverted matrix. Exact (2-norm, SVD) when
            it is within a factor 3000 of ``cond_max``; elsewhere LAPACK's 1-norm
            estimate, which then only serves to say "far from singular".
        sign: Sign of det of the inverted square matrix, or None.
    """

    dx: np.ndarray
    condition: float
    sign: float | None


def _condition(A: np.ndarray) -> np.ndarray:
    """Condition number σ_max/σ_min of each matrix (inf where σ_min = 0, also for a
    zero matrix, whose 0/0 would otherwise be NaN)."""
    s = np.linalg.svd(A, compute_uv=False)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s[..., -1] > 0, s[..., 0] / s[..., -1], np.inf)


def _real_matrix(J: ArrayLike) -> np.ndarray:
    """J as a finite float array of shape (m, n) or (N, m, n)."""
    if np.iscomplexobj(J):
        raise InvalidValueError("J: expected real numbers, got complex values")
    try:
        arr = np.asarray(J, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InvalidValueError(f"J: expected a matrix of numbers, got {type(J).__name__}") from None
    if arr.ndim not in (2, 3) or 0 in arr.shape:
        raise ShapeError("J", "shape (m, n) or (N, m, n)", arr.shape)
    check_finite(arr, "J")
    return arr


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

    def core_inverse(self) -> Any | None:
        """This inverse in the compiled core (an ``extjac._core.Inverse``), or None: then
        the solvers call :meth:`apply_one`. None by default and with the Python backend."""
        return None

    def apply_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        """J#(x) v at one configuration (x (n,), J (m, n), v (m,)), with its condition.

        The solvers' hot path: the arguments must be finite float arrays of those
        shapes, nothing is checked here (the public :meth:`apply` checks).
        Subclasses answer it with a few LAPACK calls. This default uses
        :meth:`apply`, :meth:`condition` and :meth:`orientation`.
        """
        return OneStep(self.apply(x, J, v), float(self.condition(x, J)), self.orientation(x, J))

    def _exact_if_close(self, estimate: float, A: np.ndarray) -> float:
        """The exact condition number of A when the estimate comes near ``cond_max``."""
        if estimate * _SCREEN <= self.cond_max:
            return estimate
        return float(_condition(A))

    def _checked(self, x: ArrayLike, J: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """x and J as float arrays of matching shapes, at the public boundary.

        J is (m, n) with x (n,), or (N, m, n) with x (N, n); every value real and finite.

        Raises:
            ShapeError: A shape that does not match, naming the argument.
            InvalidValueError: NaN, inf, complex or non-numeric values.
        """
        Jm = _real_matrix(J)
        m, n = Jm.shape[-2:]
        if m > n or (self.needs_redundancy and m == n):
            kind = "m < n (a redundant task)" if self.needs_redundancy else "m ≤ n"
            raise ShapeError("J", f"a task Jacobian (m, n) with {kind}", Jm.shape)
        pts, single = as_points(x, n, "x")
        N = None if Jm.ndim == 2 else Jm.shape[0]
        if single != (N is None) or (N is not None and pts.shape[0] != N):
            raise ShapeError("x", f"shape ({n},)" if N is None else f"shape ({N}, {n}), one row per Jacobian",
                             np.shape(x))
        self._check_extension(Jm)
        return (pts[0] if single else pts), Jm

    def _checked_with(self, x: ArrayLike, J: ArrayLike, v: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x, J as :meth:`_checked` does, and v of shape (m,) or (N, m) to match."""
        xc, Jc = self._checked(x, J)
        m = Jc.shape[-2]
        vp, v_single = as_points(v, m, "v")
        if v_single != (Jc.ndim == 2) or (Jc.ndim == 3 and vp.shape[0] != Jc.shape[0]):
            raise ShapeError("v", f"shape ({m},)" if Jc.ndim == 2 else f"shape ({Jc.shape[0]}, {m})", np.shape(v))
        return xc, Jc, (vp[0] if v_single else vp)

    @contextlib.contextmanager
    def _singular_as_error(self, x: np.ndarray, J: np.ndarray) -> Iterator[None]:
        """Turn LAPACK's "singular matrix" into a :class:`SingularityError` naming where."""
        try:
            yield
        except np.linalg.LinAlgError:
            self.check(x, J)  # raises: an exactly singular matrix has an infinite condition number
            raise

    #: Whether the inverse needs n > m (the extended Jacobian has something to extend).
    needs_redundancy: bool = False

    def _check_extension(self, J: np.ndarray) -> None:  # noqa: B027 - no constraint by default
        """Refuse a Jacobian this inverse cannot extend (default: accept any)."""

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
        self.cond_max = check_cond_max(cond_max)
        self.damping = check_damping(damping)
        self._core: tuple[tuple[float, float], Any] | None = None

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
        x, J, v = self._checked_with(x, J, v)
        with self._singular_as_error(x, J):
            return self._apply(J, v)

    def _apply(self, J: np.ndarray, v: np.ndarray) -> np.ndarray:
        if self.damping:
            return np.einsum("...ij,...i->...j", J, np.linalg.solve(self._damped(J), v[..., None])[..., 0])
        Q, R = np.linalg.qr(np.swapaxes(J, -1, -2))
        w = np.linalg.solve(np.swapaxes(R, -1, -2), v[..., None])
        return (Q @ w)[..., 0]

    def core_inverse(self) -> Any | None:
        module = backend.core()
        if module is None:
            return None
        key = (self.cond_max, self.damping)
        if self._core is None or self._core[0] != key:  # attributes a caller may have changed
            self._core = (key, module.PseudoInverse(*key))
        return self._core[1]

    def apply_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        core = self.core_inverse()
        if core is not None:
            return OneStep(*core.step(x, J, v))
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
        x, J = self._checked(x, J)
        if self.damping:
            return np.swapaxes(np.linalg.solve(self._damped(J), J), -1, -2)
        Q, R = np.linalg.qr(np.swapaxes(J, -1, -2))
        return np.swapaxes(np.linalg.solve(R, np.swapaxes(Q, -1, -2)), -1, -2)

    def condition(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        x, J = self._checked(x, J)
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

    needs_redundancy = True

    def __init__(self, augmenter: Augmenter, cond_max: float = DEFAULT_COND_MAX, name: str | None = None):
        if not isinstance(augmenter, Augmenter):
            raise InvalidValueError(f"augmenter must be an Augmenter, got {type(augmenter).__name__}")
        if name is not None and not isinstance(name, str):
            raise InvalidValueError(f"name must be a string or None, got {describe(name)}")
        self.augmenter = augmenter
        self.cond_max = check_cond_max(cond_max)
        self._name = name
        self._core: tuple[tuple[float, Any], Any] | None = None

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

    def _check_extension(self, J: np.ndarray) -> None:
        m, n = J.shape[-2:]
        aug = self.augmenter
        if aug.n != n or aug.r != n - m:
            raise ShapeError("J", f"(m, n) with n = {aug.n}, m = {aug.n - aug.r} (the augmenter's "
                                  f"{aug.n} coordinates and r = {aug.r} functions)", J.shape)

    def extended(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        """[J; Dh(x)], shape (n, n) or (N, n, n)."""
        x, J = self._checked(x, J)
        return self._extended(x, J)

    def _extended(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        """[J; Dh(x)] of checked arguments."""
        return np.concatenate([J, self.augmenter.differential(x)], axis=-2)

    def apply(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> np.ndarray:
        x, J, v = self._checked_with(x, J, v)
        JE = self._extended(x, J)
        r = JE.shape[-1] - J.shape[-2]
        rhs = np.concatenate([v, np.zeros(v.shape[:-1] + (r,))], axis=-1)
        with self._singular_as_error(x, J):
            return np.linalg.solve(JE, rhs[..., None])[..., 0]

    def core_inverse(self) -> Any | None:
        """The core's extended Jacobian when the core holds the augmenter too, else None."""
        augmenter = self.augmenter.core_augmenter()  # None with the Python backend
        if augmenter is None:
            return None
        core = self._core
        if core is None or core[0][1] is not augmenter or core[0][0] != self.cond_max:
            module = backend.core()
            assert module is not None  # the augmenter came from it
            core = self._core = ((self.cond_max, augmenter), module.ExtendedJacobian(augmenter, self.cond_max))
        return core[1]

    def apply_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        core = self.core_inverse()
        if core is not None:
            return OneStep(*core.step(x, J, v))
        module = backend.core()
        if module is not None:  # an augmenter of the user's own: its Dh, the core's solve
            return OneStep(*module.extended_step(J, self.augmenter.differential_one(x), v, self.cond_max))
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
        x, J = self._checked(x, J)
        m = J.shape[-2]
        return np.linalg.inv(self._extended(x, J))[..., :, :m]

    def condition(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        return _condition(self.extended(x, J))

    def orientation(self, x: np.ndarray, J: np.ndarray) -> float | None:
        return float(np.sign(np.linalg.det(self.extended(x, J))))
