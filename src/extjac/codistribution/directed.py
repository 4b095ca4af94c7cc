"""The forms of another codistribution normalised on leaf directions, ω V = I_r:
:class:`DirectedCodistribution`."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_points, describe
from ..errors import CodistributionError
from .base import Codistribution, solve_or_inf

__all__ = ["DirectedCodistribution"]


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
            return (wb / G if self.r == 1 else solve_or_inf(G, wb)), G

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
            flat = solve_or_inf(G, inner.reshape(N, r, n * n))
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
