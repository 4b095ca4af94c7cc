r"""The differential-geometric design (paper, Sections 3 and 5.1), for any r = 1 task.

Foliation: the leaves are the lines along one leaf coordinate z = x_k; the other
coordinates y are constant on a leaf. The zero-leaf passes through a point c of
the transverse coordinates. Homotopy (it preserves the foliation, Φ_1 = id, Φ_0
maps onto the zero-leaf, Φ_s ∘ Φ_t = Φ_st):

.. math::  \Phi_t(y, z) = (t\,y + (1 - t)\,c,\; z),\qquad X(x) = (y - c,\; 0).

Requiring dh to coincide with ω (normalised so that ω_k = 1) on the leaves and along
X gives the PDE (17), solved by characteristics: with F = ω·X and
F(Φ_t(y, z))/t = ω(Φ_t(y, z))·X̃(y), X̃(y) = (y − c, 0),

.. math::  \frac{dz}{dt} = -\,\omega(\Phi_t(y, z))\cdot \tilde X(y),\qquad z(1) = z,
           \qquad h(y, z) = z(0).

(Eq. 18; for POLYCRANK, Eq. 27.) The right-hand side is smooth on [0, 1], so a
fixed-step classical RK4 from t = 1 back to t = 0 is accurate (16 steps: ~2e-10 on
POLYCRANK), and all points — e.g. the 2n perturbed points of a finite difference —
are integrated together as one batch.

Dh two ways: central finite differences of h, or forward sensitivity: the
variational equation of the characteristic ODE, integrated with the same RK4,

.. math::  \frac{ds}{dt} = -(\partial_k\omega\cdot\tilde X)\,s + g,\quad
           g_i = -\big(t\,\partial_i\omega\cdot\tilde X + \omega_i\big)\ (i \ne k),\ g_k = 0,
           \quad s(1) = e_k,\quad Dh = s(0),

which needs ∂ω/∂x (analytic for Eq. 26, finite differences of ω otherwise).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_points
from ..codistribution import Codistribution, TaskCodistribution
from ..errors import AugmenterError, InvalidValueError
from .base import Augmenter, DesignInfo

__all__ = ["GeometricAugmenter", "DH_METHODS"]

#: How the differential of a geometric augmenter can be computed.
DH_METHODS = ("fd", "sensitivity")


class GeometricAugmenter(Augmenter):
    """h(y, z) = z(0) from the characteristic equation, for a task with r = 1.

    Args:
        codistribution: ω, or a task map (then ω comes from its Jacobian, normalised
            on ``leaf``). Must have r = 1.
        zero_leaf: The point c, shape (n,) (its leaf entry is ignored).
        leaf: 0-based leaf coordinate k (default: the codistribution's).
        steps: RK4 steps from t = 1 to t = 0.
        dh: ``"fd"`` (central differences, the 2n points in one batch) or
            ``"sensitivity"`` (forward sensitivity). They agree to ~1e-10 on POLYCRANK;
            "fd" is the default because it measured ~1.8x faster here (numpy batches
            favour one wide evaluation of ω over the extra work for ∂ω).
        fd_step: Step of the central differences (rad).
        info: What the map was designed for (taken from a task map when given one).

    Raises:
        AugmenterError: r ≠ 1, a zero-leaf of the wrong length, unknown ``dh``.
        CodistributionError: ω cannot be normalised on the leaf coordinate (e.g. its
            component there vanishes), raised where it happens.
    """

    def __init__(
        self,
        codistribution,
        zero_leaf: ArrayLike,
        leaf: int | None = None,
        steps: int = 16,
        dh: str = "fd",
        fd_step: float = 1e-5,
        info: DesignInfo | None = None,
    ):
        task_info = None
        if not isinstance(codistribution, Codistribution):
            task = codistribution
            r = getattr(task, "redundancy", None)
            if r != 1:
                raise AugmenterError(f"the geometric design needs redundancy r = 1; this task has r = {r}")
            task_info = DesignInfo(
                getattr(getattr(task, "robot", None), "name", ""),
                getattr(task, "frame", ""),
                getattr(getattr(task, "chart", None), "name", ""),
            )
            codistribution = TaskCodistribution(task, leaf=None if leaf is None else (leaf,))
        if codistribution.r != 1:
            raise AugmenterError(
                f"the geometric design needs redundancy r = 1; this task has r = {codistribution.r}"
            )
        if leaf is not None and (leaf,) != tuple(codistribution.leaf):
            raise AugmenterError(
                f"leaf coordinate {leaf} (0-based) differs from the codistribution's {codistribution.leaf[0]}"
            )
        n = codistribution.n
        c, _ = as_points(zero_leaf, n, "zero_leaf")
        if int(steps) < 1:
            raise InvalidValueError(f"steps must be at least 1, got {steps}")
        if dh not in DH_METHODS:
            raise AugmenterError(f"unknown Dh method {dh!r}; expected one of {', '.join(DH_METHODS)}")
        if not (np.isfinite(fd_step) and fd_step > 0):
            raise InvalidValueError(f"fd_step must be positive, got {fd_step}")
        self.codistribution = codistribution
        self.k = int(codistribution.leaf[0])
        c = c[0].copy()
        c[self.k] = 0.0
        self.zero_leaf = c
        self.steps = int(steps)
        self.dh = dh
        self.fd_step = float(fd_step)
        base = info or task_info or DesignInfo()
        self.info = DesignInfo(base.robot, base.frame, base.chart, n, 1)
        mask = np.ones(n, dtype=bool)
        mask[self.k] = False
        self._transverse = mask

    @property
    def name(self) -> str:
        return "geometric"

    def __repr__(self) -> str:
        return (
            f"GeometricAugmenter(leaf=x{self.k + 1}, zero_leaf={np.round(self.zero_leaf, 6).tolist()}, "
            f"steps={self.steps}, dh={self.dh!r})"
        )

    # ------------------------------------------------------------------ the ODE
    def _point(self, t: float, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Φ_t(y, z): transverse t·y + (1 − t)·c, leaf coordinate z."""
        p = t * x + (1.0 - t) * self.zero_leaf
        p[:, self.k] = z
        return p

    def _tilde_x(self, x: np.ndarray) -> np.ndarray:
        X = x - self.zero_leaf
        X[:, self.k] = 0.0
        return X

    def rhs(self, t: float, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        """dz/dt = −ω(Φ_t(y, z))·X̃(y) for a batch: x (B, n), z (B,)."""
        w = self.codistribution.value(self._point(t, x, z))[:, 0]
        return -np.sum(w * self._tilde_x(x), axis=1)

    def _rk4(self, x: np.ndarray, with_sensitivity: bool):
        """Integrate from t = 1 (z = x_k) to t = 0; optionally the sensitivity s = ∂z/∂x."""
        B, n = x.shape
        Xt = self._tilde_x(x)
        z = x[:, self.k].copy()
        s = np.zeros((B, n))
        s[:, self.k] = 1.0
        dt = -1.0 / self.steps
        mask = self._transverse

        def f(t, z, s):
            p = self._point(t, x, z)
            w = self.codistribution.value(p)[:, 0]  # (B, n)
            dz = -np.sum(w * Xt, axis=1)
            if not with_sensitivity:
                return dz, None
            Dw = self.codistribution.jacobian(p)[:, 0]  # (B, n_j, n_l)
            wX = np.einsum("bj,bjl->bl", Xt, Dw)  # Σ_j X̃_j ∂ω_j/∂x_l
            a = -wX[:, self.k]
            g = -(t * wX + w)
            g[:, ~mask] = 0.0
            return dz, a[:, None] * s + g

        t = 1.0
        for _ in range(self.steps):
            k1z, k1s = f(t, z, s)
            k2z, k2s = f(t + dt / 2, z + dt / 2 * k1z, None if k1s is None else s + dt / 2 * k1s)
            k3z, k3s = f(t + dt / 2, z + dt / 2 * k2z, None if k2s is None else s + dt / 2 * k2s)
            k4z, k4s = f(t + dt, z + dt * k3z, None if k3s is None else s + dt * k3s)
            z = z + dt / 6 * (k1z + 2 * k2z + 2 * k3z + k4z)
            if with_sensitivity:
                s = s + dt / 6 * (k1s + 2 * k2s + 2 * k3s + k4s)
            t += dt
        return z, s

    # ------------------------------------------------------------ the contract
    def value(self, x: ArrayLike) -> np.ndarray:
        pts, single = as_points(x, self.n, "x")
        h = self._rk4(pts, with_sensitivity=False)[0][:, None]
        return h[0] if single else h

    def differential(self, x: ArrayLike) -> np.ndarray:
        pts, single = as_points(x, self.n, "x")
        if self.dh == "sensitivity":
            D = self._rk4(pts, with_sensitivity=True)[1][:, None, :]
        else:
            D = self._finite_difference(pts)
        return D[0] if single else D

    def _finite_difference(self, pts: np.ndarray) -> np.ndarray:
        N, n = pts.shape
        E = np.eye(n) * self.fd_step
        batch = np.concatenate([(pts[:, None, :] + E).reshape(-1, n), (pts[:, None, :] - E).reshape(-1, n)])
        h = self._rk4(batch, with_sensitivity=False)[0]  # all 2 n N points at once
        hp, hm = h[: N * n].reshape(N, n), h[N * n :].reshape(N, n)
        return ((hp - hm) / (2 * self.fd_step))[:, None, :]

    def with_dh(self, dh: str) -> GeometricAugmenter:
        """The same design with another way of computing Dh."""
        return GeometricAugmenter(self.codistribution, self.zero_leaf, self.k, self.steps, dh, self.fd_step, self.info)

    def with_steps(self, steps: int) -> GeometricAugmenter:
        """The same design with another number of RK4 steps."""
        return GeometricAugmenter(self.codistribution, self.zero_leaf, self.k, steps, self.dh, self.fd_step, self.info)
