r"""The characteristic equations of a geometric design's foliation and their fixed-step RK4.

With the homotopy Φ_t and its field X̃ (:mod:`~extjac.augmenters.geometric`), h(x) = z(0)
on the characteristic

.. math::  \frac{dz_i}{dt} = -\,\omega_i(\Phi_t(y, z))\cdot \tilde X(y),\qquad z(1) = x_L
           \ (\text{or } V^T x \text{ along directions}).

Dh by forward sensitivity: the variational equation of the characteristic ODE,
integrated with the same RK4,

.. math::  \frac{ds}{dt} = -(\partial_k\omega\cdot\tilde X)\,s + g,\quad
           g_i = -\big(t\,\partial_i\omega\cdot\tilde X + \omega_i\big)\ (i \ne k),\ g_k = 0,
           \quad s(1) = e_k,\quad Dh = s(0),

which needs ∂ω/∂x (analytic for Eq. 26, finite differences of ω otherwise). For
r > 1, s = ∂z/∂x has shape (r, n): differentiating f_i = −Σ_j ω_ij(Φ_t) X̃_j in x_l,
where ∂Φ_t,q/∂x_l = t δ_ql off L and ∂Φ_t,L_a/∂x_l = s_al, with
(ωX̃)_iq = Σ_j X̃_j ∂ω_ij/∂x_q,

.. math::  \frac{ds}{dt} = A\,s + g,\quad A_{ia} = -(\omega\tilde X)_{i L_a},\quad
           g_{il} = -\big(t\,(\omega\tilde X)_{il} + \omega_{il}\big)\ (l \notin L),\ g_{il} = 0\ (l \in L),
           \quad s(1)_{a l} = \delta_{l L_a},\quad Dh = s(0),

which is the r = 1 equation above with a = A.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._deadline import check_deadline
from ..codistribution import Codistribution

__all__ = ["Foliation", "rk4_backward"]


@dataclass(frozen=True, eq=False)
class Foliation:
    """The leaves, the zero-leaf and the homotopy of a design, and the ODE they give.

    Attributes:
        codistribution: ω, normalised on the leaves (ω[:, L] = I_r, or ω V = I_r).
        zero_leaf: c (its leaf entries 0, or P c = c), shape (n,).
        leaf: The leaf coordinates L, 0-based.
        direction: V (n, r) with orthonormal columns, or None: leaves along L.
        projection: P = I − V Vᵀ (onto the transverse coordinates), or None without a direction.
    """

    codistribution: Codistribution
    zero_leaf: np.ndarray
    leaf: list[int]
    direction: np.ndarray | None = None
    projection: np.ndarray | None = None

    def point(self, t: float | np.ndarray, x: np.ndarray, Xt: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Φ_t(y, z): transverse t·y + (1 − t)·c, leaf coordinates z (B, r); along
        directions V, c + t X̃ + V z. ``t`` is a number or per point, shape (B, 1)."""
        if self.direction is not None:
            return self.zero_leaf + t * Xt + z @ self.direction.T
        p = t * x + (1.0 - t) * self.zero_leaf
        p[:, self.leaf] = z
        return p

    def tilde_x(self, x: np.ndarray) -> np.ndarray:
        """X̃(y) = (y − c, 0): the homotopy's field with its leaf entries 0; along
        directions V, P (x − c) with P = I − V Vᵀ."""
        if self.projection is not None:
            return (x - self.zero_leaf) @ self.projection
        X = x - self.zero_leaf
        X[:, self.leaf] = 0.0
        return X

    def start(self, x: np.ndarray) -> np.ndarray:
        """z(1): the leaf coordinates x_L, or Vᵀ x along directions, shape (B, r)."""
        return x[:, self.leaf].copy() if self.direction is None else x @ self.direction

    def rhs(self, t: float | np.ndarray, x: np.ndarray, Xt: np.ndarray, z: np.ndarray) -> np.ndarray:
        """dz_i/dt = −ω_i(Φ_t(y, z))·X̃(y), shape (B, r)."""
        w = self.codistribution.value(self.point(t, x, Xt, z))  # (B, r, n)
        return -np.sum(w * Xt[:, None, :], axis=2)

    def rhs_with_sensitivity(
        self, t: float | np.ndarray, x: np.ndarray, Xt: np.ndarray, u: np.ndarray, checked: bool = True
    ) -> np.ndarray:
        """d(z, s)/dt for the state u = (z, s) of shape (B, r, 1 + n), s = ∂z/∂x (B, r, n).

        ds/dt = A s + g with A_ia = −(ωX̃)_{i L_a} and g_il = −(t (ωX̃)_il + ω_il) off the
        leaf coordinates (module docstring); along directions V, A = −(ωX̃) V and
        g = −(t (ωX̃) + ω) P. Unchecked (``checked`` False), rows where ω is singular are NaN.
        """
        z, s = u[:, :, 0], u[:, :, 1:]
        p = self.point(t, x, Xt, z)
        cod = self.codistribution
        if checked:
            w = cod.value(p)  # (B, r, n)
            Dw = cod.jacobian(p)  # (B, r, n_j, n_l)
        else:
            w = cod.evaluate_unchecked(p)
            w[cod.leaf_determinant_of(w) < cod.singular_tol] = np.nan
            with np.errstate(all="ignore"):
                Dw = cod.jacobian_unchecked(p)
        dz = -np.sum(w * Xt[:, None, :], axis=2)
        # Σ_j X̃_j ∂ω_ij/∂x_l, one form at a time (r = 1: the very arithmetic of the r = 1 design)
        wX = np.stack([np.einsum("bj,bjl->bl", Xt, Dw[:, i]) for i in range(self.codistribution.r)], axis=1)
        tt = t if np.ndim(t) == 0 else np.reshape(t, (-1, 1, 1))
        if self.projection is None:  # leaves along coordinates
            A = -wX[:, :, self.leaf]  # (B, r, r)
            g = -(tt * wX + w)
            g[:, :, self.leaf] = 0.0
        else:
            assert self.direction is not None  # set together with the projection
            A = -wX @ self.direction
            g = -(tt * wX + w) @ self.projection
        As = A[:, :, 0, None] * s[:, None, 0, :]  # A s term by term: r = 1 is a product, as before
        for a in range(1, self.codistribution.r):
            As = As + A[:, :, a, None] * s[:, None, a, :]
        return np.concatenate([dz[:, :, None], As + g], axis=2)

    def start_with_sensitivity(self, x: np.ndarray) -> np.ndarray:
        """u(1) = (z(1), s(1)) with s(1) = ∂z(1)/∂x: the rows e_L, or Vᵀ; shape (B, r, 1 + n)."""
        B, n = x.shape
        u = np.zeros((B, self.codistribution.r, 1 + n))
        u[:, :, 0] = self.start(x)
        if self.direction is None:
            u[:, np.arange(self.codistribution.r), 1 + np.array(self.leaf)] = 1.0
        else:
            u[:, :, 1:] = self.direction.T
        return u


def rk4_backward(rhs: Callable[[float, np.ndarray], np.ndarray], y: np.ndarray, steps: int) -> np.ndarray:
    """Classical RK4 for dy/dt = rhs(t, y) from y(1) = y to t = 0 in ``steps`` equal steps; y(0)."""
    dt = -1.0 / steps
    t = 1.0
    for _ in range(steps):
        check_deadline("the integration of the characteristic equation")  # one run can outlast a budget
        k1 = rhs(t, y)
        k2 = rhs(t + dt / 2, y + dt / 2 * k1)
        k3 = rhs(t + dt / 2, y + dt / 2 * k2)
        k4 = rhs(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
    return y
