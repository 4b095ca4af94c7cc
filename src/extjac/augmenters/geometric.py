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

Two integrators. A solver step needs Dh at one configuration, i.e. the ODE at 2n + 1
points or with its sensitivity: a small batch, where numpy's per-call overhead and
not arithmetic sets the cost. ``"collocation"`` therefore puts all time nodes in
one batch: z is represented on M Chebyshev–Lobatto nodes of [0, 1] and the
integral equation z(t_i) = z(1) − Σ_j S_ij f(t_j, z_j) (S the spectral integration
matrix) is solved by Picard iteration, one batched ω evaluation per sweep; the
error decays exponentially in M and the sweeps converge like (L)^k / k! (L the
Lipschitz constant of f in z on [0, 1]). Points that do not converge in
``max_sweeps`` are integrated by RK4 instead. ``"rk4"`` is the classical fixed-step
RK4 over ``steps`` steps, cheaper for large batches (e.g. the error E(h) over D).
``"auto"`` (default) picks collocation for batches of at most
``AUTO_COLLOCATION_MAX`` points when ω is a vectorised closed form (Eq. 26), and
RK4 otherwise (ω through Pinocchio costs per point, so fewer points win).

Dh two ways: central finite differences of h, or forward sensitivity: the
variational equation of the characteristic ODE, integrated with the same RK4,

.. math::  \frac{ds}{dt} = -(\partial_k\omega\cdot\tilde X)\,s + g,\quad
           g_i = -\big(t\,\partial_i\omega\cdot\tilde X + \omega_i\big)\ (i \ne k),\ g_k = 0,
           \quad s(1) = e_k,\quad Dh = s(0),

which needs ∂ω/∂x (analytic for Eq. 26, finite differences of ω otherwise).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike

from .. import backend
from .._deadline import check_deadline, current_deadline
from .._validation import as_point, as_points, describe, integer, positive
from ..codistribution import Codistribution, TaskCodistribution, singular_forms_error
from ..errors import AugmenterError, CodistributionError, InvalidValueError
from ..quadrature.region import check_coordinate_bound
from ..task_maps import FrameTaskMap, TaskMap
from .base import Augmenter, DesignInfo

__all__ = ["DH_CHOICES", "DH_METHODS", "INTEGRATORS", "GeometricAugmenter"]

#: How the differential of a geometric augmenter can be computed.
DH_METHODS = ("fd", "sensitivity")
#: What a design may ask for: a method, or "auto" (the sensitivity in the core, else differences).
DH_CHOICES = ("auto", *DH_METHODS)
#: How the characteristic equation can be integrated.
INTEGRATORS = ("auto", "collocation", "rk4")
#: "auto" uses collocation up to this batch size: above it RK4 does less arithmetic
#: (4·steps evaluations of N points against M·sweeps of N points) and wins.
AUTO_COLLOCATION_MAX = 64
#: Largest number of RK4 steps (16 already reach ~2e-10; each step evaluates ω 4 times).
MAX_RK4_STEPS = 100_000
#: Largest number of Chebyshev collocation nodes (their integration matrix is nodes²).
MAX_NODES = 1000
#: Largest number of Picard sweeps of the collocation.
MAX_SWEEPS = 10_000


