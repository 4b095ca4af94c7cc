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

Each is frozen (a changed setting is a new object). The batched numpy code here is
the reference; the compiled twin (:meth:`RightInverse.core_inverse`), built once with
the inverse, serves :meth:`RightInverse.apply_one` where the core is active.
"""

from __future__ import annotations

import contextlib
from abc import ABC, abstractmethod
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from . import backend
from ._frozen import Frozen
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


class OneStep(NamedTuple):
    """J#(x) v at one configuration, with what the solver checks after each step.

    Attributes:
        dx: J#(x) v, shape (n,). Where the matrix cannot be inverted at all
            (``condition`` inf) it is not a step: the solvers read the infinite
            condition (or the non-finite dx) as the singularity status.
        condition: Condition number of the inverted matrix: the 2-norm one σ_max/σ_min
            from the Python reference. The core gives it too within a factor 3000 of
            ``cond_max``; below that it gives the exact 1-norm condition number κ₁,
            which only serves to say "far from singular" (κ₂ ≤ n κ₁ < cond_max).
        sign: Sign of det of the inverted square matrix, or None.
    """

    dx: np.ndarray
    condition: float
    sign: float | None


def _no_step(n: int) -> OneStep:
    """Where the matrix cannot be inverted at all: NaN dx, infinite condition (as the core answers)."""
    return OneStep(np.full(n, np.nan), float("inf"), None)


def _ratio(s: np.ndarray) -> np.ndarray:
    """σ_max/σ_min of descending singular values (..., k); inf where σ_min = 0 (a zero matrix's 0/0 too)."""
    smin = s[..., -1]
    return np.divide(s[..., 0], smin, out=np.full(smin.shape, np.inf), where=smin > 0)


def _condition(A: np.ndarray) -> np.ndarray:
    """Condition number σ_max/σ_min of each matrix (inf where σ_min = 0)."""
    return _ratio(np.linalg.svd(A, compute_uv=False))


def _pseudo_step(U: np.ndarray, g: np.ndarray, Vt: np.ndarray, v: np.ndarray) -> np.ndarray:
    """V diag(g) Uᵀ v, batched over leading axes (the pseudo-inverse's step from its SVD factors)."""
    return np.einsum("...ij,...i->...j", Vt, g * np.einsum("...ji,...j->...i", U, v))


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


class RightInverse(Frozen, ABC):
    """A right inverse J#(x) of the task Jacobian.

    Attributes:
        cond_max: Condition number above which a configuration counts as singular.
    """

    cond_max: float = DEFAULT_COND_MAX
    #: The compiled twin, built with the inverse (None: the core does not hold it).
    _twin: Any = None

    @property
    @abstractmethod
    def name(self) -> str:
        """A short name for reports (``"pinv"``, ``"eq28"``, ...)."""

    def check_task(self, task_map: TaskMap) -> None:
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
        """This inverse's compiled twin (``extjac._core.Inverse``, built with it), or None: then
        the solvers call :meth:`apply_one`. None for an inverse the core does not hold, and
        whenever the Python backend is selected (:mod:`extjac.backend`, asked at every call)."""
        return self._twin if backend.core() is not None else None

    def apply_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        """J#(x) v at one configuration (x (n,), J (m, n), v (m,)), with its condition.

        The solvers' hot path: the arguments must be finite float arrays of those
        shapes, nothing is checked here (the public :meth:`apply` checks). The
        compiled twin answers where the core is active, else the Python reference
        with one point: the exact condition number, and no step (NaN dx, infinite
        condition) where the matrix cannot be inverted.
        """
        core = self.core_inverse()
        if core is not None:
            return OneStep(*core.step(x, J, v))
        return self._reference_one(x, J, v)

    def _reference_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        """The Python reference at one point. This default, for an inverse of the user's
        own, uses :meth:`apply`, :meth:`condition` and :meth:`orientation`."""
        return OneStep(self.apply(x, J, v), float(self.condition(x, J)), self.orientation(x, J))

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

    #: Whether the inverse needs n > m (the extended Jacobian has something to extend).
    needs_redundancy: bool = False

    def _check_extension(self, J: np.ndarray) -> None:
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
        module = backend.compiled()
        self._twin = None if module is None else module.PseudoInverse(self.cond_max, self.damping)
        self._freeze()

    def __reduce__(self) -> tuple[type[PseudoInverse], tuple[float, float]]:
        """Pickled as its settings: the compiled twin is built again where it is unpickled."""
        return (PseudoInverse, (self.cond_max, self.damping))

    @property
    def name(self) -> str:
        return "pinv" if self.damping == 0 else "dls"

    def __repr__(self) -> str:
        return "PseudoInverse()" if self.damping == 0 else f"PseudoInverse(damping={self.damping:g})"

    # Through the SVD J = U Σ Vᵀ: J# = V diag(g) Uᵀ with g = 1/σ, or σ/(σ² + λ²) damped,
    # and the condition from the same σ. Forming J Jᵀ would square the condition number
    # and lose J J^{P#} = I near singularities.
    def _factors(self, J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """U (m, m), g (m,), Vᵀ (m, n) and κ of J (m, n), batched: κ = σ_1/σ_m (inf where σ_m = 0),
        or damped ((σ_1² + λ²)/(σ_m² + λ²))^{1/2}, that of J Jᵀ + λ² I (eigenvalues σ² + λ²) square-rooted."""
        U, s, Vt = np.linalg.svd(J, full_matrices=False)
        lam2 = self.damping**2
        if not lam2:
            return U, np.divide(1.0, s, out=np.full(s.shape, np.inf), where=s > 0), Vt, _ratio(s)
        return U, s / (s**2 + lam2), Vt, np.sqrt((s[..., 0] ** 2 + lam2) / (s[..., -1] ** 2 + lam2))

    def _checked_factors(self, x: np.ndarray, J: np.ndarray) -> tuple[np.ndarray, ...]:
        """:meth:`_factors` for the public methods: :class:`SingularityError` where J lost rank."""
        factors = self._factors(J)
        if not np.all(factors[3] < np.inf):
            self.check(x, J)  # raises: an infinite condition number is above every cond_max
        return factors

    def apply(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> np.ndarray:
        x, J, v = self._checked_with(x, J, v)
        U, g, Vt, _ = self._checked_factors(x, J)
        return _pseudo_step(U, g, Vt, v)

    def _reference_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        U, g, Vt, kappa = self._factors(J)
        return OneStep(_pseudo_step(U, g, Vt, v), float(kappa), None) if kappa < np.inf else _no_step(J.shape[1])

    def matrix(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        U, g, Vt, _ = self._checked_factors(*self._checked(x, J))
        return np.swapaxes(Vt, -1, -2) * g[..., None, :] @ np.swapaxes(U, -1, -2)

    def condition(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        x, J = self._checked(x, J)
        return self._factors(J)[3]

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
        self._twin = _extended_twin(augmenter, self.cond_max)
        self._freeze()

    def __reduce__(self) -> tuple[type[ExtendedJacobian], tuple[Augmenter, float, str | None]]:
        """Pickled as its augmenter and settings: the compiled twin is built again where it is unpickled."""
        return (ExtendedJacobian, (self.augmenter, self.cond_max, self._name))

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

    @staticmethod
    def _solve(A: np.ndarray, v: np.ndarray) -> np.ndarray:
        """dx with [J; Dh] dx = (v, 0), for A = [J; Dh] of shape (n, n) or (N, n, n)."""
        r = A.shape[-1] - v.shape[-1]
        rhs = np.concatenate([v, np.zeros(v.shape[:-1] + (r,))], axis=-1)
        return np.linalg.solve(A, rhs[..., None])[..., 0]

    def apply(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> np.ndarray:
        x, J, v = self._checked_with(x, J, v)
        A = self._extended(x, J)
        try:
            return self._solve(A, v)
        except np.linalg.LinAlgError:  # LAPACK's "singular matrix": a SingularityError naming where
            self.check(x, J)  # raises: an exactly singular matrix has an infinite condition number
            raise

    def apply_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        core = self.core_inverse()
        if core is not None:
            return OneStep(*core.step(x, J, v))
        module = backend.core()
        if module is not None:  # an augmenter the core does not hold: its Dh, the core's solve
            return OneStep(*module.extended_step(J, self.augmenter.differential_one(x), v, self.cond_max))
        return self._reference_one(x, J, v)

    def _reference_one(self, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> OneStep:
        A = np.concatenate((J, self.augmenter.differential_one(x)))
        # a Dh of the user's own with NaN (the SVD does not converge; inf gives a NaN κ, so inf) or
        # an exactly zero pivot the SVD did not see: no step
        with contextlib.suppress(np.linalg.LinAlgError):
            cond = float(_condition(A))
            if cond < np.inf:
                return OneStep(self._solve(A, v), cond, _det_sign(A))
        return _no_step(J.shape[1])

    def matrix(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        x, J = self._checked(x, J)
        m = J.shape[-2]
        return np.linalg.inv(self._extended(x, J))[..., :, :m]

    def condition(self, x: np.ndarray, J: np.ndarray) -> np.ndarray:
        return _condition(self.extended(x, J))

    def orientation(self, x: np.ndarray, J: np.ndarray) -> float | None:
        return _det_sign(self.extended(x, J))


def _det_sign(A: np.ndarray) -> float:
    """The sign of det A (of an LU factorisation: the pivots' signs and the permutation's)."""
    return float(np.sign(np.linalg.det(A)))


def _extended_twin(augmenter: Augmenter, cond_max: float) -> Any | None:
    """The core's extended Jacobian on the augmenter's compiled twin, or None where the
    core cannot be loaded or does not hold the augmenter.

    The augmenter's twin is asked for with the core selected: it was built when the
    augmenter was made, and its :meth:`~extjac.augmenters.base.Augmenter.core_augmenter`
    answers None while the Python backend is selected.
    """
    module = backend.compiled()
    if module is None:
        return None
    with backend.use("core"):
        twin = augmenter.core_augmenter()
    return None if twin is None else module.ExtendedJacobian(twin, cond_max)
