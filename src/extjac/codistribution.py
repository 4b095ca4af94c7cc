r"""The null-space codistribution: 1-forms ω(x) annihilating Jᵀ.

The pseudo-inverse's codistribution is spanned by r = n − m row vectors ω_i(x) with
J(x) ω_iᵀ = 0. They are normalised so that their block on r chosen *leaf
coordinates* L is the identity, ω[:, L] = I_r, which makes them restrict to dz on
leaves of a foliation along those coordinates. With O the other m coordinates,

.. math::  J_O\,\omega_O^T + J_L\,\omega_L^T = 0 \;\Rightarrow\; \omega_O^T = -J_O^{-1} J_L,

which exists exactly where the leaf block of the null space is invertible. For
POLYCRANK with L = {x4} this is Eq. 26 (:func:`extjac.paper.polycrank.omega`, also
available as the closed-form :func:`extjac.paper.polycrank.codistribution`).

ω does not depend on the task's orientation chart; for a
:class:`~extjac.task_maps.FrameTaskMap` it is computed from the chart-free Jacobian.

The leaf coordinates are chosen over a region by :mod:`extjac.leaf_choice`;
:class:`TaskCodistribution` alone chooses greedily at one configuration.
"""


from __future__ import annotations

import contextlib
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from . import backend
from ._validation import as_points, describe, integer, positive
from .errors import CodistributionError, InvalidValueError

if TYPE_CHECKING:
    from .task_maps import TaskMap

__all__ = [
    "Codistribution",
    "DirectedCodistribution",
    "FunctionCodistribution",
    "TaskCodistribution",
    "coordinate_dependence",
    "greedy_leaf",
]


def coordinate_dependence(
    function: Callable[[np.ndarray], np.ndarray], lower: ArrayLike, upper: ArrayLike, samples: int = 24, seed: int = 0
) -> np.ndarray:
    """Which coordinates a batched function of x depends on over a box, shape (n,) bool.

    Checked numerically: at ``samples`` random points each coordinate is moved across
    a third of its range; a coordinate whose moves never change the function (to
    1e-12 relative) is reported independent, so that it can be integrated exactly.
    """
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    n = lo.size
    X = lo + (hi - lo) * rng.uniform(0.1, 0.9, size=(samples, n))
    base = function(X)
    scale = 1e-12 * (1.0 + np.abs(base))
    dep = np.zeros(n, dtype=bool)
    for j in range(n):
        Y = X.copy()
        Y[:, j] = lo[j] + np.mod(Y[:, j] - lo[j] + (hi[j] - lo[j]) / 3.0, hi[j] - lo[j])
        dep[j] = bool(np.any(np.abs(function(Y) - base) > scale))
    return dep


def greedy_leaf(jacobian: np.ndarray, r: int) -> tuple[int, ...]:
    """The greedy leaf choice at one configuration, sorted 0-based coordinates.

    For each of the r forms in turn: the coordinate along which the remaining null
    space is most transverse (largest |component| of an orthonormal null basis),
    whose direction is then eliminated from the remaining null vectors.

    Args:
        jacobian: A Jacobian with J's null space at the configuration, shape (m, n).
        r: Number of leaf coordinates (the redundancy).
    """
    import scipy.linalg

    null = scipy.linalg.null_space(jacobian)  # (n, ≥ r)
    chosen: list[int] = []
    for _ in range(r):
        scores = np.abs(null).max(axis=1)
        scores[chosen] = -1.0
        j = int(np.argmax(scores))
        chosen.append(j)
        # remove the chosen direction from the remaining null vectors
        k = int(np.argmax(np.abs(null[j])))
        pivot = null[:, k] / null[j, k]
        null = np.delete(null - np.outer(pivot, null[j]), k, axis=1)
    return tuple(sorted(chosen))



def singular_forms_error(leaf: Sequence[int], x: np.ndarray, det: float, singular_tol: float) -> CodistributionError:
    """The error of ω that cannot be normalised on the leaf coordinates at x (|det| of the
    leaf block below ``singular_tol``, or ω not finite: det 0); the Python check and the
    compiled core both raise it."""
    return CodistributionError(
        f"omega cannot be normalised on leaf coordinate(s) {[f'x{j + 1}' for j in leaf]} at "
        f"x = {np.round(np.asarray(x, dtype=float), 6).tolist()}: the null space of J has no component there "
        f"(leaf |det| = {max(det, 0.0):.2e} < {singular_tol:.0e}); choose other leaf coordinates"
    )