def chebyshev_integration(M: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev–Lobatto nodes t (ascending, t_0 = 0, t_{M−1} = 1) and the matrix S
    with ∫_{t_i}^1 p(τ) dτ = Σ_j S_ij p(t_j) for every polynomial p of degree < M."""
    from numpy.polynomial import chebyshev as C

    u = -np.cos(np.pi * np.arange(M) / (M - 1))  # nodes in [−1, 1], ascending
    coef = np.linalg.inv(C.chebvander(u, M - 1))  # column j: Chebyshev coefficients of ℓ_j
    anti = C.chebint(coef, axis=0)  # antiderivatives in u
    at_nodes = C.chebvander(u, M) @ anti
    at_one = C.chebvander(np.array([1.0]), M) @ anti
    return (u + 1.0) / 2.0, 0.5 * (at_one - at_nodes)  # dt = du / 2


class GeometricAugmenter(Augmenter):
    """h(y, z) = z(0) from the characteristic equation, for a task with r = 1.

    Args:
        codistribution: ω, or a task map (then ω comes from its Jacobian, normalised
            on ``leaf``). Must have r = 1.
        zero_leaf: The point c, shape (n,), within ±:data:`~extjac.quadrature.region.MAX_COORDINATE`
            (its leaf entry is ignored).
        leaf: 0-based leaf coordinate k (default: the codistribution's).
        steps: RK4 steps from t = 1 to t = 0.
        dh: ``"fd"`` (central differences, the 2n points in one batch),
            ``"sensitivity"`` (forward sensitivity) or ``"auto"`` (the default): the
            sensitivity where the compiled core integrates the design (one integration
            with the analytic ∂ω, several times cheaper than 2n), differences in
            Python (numpy batches favour one wide evaluation of ω over the extra work
            for ∂ω). They agree to ~1e-10 on POLYCRANK.
        fd_step: Step of the central differences (rad).
        info: What the map was designed for (taken from a task map when given one).
        integrator: ``"auto"``, ``"collocation"`` or ``"rk4"`` (module docstring).
        nodes: Chebyshev nodes M of the collocation (16: h to ~1e-12, Dh to ~4e-11
            on the middle of POLYCRANK's D, against 2e-10 for 16 RK4 steps).
        max_sweeps: Picard sweeps before a point falls back to RK4.

    Raises:
        AugmenterError: r ≠ 1, a zero-leaf of the wrong length, unknown ``dh``.
        CodistributionError: ω cannot be normalised on the leaf coordinate (e.g. its
            component there vanishes), raised where it happens.
    """

    def __init__(
        self,
        codistribution: Codistribution | TaskMap,
        zero_leaf: ArrayLike,
        leaf: int | None = None,
        steps: int = 16,
        dh: str = "auto",
        fd_step: float = 1e-5,
        info: DesignInfo | None = None,
        integrator: str = "auto",
        nodes: int = 16,
        max_sweeps: int = 60,
    ) -> None:
        """See the class docstring."""
        task_info = None
        if isinstance(codistribution, TaskMap):
            task = codistribution
            if task.redundancy != 1:
                raise AugmenterError(
                    f"the geometric design needs redundancy r = 1; this task has r = {task.redundancy}"
                )
            task_info = DesignInfo.of_task(task)
            codistribution = TaskCodistribution(task, leaf=None if leaf is None else (leaf,))
        if codistribution.r != 1:
            raise AugmenterError(f"the geometric design needs redundancy r = 1; this task has r = {codistribution.r}")
        if leaf is not None and (leaf,) != tuple(codistribution.leaf):
            raise AugmenterError(
                f"leaf coordinate {leaf} (0-based) differs from the codistribution's {codistribution.leaf[0]}"
            )
        n = codistribution.n
        c = check_coordinate_bound(as_point(zero_leaf, n, "zero_leaf"), "zero_leaf")[None]
        steps = integer(steps, "steps", minimum=1, maximum=MAX_RK4_STEPS)
        if dh not in DH_CHOICES:
            raise AugmenterError(f"unknown Dh method {describe(dh)}; expected one of {', '.join(DH_CHOICES)}")
        fd_step = positive(fd_step, "fd_step")
        if integrator not in INTEGRATORS:
            raise AugmenterError(f"unknown integrator {describe(integrator)}; expected one of {', '.join(INTEGRATORS)}")
        nodes = integer(nodes, "nodes", minimum=3, maximum=MAX_NODES)
        max_sweeps = integer(max_sweeps, "max_sweeps", minimum=1, maximum=MAX_SWEEPS)
        if info is not None and not isinstance(info, DesignInfo):
            raise InvalidValueError(f"info must be a DesignInfo or None, got {type(info).__name__}")
        self.integrator, self.nodes, self.max_sweeps = integrator, nodes, max_sweeps
        self._t_nodes, self._S = chebyshev_integration(self.nodes)
        self.codistribution = codistribution
        self.k = int(codistribution.leaf[0])
        c = c[0].copy()
        c[self.k] = 0.0
        c.setflags(write=False)  # the core's copy is made from it (a new array is a new design)
        self.zero_leaf = c
        self.steps = int(steps)
        self.dh = dh
        self.fd_step = float(fd_step)
        base = info or task_info or DesignInfo()
        self.info = DesignInfo(base.robot, base.frame, base.chart, n, 1)
        self._transverse = np.arange(n) != self.k
        self._core: tuple[tuple[Any, ...], Any] | None = None  # (what it was built for, the core's or None)

    @property
    def name(self) -> str:
        """``"geometric"``."""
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
        """X̃(y) = (y − c, 0): the homotopy's field with its leaf entry 0."""
        X = x - self.zero_leaf
        X[:, self.k] = 0.0
        return X

    def _characteristic(self, t: float, x: np.ndarray, Xt: np.ndarray, z: np.ndarray) -> np.ndarray:
        """dz/dt = −ω(Φ_t(y, z))·X̃(y), shape (B,)."""
        w = self.codistribution.value(self._point(t, x, z))[:, 0]  # (B, n)
        return -np.sum(w * Xt, axis=1)

    def _characteristic_and_sensitivity(self, t: float, x: np.ndarray, Xt: np.ndarray, u: np.ndarray) -> np.ndarray:
        """d(z, s)/dt for the state u = (z, s) of shape (B, 1 + n), s = ∂z/∂x.

        ds/dt = a s + g with a = −∂_k ω·X̃ and g_i = −(t ∂_i ω·X̃ + ω_i) off the leaf
        coordinate (module docstring).
        """
        z, s = u[:, 0], u[:, 1:]
        p = self._point(t, x, z)
        w = self.codistribution.value(p)[:, 0]  # (B, n)
        dz = -np.sum(w * Xt, axis=1)
        Dw = self.codistribution.jacobian(p)[:, 0]  # (B, n_j, n_l)
        wX = np.einsum("bj,bjl->bl", Xt, Dw)  # Σ_j X̃_j ∂ω_j/∂x_l
        a = -wX[:, self.k]
        g = -(t * wX + w)
        g[:, ~self._transverse] = 0.0
        return np.concatenate([dz[:, None], a[:, None] * s + g], axis=1)

    def _rk4(self, x: np.ndarray, with_sensitivity: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Integrate from t = 1 (z = x_k) to t = 0: (h, Dh) with Dh = s(0), s(1) = e_k,
        if ``with_sensitivity``, else (h, None). The core integrates where it serves the design
        (:meth:`core_augmenter`), with the same arithmetic."""
        core = self.core_augmenter()
        if core is not None:
            h, Dh = core.integrate(x, with_sensitivity, current_deadline())
            return h, Dh
        Xt = self._tilde_x(x)
        if not with_sensitivity:
            z = _rk4_backward(lambda t, z: self._characteristic(t, x, Xt, z), x[:, self.k].copy(), self.steps)
            return z, None
        B, n = x.shape
        u = np.zeros((B, 1 + n))
        u[:, 0] = x[:, self.k]
        u[:, 1 + self.k] = 1.0
        u = _rk4_backward(lambda t, u: self._characteristic_and_sensitivity(t, x, Xt, u), u, self.steps)
        return u[:, 0], u[:, 1:]

    # ------------------------------------------------------------ the contract
    def value(self, x: ArrayLike) -> np.ndarray:
        """h(x) = z(0) on the characteristic through x, shape (1,) or (N, 1)."""
        pts, single = as_points(x, self.n, "x")
        h = self._integrate(pts, with_sensitivity=False)[0][:, None]
        return h[0] if single else h

    def differential(self, x: ArrayLike) -> np.ndarray:
        """Dh(x) by ``dh`` (finite differences or sensitivity), shape (1, n) or (N, 1, n)."""
        pts, single = as_points(x, self.n, "x")
        if self.dh_method == "sensitivity":
            D = self._integrate(pts, with_sensitivity=True)[1][:, None, :]
        else:
            D = self._finite_difference(pts)
        return D[0] if single else D

    def differential_one(self, x: np.ndarray) -> np.ndarray:
        """Dh(x) at one validated configuration, shape (1, n): the core's when it serves the design."""
        core = self.core_augmenter()
        if core is not None:
            return core.differential(x, current_deadline())
        return self.differential(x)

    @property
    def dh_method(self) -> str:
        """How Dh is computed now: ``dh``, with "auto" resolved (sensitivity where the
        core integrates this design, else differences)."""
        if self.dh != "auto":
            return self.dh
        return "sensitivity" if self.core_augmenter() is not None else "fd"

    def core_augmenter(self) -> Any | None:
        """This design in the compiled core (``extjac._core.Geometric``), built once, or None.

        The core serves RK4 (``"rk4"``, or ``"auto"``, which picks RK4 for ω through
        Pinocchio) on ω from a :class:`~extjac.codistribution.TaskCodistribution` of a
        :class:`~extjac.task_maps.FrameTaskMap` the core holds; None with the Python
        backend, for closed-form ω and for collocation.
        """
        module = backend.core()
        if module is None:
            return None
        # built for the design as it is now: a caller may have changed a parameter
        key = (self.codistribution, self.k, self.zero_leaf, self.steps, self.dh, self.fd_step, self.integrator,
               self.codistribution.singular_tol)
        if self._core is None or not _same(self._core[0], key):
            self._core = (key, self._core_geometric(module) or None)
        return self._core[1]

    def _core_geometric(self, module: Any) -> Any:
        """The core's Geometric for this design, or False where the core does not serve it."""
        cod = self.codistribution
        if self.integrator not in ("auto", "rk4") or type(cod) is not TaskCodistribution:
            return False
        task = cod.task_map
        if type(task) is not FrameTaskMap:  # a subclass may change the Jacobian ω comes from
            return False
        core_task = task.core_task()
        if core_task is None:
            return False
        return module.Geometric(core_task, self.k, np.array(self.zero_leaf), self.steps, self.dh != "fd",
                                self.fd_step, float(cod.singular_tol))

    def _finite_difference(self, pts: np.ndarray) -> np.ndarray:
        """Central differences of h, all 2 n N perturbed points in one batch, shape (N, 1, n)."""
        N, n = pts.shape
        E = np.eye(n) * self.fd_step
        batch = np.concatenate([(pts[:, None, :] + E).reshape(-1, n), (pts[:, None, :] - E).reshape(-1, n)])
        h = self._integrate(batch, with_sensitivity=False)[0]
        hp, hm = h[: N * n].reshape(N, n), h[N * n :].reshape(N, n)
        return ((hp - hm) / (2 * self.fd_step))[:, None, :]

    def _replace(self, **changes: Any) -> GeometricAugmenter:
        """The same design with some constructor arguments changed."""
        args: dict[str, Any] = dict(
            codistribution=self.codistribution, zero_leaf=self.zero_leaf, leaf=self.k, steps=self.steps,
            dh=self.dh, fd_step=self.fd_step, info=self.info, integrator=self.integrator,
            nodes=self.nodes, max_sweeps=self.max_sweeps,
        )
        args.update(changes)
        return GeometricAugmenter(**args)

    def with_dh(self, dh: str) -> GeometricAugmenter:
        """The same design with another way of computing Dh."""
        return self._replace(dh=dh)

    def with_steps(self, steps: int) -> GeometricAugmenter:
        """The same design with another number of RK4 steps (and RK4 as its integrator)."""
        return self._replace(steps=steps, integrator="rk4")

    def with_integrator(self, integrator: str, nodes: int | None = None) -> GeometricAugmenter:
        """The same design with another integrator (and number of collocation nodes)."""
        return self._replace(integrator=integrator, nodes=self.nodes if nodes is None else nodes)

    # ------------------------------------------------------------- collocation
    @overload
    def _integrate(self, x: np.ndarray, with_sensitivity: Literal[False]) -> tuple[np.ndarray, None]: ...
    @overload
    def _integrate(self, x: np.ndarray, with_sensitivity: Literal[True]) -> tuple[np.ndarray, np.ndarray]: ...

    def _integrate(self, x: np.ndarray, with_sensitivity: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """(h (B,), Dh (B, n) or None) for a batch, by the integrator the design asks for."""
        use = self.integrator
        if use == "auto":
            # collocation evaluates ω at ~M·sweeps·N points against RK4's 4·steps·N:
            # it wins only where the per-call overhead, not the per-point cost, sets the
            # price — a vectorised closed form on a small batch, not Pinocchio's loop
            use = "collocation" if self.codistribution.vectorised and x.shape[0] <= AUTO_COLLOCATION_MAX else "rk4"
        if use == "rk4":
            return self._rk4(x, with_sensitivity)
        return self._collocation(x, with_sensitivity)

    def _collocation(self, x: np.ndarray, with_sensitivity: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """(h, Dh or None) by Chebyshev collocation in t (module docstring); points whose
        Picard sweeps do not converge are integrated by RK4 instead."""
        Xt = self._tilde_x(x)  # (B, n)
        z1 = x[:, self.k].copy()
        t = self._t_nodes
        # Φ_t(y, ·) at every node: the transverse part does not depend on z
        P = t[:, None, None] * x[None] + (1.0 - t)[:, None, None] * self.zero_leaf[None, None]
        with np.errstate(all="ignore"):
            # only the leaf coordinate changes from sweep to sweep: a closed form
            # precomputes the rest (Eq. 26: four of its six sines)
            sweep = self.codistribution.leaf_sweep(P.reshape(-1, x.shape[1]), self.k)
        Z, converged = self._picard(sweep, P.shape, Xt, z1)
        h = Z[0].copy()
        P[:, :, self.k] = Z
        w = self._checked_forms(sweep, P, Z, converged)
        Dh = self._collocation_sensitivity(P, Xt, w) if with_sensitivity else None
        if not np.all(converged):  # e.g. near the faces of D, where characteristics blow up
            bad = ~converged
            hb, Db = self._rk4(x[bad], with_sensitivity)
            h[bad] = hb
            if Dh is not None:
                Dh[bad] = Db
        return h, Dh

    def _picard(
        self,
        sweep: Callable[[np.ndarray], np.ndarray],
        shape: tuple[int, ...],
        Xt: np.ndarray,
        z1: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Picard sweeps of z(t_i) = z(1) − Σ_j S_ij f(t_j, z_j) on the nodes.

        Args:
            sweep: ω at the nodes with a new leaf coordinate (:meth:`Codistribution.leaf_sweep`).
            shape: (M, B, n), the nodes of every point.
            Xt: X̃(y), shape (B, n).
            z1: z(1) = x_k, shape (B,).

        Returns:
            (Z, shape (M, B), node 0 is t = 0; converged, shape (B,) bool).
        """
        S = self._S
        Z = np.repeat(z1[None], self.nodes, axis=0)  # (M, B)
        tol = 1e-12 * (1.0 + np.abs(z1))  # the nodes' own accuracy
        limit = float(tol.min())
        previous = 0.0  # no ratio before the second sweep
        with np.errstate(all="ignore"):
            for _ in range(self.max_sweeps):
                # unchecked ω inside the sweeps: a non-finite sweep ends the loop and
                # those points go to RK4, which raises at a singularity; the converged
                # nodes are checked afterwards
                F = -np.einsum("mbn,bn->mb", sweep(Z.reshape(-1)).reshape(shape), Xt)
                Z_new = z1[None] - S @ F
                diff = np.abs(Z_new - Z)
                Z = Z_new
                worst = diff.max()
                # the sweeps contract faster and faster (like L^k / k!): the error left
                # after this sweep is about worst * (worst / previous), which saves the
                # last sweep when it is already below the nodes' accuracy
                rate = min(1.0, worst / previous) if previous > 0 else 1.0
                if worst * rate <= limit or not worst < np.inf:  # one reduction a sweep
                    break
                previous = worst
        rate = min(1.0, worst / previous) if previous > 0 and worst < np.inf else 1.0
        converged = diff.max(axis=0) * rate <= tol  # NaN compares False
        return Z, converged

    def _checked_forms(
        self, sweep: Callable[[np.ndarray], np.ndarray], P: np.ndarray, Z: np.ndarray, converged: np.ndarray
    ) -> np.ndarray:
        """ω at the nodes P (M, B, n) with leaf coordinate Z, shape (M, B, n); the
        converged points' nodes pass the singularity check."""
        n = P.shape[2]
        with np.errstate(all="ignore"):  # non-converged points are replaced by RK4's
            w = sweep(Z.reshape(-1)).reshape(P.shape)
        if np.any(converged):
            self.codistribution.check(P[:, converged].reshape(-1, n), w[:, converged].reshape(-1, 1, n))
        return w

    def _collocation_sensitivity(self, P: np.ndarray, Xt: np.ndarray, w: np.ndarray) -> np.ndarray:
        """Dh = s(0) from the collocated variational equation, shape (B, n).

        s_i = e_k − Σ_j S_ij (a_j s_j + g_j) is linear in s: one M × M solve per point.

        Args:
            P: The converged nodes Φ_t(y, z(t)), shape (M, B, n).
            Xt: X̃(y), shape (B, n).
            w: ω at the nodes, shape (M, B, n).
        """
        t, S, k = self._t_nodes, self._S, self.k
        M, B, n = P.shape
        with np.errstate(all="ignore"):
            Dw = self.codistribution.jacobian_unchecked(P.reshape(-1, n))[:, 0].reshape(M, B, n, n)
        wX = np.einsum("bj,mbjl->mbl", Xt, Dw)
        a = -wX[:, :, k]  # (M, B)
        g = -(t[:, None, None] * wX + w)
        g[:, :, k] = 0.0
        A = np.eye(M)[None] + S[None] * np.moveaxis(a, 0, 1)[:, None, :]  # (B, M, M)
        rhs = -np.einsum("ij,bjl->bil", S, np.moveaxis(g, 0, 1))
        rhs[:, :, k] += 1.0
        return np.linalg.solve(A, rhs)[:, 0, :]  # node 0 is t = 0


def _same(a: tuple[Any, ...], b: tuple[Any, ...]) -> bool:
    """Whether two design keys are the same: objects by identity, numbers by value."""
    return all(x is y or (not isinstance(x, np.ndarray) and x == y) for x, y in zip(a, b, strict=True))


def _core_singular_error(point: np.ndarray, omega: np.ndarray, leaf: int, singular_tol: float) -> CodistributionError:
    """The error :meth:`Codistribution.check` raises, at the stage point where the core
    found ω singular (``point``, ω there: shape (n,)); called by the core."""
    w = np.asarray(omega, dtype=float)[None, None]
    det = float(Codistribution.leaf_determinant_of(w)[0])
    return singular_forms_error((leaf,), np.asarray(point, dtype=float), det, singular_tol)


def _rk4_backward(rhs: Callable[[float, np.ndarray], np.ndarray], y: np.ndarray, steps: int) -> np.ndarray:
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
