r"""The null-space codistribution, its contract :class:`Codistribution`: 1-forms ω(x) annihilating Jᵀ.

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
:class:`~extjac.codistribution.TaskCodistribution` alone chooses greedily at one
configuration (:func:`~extjac.codistribution.greedy_leaf`).
"""


from __future__ import annotations

import contextlib
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_points, describe, integer
from ..errors import CodistributionError, InvalidValueError

__all__ = ["Codistribution", "check_leaf", "coordinate_dependence", "singular_forms_error", "solve_or_inf"]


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


def solve_or_inf(G: np.ndarray, B: np.ndarray) -> np.ndarray:
    """G⁻¹ B for a batch (G (N, r, r), B (N, r, k)); inf rows where G is singular."""
    try:
        return np.linalg.solve(G, B)
    except np.linalg.LinAlgError:
        out = np.full(B.shape, np.inf)
        for i in range(G.shape[0]):
            with contextlib.suppress(np.linalg.LinAlgError):  # a singular one stays inf
                out[i] = np.linalg.solve(G[i], B[i])
        return out


def check_leaf(leaf: Sequence[int], n: int, r: int) -> tuple[int, ...]:
    """``leaf`` as r distinct 0-based coordinates of 0..n − 1, or an error naming what is wrong."""
    if isinstance(leaf, (str, bytes)) or np.ndim(leaf) > 1:
        raise InvalidValueError(f"leaf coordinates must be integers, got {describe(leaf)}")
    out = tuple(integer(j, "leaf coordinate") for j in np.atleast_1d(np.asarray(leaf, dtype=object)))
    if len(out) != r or len(set(out)) != r:
        raise CodistributionError(f"need {r} distinct leaf coordinate(s) (the redundancy), got {list(out)}")
    bad = [j for j in out if not 0 <= j < n]
    if bad:
        raise CodistributionError(f"leaf coordinates must be in 0..{n - 1} (0-based), got {bad}")
    return out