class Codistribution(ABC):
    """ω(x) ∈ R^{r×n}, batched, normalised on leaf coordinates.

    Subclasses set ``n``, ``r`` and ``leaf`` and implement :meth:`evaluate_unchecked`;
    the checked :meth:`value`, the Jacobian and the leaf determinant derive from it.

    Attributes:
        n: Joint coordinates.
        r: Number of forms.
        leaf: The 0-based leaf coordinates (r of them).
        singular_tol: |det| of the leaf block of the orthonormal null basis below
            which a configuration counts as singular for this normalisation.
    """

    n: int
    r: int
    leaf: tuple[int, ...]
    singular_tol: float = 1e-9
    #: Whether ω is one vectorised expression, costing about the same for 1 or 200
    #: points (the geometric design's collocation relies on it); False for ω
    #: through a per-point loop such as Pinocchio's.
    vectorised: bool = False

    def normalisation(self) -> str:
        """What ω is normalised on, for messages: ``leaf coordinate(s) ['x4']``."""
        return f"leaf coordinate(s) {[f'x{j + 1}' for j in self.leaf]}"

    def orientation(self, points: np.ndarray) -> np.ndarray | None:
        """A continuous signed function of x whose sign flips where the normalisation is
        singular, shape (N,), or None where this codistribution cannot tell (default).

        ω itself may stay finite through such a place along a curve (0/0), so a curve
        that crosses it is found by this sign: for forms from J it is det(J_O) (the
        normalising component of the null vector that is polynomial in J).

        Args:
            points: Validated configurations, shape (N, n).
        """
        return None

    def value(self, x: ArrayLike) -> np.ndarray:
        """ω(x), shape (r, n) or (N, r, n).

        Raises:
            CodistributionError: At a configuration where the leaf block of the null
                space is singular (ω would be infinite), naming it.
        """
        pts, single = as_points(x, self.n, "x")
        w = self.check(pts, self.evaluate_unchecked(pts))
        return w[0] if single else w

    @abstractmethod
    def evaluate_unchecked(self, points: np.ndarray) -> np.ndarray:
        """ω at validated points, without the singularity check.

        For callers that check themselves (the region inspection, the geometric
        design's sweeps): where the leaf block of the null space is singular the
        result is non-finite (inf or NaN) instead of an error.

        Args:
            points: Configurations x, shape (N, n), already validated.

        Returns:
            ω, shape (N, r, n).
        """

    def check(self, points: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Raise where ω's normalisation is singular; return ``w`` otherwise.

        A configuration counts as singular where ω is not finite or the leaf block
        of an orthonormal null basis has |det| < ``singular_tol`` (see
        :meth:`leaf_determinant`).

        Args:
            points: Configurations x, shape (N, n) (named in the error).
            w: ω at ``points`` from :meth:`evaluate_unchecked`, shape (N, r, n).

        Returns:
            ``w`` itself.

        Raises:
            CodistributionError: At the worst such configuration, naming it.
        """
        det = self._leaf_det(w)  # 0 where w is not finite
        if np.any(det < self.singular_tol):
            finite = np.all(np.isfinite(w), axis=(1, 2))
            i = int(np.argmin(np.where(finite, det, -1.0)))
            raise self.singular_error(points[i], float(det[i]))
        return w

    def singular_error(self, x: np.ndarray, det: float) -> CodistributionError:
        """The error :meth:`check` raises at x, where the normalisation's |det| is ``det``."""
        return singular_forms_error(self.leaf, x, det, self.singular_tol)

    def leaf_sweep(self, points: np.ndarray, leaf: int) -> Callable[[np.ndarray], np.ndarray]:
        """ω at fixed points whose leaf coordinate alone changes, for r = 1.

        The geometric design evaluates ω again and again at the same transverse
        coordinates (the homotopy's nodes) with a new leaf coordinate z each sweep.
        Returns ``f`` with ``f(z)`` = ω at ``points`` with column ``leaf`` set to z,
        shape (N, n), unchecked (non-finite where ω is singular). Closed forms may
        precompute what does not depend on z; by default it re-evaluates ω.

        Args:
            points: Validated points (N, n); only their other columns are used.
            leaf: The 0-based leaf coordinate.
        """
        P = np.array(points, dtype=float)

        def sweep(z: np.ndarray) -> np.ndarray:
            P[:, leaf] = z
            return self.evaluate_unchecked(P)[:, 0]

        return sweep

    def jacobian(self, x: ArrayLike, step: float = 1e-6) -> np.ndarray:
        """∂ω_ij/∂x_l, shape (r, n, n) or (N, r, n, n): central differences of ω
        (subclasses with a closed form override this)."""
        pts, single = as_points(x, self.n, "x")
        D = self.jacobian_unchecked(pts, step)
        return D[0] if single else D

    def jacobian_unchecked(self, points: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """∂ω_ij/∂x_l at validated points (N, n), shape (N, r, n, n), without checks.

        Central differences of :meth:`evaluate_unchecked` with ``step`` (rad), so
        non-finite near a singularity of ω; subclasses with a closed form override it.
        """
        N, n = points.shape
        E = np.eye(n) * step
        plus = (points[:, None, :] + E[None]).reshape(-1, n)
        minus = (points[:, None, :] - E[None]).reshape(-1, n)
        W = self.evaluate_unchecked(np.vstack([plus, minus]))  # (2 N n, r, n)
        Wp, Wm = W[: N * n].reshape(N, n, self.r, n), W[N * n :].reshape(N, n, self.r, n)
        return np.moveaxis((Wp - Wm) / (2 * step), 1, 3)  # (N, r, n_j, n_l)

    def leaf_determinant(self, x: ArrayLike) -> np.ndarray:
        """|det| of the leaf block of an orthonormal basis of the null space, shape (N,).

        1 means the leaves are transverse to the null space at their best; 0 that the
        normalisation ω[:, L] = I is impossible (ω blows up). For r = 1 it is the
        |component| of the unit null vector along the leaf coordinate.
        """
        pts, _ = as_points(x, self.n, "x")
        return self._leaf_det(self.evaluate_unchecked(pts))

    @classmethod
    def leaf_determinant_of(cls, w: np.ndarray) -> np.ndarray:
        """:meth:`leaf_determinant` from forms already evaluated, ω (N, r, n) ↦ (N,)
        (0 where ω is not finite), for callers that have ω at hand."""
        return cls._leaf_det(w)

    @staticmethod
    def _leaf_det(w: np.ndarray) -> np.ndarray:
        # Rows of w span the null space with leaf block I. Orthonormal rows are
        # G^{-1/2} w with G = w wᵀ, whose leaf block G^{-1/2} has |det| = det(G)^{-1/2}.
        with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
            if w.shape[-2] == 1:  # r = 1: G = ‖ω‖², no batched determinant needed
                out = 1.0 / np.sqrt(np.einsum("...ij,...ij->...", w, w))
            else:
                gram = w @ np.swapaxes(w, -1, -2)
                out = 1.0 / np.sqrt(np.linalg.det(gram))
        out[~np.isfinite(out)] = 0.0
        return out

    def depends_on(self, lower: np.ndarray, upper: np.ndarray, samples: int = 24, seed: int = 0) -> np.ndarray:
        """Which coordinates ω depends on over the box [lower, upper], shape (n,) bool
        (see :func:`coordinate_dependence`)."""
        return coordinate_dependence(self.evaluate_unchecked, lower, upper, samples, seed)


class TaskCodistribution(Codistribution):
    """ω from a task map's Jacobian: works for any robot.

    Args:
        task_map: The task map (its chart-free ``spatial_jacobian`` is used).
        leaf: 0-based leaf coordinates, r of them. Default: for each form, the
            coordinate along which the null space is most transverse at
            ``reference`` (greedy on the orthonormal null basis).
        reference: Configuration used to choose default leaf coordinates (default:
            the task's reference configuration).
        singular_tol: See :class:`Codistribution`.

    Raises:
        CodistributionError: The task has no redundancy, or bad leaf coordinates.
    """

    def __init__(
        self,
        task_map: TaskMap,
        leaf: Sequence[int] | None = None,
        reference: ArrayLike | None = None,
        singular_tol: float = 1e-9,
    ) -> None:
        """See the class docstring."""
        self.task_map = task_map
        self.n = task_map.n
        self.r = task_map.redundancy
        self.singular_tol = positive(singular_tol, "singular_tol")
        if self.r < 1:
            raise CodistributionError(f"the task has no redundancy (n = {self.n}, m = {task_map.m}): no null space")
        self._task_jacobian = task_map.spatial_jacobian
        if leaf is None:
            reference = task_map.reference if reference is None else reference
            leaf = self._default_leaf(np.asarray(reference, dtype=float))
        self.leaf = _check_leaf(leaf, self.n, self.r)
        self.others = tuple(j for j in range(self.n) if j not in self.leaf)

    def _default_leaf(self, x: np.ndarray) -> tuple[int, ...]:
        return greedy_leaf(self._task_jacobian(x), self.r)

    def orientation(self, points: np.ndarray) -> np.ndarray:
        """det(J_O) of the chart-free Jacobian, shape (N,)."""
        J = self._task_jacobian(points)
        return np.asarray(np.linalg.det(J[:, :, list(self.others)]))

    def __repr__(self) -> str:
        return f"TaskCodistribution({self.task_map!r}, leaf={self.leaf})"

    def evaluate_unchecked(self, points: np.ndarray) -> np.ndarray:
        """ω_O = −(J_O⁻¹ J_L)ᵀ, ω_L = I from the chart-free Jacobian; inf where J_O is singular."""
        core = self.task_map.core_task()
        if core is not None:  # the same forms, point by point in C++ on every core
            W = core.null_forms(np.ascontiguousarray(points, dtype=float), list(self.leaf), backend.threads())
            return np.asarray(W).reshape(points.shape[0], self.r, self.n)
        J = self._task_jacobian(points)  # (N, m, n)
        JO = J[:, :, list(self.others)]
        JL = J[:, :, list(self.leaf)]
        N = points.shape[0]
        w = np.zeros((N, self.r, self.n))
        sol = _solve_or_inf(JO, -JL)  # (N, m, r); inf where a block is exactly singular
        w[:, :, list(self.others)] = np.swapaxes(sol, 1, 2)
        w[:, np.arange(self.r), list(self.leaf)] = 1.0
        return w


class FunctionCodistribution(Codistribution):
    """ω from a vectorised closed form, e.g. Eq. 26 for POLYCRANK.

    Args:
        function: x (N, n) ↦ ω (N, n) for r = 1, or (N, r, n).
        n: Joint coordinates.
        r: Number of forms.
        leaf: 0-based leaf coordinates.
        name: For reports.
        jacobian_function: x (N, n) ↦ ∂ω (N, [r,] n, n), analytic (optional).
        leaf_function: For r = 1, (points (N, n), leaf) ↦ a function of z (N,)
            giving ω there with the leaf coordinate set to z, (N, n) — a closed form
            that precomputes what does not depend on z (see
            :meth:`Codistribution.leaf_sweep`), or None for a leaf it has no
            shortcut for; optional.
        orientation_function: x (N, n) ↦ (N,), see :meth:`Codistribution.orientation`; optional.
    """

    vectorised = True

    def __init__(
        self,
        function: Callable[[np.ndarray], np.ndarray],
        n: int,
        r: int,
        leaf: Sequence[int],
        name: str = "",
        jacobian_function: Callable[[np.ndarray], np.ndarray] | None = None,
        leaf_function: Callable[[np.ndarray, int], Callable[[np.ndarray], np.ndarray] | None] | None = None,
        orientation_function: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        """See the class docstring."""
        self.function = function
        self.orientation_function = orientation_function
        self.jacobian_function = jacobian_function
        self.leaf_function = leaf_function
        self.n, self.r = integer(n, "n", minimum=1), integer(r, "r", minimum=1)
        self.leaf = _check_leaf(leaf, self.n, self.r)
        self.name = name

    def jacobian_unchecked(self, points: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """∂ω from ``jacobian_function`` when given (``step`` unused), else differences."""
        if self.jacobian_function is None:
            return super().jacobian_unchecked(points, step)
        with np.errstate(divide="ignore", invalid="ignore"):
            D = np.asarray(self.jacobian_function(points), dtype=float)
        return D.reshape(points.shape[0], self.r, self.n, self.n)

    def leaf_sweep(self, points: np.ndarray, leaf: int) -> Callable[[np.ndarray], np.ndarray]:
        """The closed form's ``leaf_function`` sweep where it has one, else the default."""
        sweep = None
        if self.leaf_function is not None and self.r == 1:
            sweep = self.leaf_function(np.asarray(points, dtype=float), int(leaf))
        return super().leaf_sweep(points, leaf) if sweep is None else sweep

    def __repr__(self) -> str:
        return f"FunctionCodistribution({self.name or self.function!r})"

    def orientation(self, points: np.ndarray) -> np.ndarray | None:
        """``orientation_function`` at the points, or None without one."""
        if self.orientation_function is None:
            return None
        return np.asarray(self.orientation_function(points), dtype=float).reshape(points.shape[0])

    def evaluate_unchecked(self, points: np.ndarray) -> np.ndarray:
        """The closed form at ``points``, shape (N, r, n); its divisions by zero give inf."""
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.asarray(self.function(points), dtype=float)
        return w.reshape(points.shape[0], self.r, self.n)


class DirectedCodistribution(Codistribution):
    r"""The forms of another codistribution normalised on leaf directions, ω V = I_r.

    A foliation whose leaves are the r-planes spanned by the orthonormal columns of V
    (n × r) needs ω to restrict to dζ on them; from any normalisation ω_b of the same
    forms (they span the same row space),

    .. math::  \omega = (\omega_b V)^{-1}\,\omega_b,\qquad
               \partial_l\omega = (\omega_b V)^{-1}\big(\partial_l\omega_b - (\partial_l\omega_b\,V)\,\omega\big).

    For r = 1 and v = e_k this is the normalisation on the coordinate x_k. The leaf
    determinant (:meth:`Codistribution.leaf_determinant`) is then |det(N V)| for an
    orthonormal null basis N: how transverse the leaves are to the null space.

    ω goes through ω_b, so it is singular where either normalisation is: give a base
    normalised on the coordinates along which V is largest (the geometric design does,
    when it makes ω from a task map). :meth:`value` names the base's failure as such.

    Args:
        base: The forms in any normalisation (e.g. on leaf coordinates).
        directions: V, shape (n, r) with orthonormal columns (or (n,) for r = 1).

    Attributes:
        directions: V, read-only, shape (n, r).
        leaf: The base's leaf coordinates (they name its normalisation only).

    Raises:
        CodistributionError: V of the wrong shape, not finite or not orthonormal.
    """

    def __init__(self, base: Codistribution, directions: ArrayLike) -> None:
        """See the class docstring."""
        self.base = base
        self.n, self.r, self.leaf, self.singular_tol = base.n, base.r, base.leaf, base.singular_tol
        self.vectorised = base.vectorised
        V = np.array(directions, dtype=float).reshape(base.n, -1) if np.size(directions) == base.n * base.r else None
        if V is None or V.shape[1] != base.r or not np.all(np.isfinite(V)):
            raise CodistributionError(
                f"leaf directions must be {base.r} finite vector(s) of length {base.n}, got {describe(directions)}"
            )
        if not np.allclose(V.T @ V, np.eye(base.r), rtol=0.0, atol=1e-12):
            raise CodistributionError("leaf directions must be orthonormal (columns of V with VᵀV = I)")
        V.setflags(write=False)
        self.directions = V

    def __repr__(self) -> str:
        return f"DirectedCodistribution({self.base!r}, directions={np.round(self.directions, 6).tolist()})"

    def _normalised(self, wb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ω = (ω_b V)⁻¹ ω_b, G = ω_b V) from the base's forms; ω non-finite where G is singular."""
        G = wb @ self.directions  # (N, r, r)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            return (wb / G if self.r == 1 else _solve_or_inf(G, wb)), G

    def evaluate_unchecked(self, points: np.ndarray) -> np.ndarray:
        """(ω_b V)⁻¹ ω_b at validated points, shape (N, r, n); non-finite where ω_b V is singular."""
        return self._normalised(self.base.evaluate_unchecked(points))[0]

    def jacobian_unchecked(self, points: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """∂ω from the base's ∂ω_b (class docstring), shape (N, r, n, n)."""
        w, G = self._normalised(self.base.evaluate_unchecked(points))
        Db = self.base.jacobian_unchecked(points, step)  # (N, r, n_j, n_l)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            DbV = np.einsum("nijl,ja->nial", Db, self.directions)  # (N, r, r, n_l)
            inner = Db - np.einsum("nial,naj->nijl", DbV, w)
            if self.r == 1:
                return inner / G[:, :, :, None]
            N, r, n = w.shape
            flat = _solve_or_inf(G, inner.reshape(N, r, n * n))
        return flat.reshape(N, r, n, n)

    def value(self, x: ArrayLike) -> np.ndarray:
        """ω(x), shape (r, n) or (N, r, n).

        Raises:
            CodistributionError: Where the base's normalisation is singular (its own
                message) or the directions' is (naming them).
        """
        pts, single = as_points(x, self.n, "x")
        w = self.check(pts, self._normalised(self.base.check(pts, self.base.evaluate_unchecked(pts)))[0])
        return w[0] if single else w

    def orientation(self, points: np.ndarray) -> np.ndarray | None:
        """The base's orientation times det(ω_b V): up to a positive factor the null vector's
        component along V (ω_b = n / n_L, the base's orientation ∝ n_L), whose sign flips
        where the directions' normalisation fails; where the base's fails, ω_b and this are
        not finite."""
        base = self.base.orientation(points)
        if base is None:
            return None
        G = self._normalised(self.base.evaluate_unchecked(points))[1]
        with np.errstate(all="ignore"):
            return np.asarray(base * (G[:, 0, 0] if self.r == 1 else np.linalg.det(G)))

    def normalisation(self) -> str:
        """``leaf direction(s) [[...]]``, for messages."""
        return f"leaf direction(s) {np.round(self.directions.T, 6).tolist()}"

    def singular_error(self, x: np.ndarray, det: float) -> CodistributionError:
        """The error of :meth:`Codistribution.check`, naming the leaf directions."""
        return CodistributionError(
            f"omega cannot be normalised on the {self.normalisation()} at "
            f"x = {np.round(np.asarray(x, dtype=float), 6).tolist()}: the null space of J is (nearly) orthogonal "
            f"to them (leaf |det| = {max(det, 0.0):.2e} < {self.singular_tol:.0e}); choose other directions"
        )


def _solve_or_inf(G: np.ndarray, B: np.ndarray) -> np.ndarray:
    """G⁻¹ B for a batch (G (N, r, r), B (N, r, k)); inf rows where G is singular."""
    try:
        return np.linalg.solve(G, B)
    except np.linalg.LinAlgError:
        out = np.full(B.shape, np.inf)
        for i in range(G.shape[0]):
            with contextlib.suppress(np.linalg.LinAlgError):  # a singular one stays inf
                out[i] = np.linalg.solve(G[i], B[i])
        return out


def _check_leaf(leaf: Sequence[int], n: int, r: int) -> tuple[int, ...]:
    if isinstance(leaf, (str, bytes)) or np.ndim(leaf) > 1:
        raise InvalidValueError(f"leaf coordinates must be integers, got {describe(leaf)}")
    out = tuple(integer(j, "leaf coordinate") for j in np.atleast_1d(np.asarray(leaf, dtype=object)))
    if len(out) != r or len(set(out)) != r:
        raise CodistributionError(f"need {r} distinct leaf coordinate(s) (the redundancy), got {list(out)}")
    bad = [j for j in out if not 0 <= j < n]
    if bad:
        raise CodistributionError(f"leaf coordinates must be in 0..{n - 1} (0-based), got {bad}")
    return out
