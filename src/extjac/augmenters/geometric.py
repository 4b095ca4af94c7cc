r"""The differential-geometric design (paper, Sections 3 and 5.1), for any task with r ≥ 1.

Foliation: the leaves are the lines along one leaf coordinate z = x_k (r = 1), or
the r-planes along the leaf coordinates z = x_L ∈ R^r (r > 1); the other
coordinates y are constant on a leaf. The zero-leaf passes through a point c of
the transverse coordinates. Homotopy (it preserves the foliation, Φ_1 = id, Φ_0
maps onto the zero-leaf, Φ_s ∘ Φ_t = Φ_st):

.. math::  \Phi_t(y, z) = (t\,y + (1 - t)\,c,\; z),\qquad X(x) = (y - c,\; 0).

Requiring dh to coincide with ω (normalised so that ω_k = 1) on the leaves and along
X gives the PDE (17), solved by characteristics: with F = ω·X and
F(Φ_t(y, z))/t = ω(Φ_t(y, z))·X̃(y), X̃(y) = (y − c, 0),

.. math::  \frac{dz}{dt} = -\,\omega(\Phi_t(y, z))\cdot \tilde X(y),\qquad z(1) = z,
           \qquad h(y, z) = z(0).

(Eq. 18; for POLYCRANK, Eq. 27.) The leaves may also run along general directions,
the orthonormal columns of V (n × r): with P = I − V Vᵀ, ζ = Vᵀ x and ω normalised so that
ω V = I_r, Φ_t(x) = c + t P (x − c) + V ζ and X̃ = P (x − c) (c with P c = c, the
zero-leaf's point); the coordinate leaves are V = e_L. The centre of the homotopy is c
itself: Φ_0 must map onto the zero-leaf, and moving c along the leaf changes h by a
constant only, so (V, c) is the whole family. For r > 1 there is one such equation per form,
coupled through z: with ω normalised so that ω[:, L] = I_r,

.. math::  \frac{dz_i}{dt} = -\,\omega_i(\Phi_t(y, z))\cdot \tilde X(y)\quad (i = 1..r),
           \qquad z(1) = x_L,\qquad h(y, z) = z(0) \in R^r.

The right-hand side is smooth on [0, 1], so a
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
RK4 otherwise (ω through Pinocchio costs per point, so fewer points win). The
collocation serves r = 1 only: for r > 1 ``"auto"`` picks RK4 and
``"collocation"`` is refused.

Dh two ways: central finite differences of h, or forward sensitivity: the
variational equation of the characteristic ODE, integrated with the same RK4,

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

which is the r = 1 equation above with a = A. The compiled core integrates r = 1
only; for r > 1 the Python reference integrates (ω itself may still come from the core).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Literal, NamedTuple, overload

import numpy as np
from numpy.typing import ArrayLike

from .. import backend
from .._deadline import check_deadline, current_deadline
from .._validation import as_point, as_points, describe, integer, positive
from ..codistribution import Codistribution, DirectedCodistribution, TaskCodistribution, singular_forms_error
from ..errors import AugmenterError, CodistributionError, InvalidValueError
from ..quadrature.region import check_coordinate_bound
from ..task_maps import FrameTaskMap, TaskMap
from .adaptive import integrate_backward
from .base import Augmenter, DesignInfo

__all__ = ["DH_CHOICES", "DH_METHODS", "INTEGRATORS", "Characteristics", "GeometricAugmenter", "leaf_directions"]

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
    """h(y, z) = z(0) ∈ R^r from the characteristic equations, for a task with r ≥ 1.

    Args:
        codistribution: ω, or a task map (then ω comes from its Jacobian, normalised
            on ``leaf``).
        zero_leaf: The point c, shape (n,), within ±:data:`~extjac.quadrature.region.MAX_COORDINATE`
            (its leaf entries are ignored).
        leaf: 0-based leaf coordinate k (r = 1), or the r leaf coordinates L in the
            order of ω's rows (default: the codistribution's).
        steps: RK4 steps from t = 1 to t = 0.
        dh: ``"fd"`` (central differences, the 2n points in one batch),
            ``"sensitivity"`` (forward sensitivity) or ``"auto"`` (the default): the
            sensitivity where the compiled core integrates the design (one integration
            with the analytic ∂ω, several times cheaper than 2n), differences in
            Python (numpy batches favour one wide evaluation of ω over the extra work
            for ∂ω). They agree to ~1e-10 on POLYCRANK.
        fd_step: Step of the central differences (rad).
        info: What the map was designed for (taken from a task map when given one).
        integrator: ``"auto"``, ``"collocation"`` (r = 1 only) or ``"rk4"`` (module docstring).
        nodes: Chebyshev nodes M of the collocation (16: h to ~1e-12, Dh to ~4e-11
            on the middle of POLYCRANK's D, against 2e-10 for 16 RK4 steps).
        max_sweeps: Picard sweeps before a point falls back to RK4.
        direction: Leaves along directions instead of coordinates: one vector (n,)
            for r = 1 or r columns (n, r), orthonormalised (V); ω is then normalised
            so that ω V = I_r (:class:`~extjac.codistribution.DirectedCodistribution`)
            and ``leaf`` only names the base normalisation. Integrated by RK4 in
            Python. None (default): leaves along the leaf coordinates.

    Raises:
        AugmenterError: Leaf coordinates other than the codistribution's, a zero-leaf of
            the wrong length, unknown ``dh`` or integrator, collocation for r > 1.
        CodistributionError: ω cannot be normalised on the leaf coordinate (e.g. its
            component there vanishes), raised where it happens.
    """

    def __init__(
        self,
        codistribution: Codistribution | TaskMap,
        zero_leaf: ArrayLike,
        leaf: int | Sequence[int] | None = None,
        steps: int = 16,
        dh: str = "auto",
        fd_step: float = 1e-5,
        info: DesignInfo | None = None,
        integrator: str = "auto",
        nodes: int = 16,
        max_sweeps: int = 60,
        direction: ArrayLike | None = None,
    ) -> None:
        """See the class docstring."""
        task_info = None
        wanted = _leaf_tuple(leaf)
        if isinstance(codistribution, TaskMap) and direction is not None and wanted is None:
            # ω along V goes through the base's normalisation: base it where V is largest
            V0 = leaf_directions(direction, codistribution.n, codistribution.redundancy)
            wanted = _largest_components(V0)
        if isinstance(codistribution, TaskMap):
            task_info = DesignInfo.of_task(codistribution)
            codistribution = TaskCodistribution(codistribution, leaf=wanted)
        if isinstance(codistribution, DirectedCodistribution) and direction is None:
            direction = codistribution.directions
        if isinstance(codistribution, DirectedCodistribution):
            codistribution = codistribution.base
        _check_leaf_matches(wanted, tuple(codistribution.leaf))
        n, r = codistribution.n, codistribution.r
        V = None if direction is None else leaf_directions(direction, n, r)
        if V is not None:
            codistribution = DirectedCodistribution(codistribution, V)
        c = check_coordinate_bound(as_point(zero_leaf, n, "zero_leaf"), "zero_leaf")[None]
        steps = integer(steps, "steps", minimum=1, maximum=MAX_RK4_STEPS)
        if dh not in DH_CHOICES:
            raise AugmenterError(f"unknown Dh method {describe(dh)}; expected one of {', '.join(DH_CHOICES)}")
        fd_step = positive(fd_step, "fd_step")
        if integrator not in INTEGRATORS:
            raise AugmenterError(f"unknown integrator {describe(integrator)}; expected one of {', '.join(INTEGRATORS)}")
        if integrator == "collocation" and (r != 1 or V is not None):
            raise AugmenterError(f"the collocation integrates r = 1 along a coordinate only; this design has r = {r}"
                                 f"{' along a direction' if V is not None else ''}: use rk4")
        nodes = integer(nodes, "nodes", minimum=3, maximum=MAX_NODES)
        max_sweeps = integer(max_sweeps, "max_sweeps", minimum=1, maximum=MAX_SWEEPS)
        if info is not None and not isinstance(info, DesignInfo):
            raise InvalidValueError(f"info must be a DesignInfo or None, got {type(info).__name__}")
        self.integrator, self.nodes, self.max_sweeps = integrator, nodes, max_sweeps
        self._t_nodes, self._S = chebyshev_integration(self.nodes)
        self.codistribution = codistribution
        self.leaf = tuple(int(j) for j in codistribution.leaf)
        self._L = list(self.leaf)  # for fancy indexing
        if V is not None:
            V.setflags(write=False)
        self.direction = V
        self._P = None if V is None else np.eye(n) - V @ V.T  # projection onto the transverse coordinates
        c = c[0].copy()
        if V is None:
            c[self._L] = 0.0
        else:
            c = self._P @ c
        c.setflags(write=False)  # the core's copy is made from it (a new array is a new design)
        self.zero_leaf = c
        self.steps = int(steps)
        self.dh = dh
        self.fd_step = float(fd_step)
        base = info or task_info or DesignInfo()
        self.info = DesignInfo(base.robot, base.frame, base.chart, n, r)
        self._core: tuple[tuple[Any, ...], Any] | None = None  # (what it was built for, the core's or None)

    @property
    def name(self) -> str:
        """``"geometric"``."""
        return "geometric"

    @property
    def k(self) -> int:
        """The leaf coordinate (0-based) of an r = 1 design.

        Raises:
            AugmenterError: The design has r > 1 (see :attr:`leaf`).
        """
        if self.direction is not None:
            raise AugmenterError("this design's leaves run along a direction, not a coordinate: use direction")
        if len(self.leaf) != 1:
            raise AugmenterError(f"this design has r = {len(self.leaf)} leaf coordinates {list(self.leaf)}: use leaf")
        return self.leaf[0]

    def __repr__(self) -> str:
        leaf = ", ".join(f"x{j + 1}" for j in self.leaf)
        if self.direction is not None:
            leaf = f"direction {np.round(self.direction.T, 6).tolist()}"
        return (
            f"GeometricAugmenter(leaf={leaf}, zero_leaf={np.round(self.zero_leaf, 6).tolist()}, "
            f"steps={self.steps}, dh={self.dh!r})"
        )

    # ------------------------------------------------------------------ the ODE
    def _point(self, t: float | np.ndarray, x: np.ndarray, Xt: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Φ_t(y, z): transverse t·y + (1 − t)·c, leaf coordinates z (B, r); along
        directions V, c + t X̃ + V z. ``t`` is a number or per point, shape (B, 1)."""
        if self.direction is not None:
            return self.zero_leaf + t * Xt + z @ self.direction.T
        p = t * x + (1.0 - t) * self.zero_leaf
        p[:, self._L] = z
        return p

    def _tilde_x(self, x: np.ndarray) -> np.ndarray:
        """X̃(y) = (y − c, 0): the homotopy's field with its leaf entries 0; along
        directions V, P (x − c) with P = I − V Vᵀ."""
        if self._P is not None:
            return (x - self.zero_leaf) @ self._P
        X = x - self.zero_leaf
        X[:, self._L] = 0.0
        return X

    def _start(self, x: np.ndarray) -> np.ndarray:
        """z(1): the leaf coordinates x_L, or Vᵀ x along directions, shape (B, r)."""
        return x[:, self._L].copy() if self.direction is None else x @ self.direction

    def _characteristic(self, t: float | np.ndarray, x: np.ndarray, Xt: np.ndarray, z: np.ndarray) -> np.ndarray:
        """dz_i/dt = −ω_i(Φ_t(y, z))·X̃(y), shape (B, r)."""
        w = self.codistribution.value(self._point(t, x, Xt, z))  # (B, r, n)
        return -np.sum(w * Xt[:, None, :], axis=2)

    def _characteristic_and_sensitivity(
        self, t: float | np.ndarray, x: np.ndarray, Xt: np.ndarray, u: np.ndarray, checked: bool = True
    ) -> np.ndarray:
        """d(z, s)/dt for the state u = (z, s) of shape (B, r, 1 + n), s = ∂z/∂x (B, r, n).

        ds/dt = A s + g with A_ia = −(ωX̃)_{i L_a} and g_il = −(t (ωX̃)_il + ω_il) off the
        leaf coordinates (module docstring); along directions V, A = −(ωX̃) V and
        g = −(t (ωX̃) + ω) P. Unchecked (``checked`` False), rows where ω is singular are NaN.
        """
        z, s = u[:, :, 0], u[:, :, 1:]
        p = self._point(t, x, Xt, z)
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
        wX = np.stack([np.einsum("bj,bjl->bl", Xt, Dw[:, i]) for i in range(self.r)], axis=1)
        tt = t if np.ndim(t) == 0 else np.reshape(t, (-1, 1, 1))
        if self._P is None:  # leaves along coordinates
            A = -wX[:, :, self._L]  # (B, r, r)
            g = -(tt * wX + w)
            g[:, :, self._L] = 0.0
        else:
            assert self.direction is not None  # set together with _P
            A = -wX @ self.direction
            g = -(tt * wX + w) @ self._P
        As = A[:, :, 0, None] * s[:, None, 0, :]  # A s term by term: r = 1 is a product, as before
        for a in range(1, self.r):
            As = As + A[:, :, a, None] * s[:, None, a, :]
        return np.concatenate([dz[:, :, None], As + g], axis=2)

    def _rk4(self, x: np.ndarray, with_sensitivity: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Integrate from t = 1 (z = x_L) to t = 0: (h (B, r), Dh (B, r, n)) with Dh = s(0),
        s(1) = the rows e_L, if ``with_sensitivity``, else (h, None). The core integrates where
        it serves the design (:meth:`core_augmenter`, r = 1), with the same arithmetic."""
        B, n = x.shape
        core = self.core_augmenter()
        if core is not None:
            h, Dh = core.integrate(x, with_sensitivity, current_deadline())
            return np.asarray(h).reshape(B, 1), None if Dh is None else np.asarray(Dh).reshape(B, 1, n)
        Xt = self._tilde_x(x)
        if not with_sensitivity:
            z = _rk4_backward(lambda t, z: self._characteristic(t, x, Xt, z), self._start(x), self.steps)
            return z, None
        u = self._start_with_sensitivity(x)
        u = _rk4_backward(lambda t, u: self._characteristic_and_sensitivity(t, x, Xt, u), u, self.steps)
        return u[:, :, 0], u[:, :, 1:]

    def _start_with_sensitivity(self, x: np.ndarray) -> np.ndarray:
        """u(1) = (z(1), s(1)) with s(1) = ∂z(1)/∂x: the rows e_L, or Vᵀ; shape (B, r, 1 + n)."""
        B, n = x.shape
        u = np.zeros((B, self.r, 1 + n))
        u[:, :, 0] = self._start(x)
        if self.direction is None:
            u[:, np.arange(self.r), 1 + np.array(self._L)] = 1.0
        else:
            u[:, :, 1:] = self.direction.T
        return u

    def integrate_adaptive(
        self, x: ArrayLike, *, rtol: float = 1e-9, atol: float = 1e-12, max_steps: int = 20_000
    ) -> Characteristics:
        """h and Dh (by the sensitivity) with each characteristic integrated adaptively.

        Near a singular face ω is large for some points only and the fixed-step RK4 of
        :meth:`value` is wrong there; here every point takes its own steps
        (:func:`~extjac.augmenters.adaptive.integrate_backward`, Dormand–Prince 5(4), the
        error of z and s controlled). A point whose characteristic meets a configuration
        where ω is singular (leaves the regular region; also when a step goes over
        such a place, which the codistribution's orientation changing sign, or ω turning
        by 90° or more, within the step gives away), or
        that needs more than ``max_steps`` steps, is reported unresolved instead of raising.

        Args:
            x: Configurations, shape (N, n) or (n,).
            rtol: Relative tolerance of each step.
            atol: Absolute tolerance of each step.
            max_steps: Step attempts per point.

        Returns:
            :class:`Characteristics` (batched, even for one point).
        """
        pts, _ = as_points(x, self.n, "x")
        Xt = self._tilde_x(pts)

        def rhs(t: np.ndarray, u: np.ndarray, rows: np.ndarray) -> np.ndarray:
            with np.errstate(all="ignore"):
                return self._characteristic_and_sensitivity(t[:, None], pts[rows], Xt[rows], u, checked=False)

        def forms(t: np.ndarray, u: np.ndarray, rows: np.ndarray) -> np.ndarray:
            # ω and the orientation along the characteristic: a step over a singular
            # configuration flips the orientation's sign (and often ω's) unseen
            p = self._point(t[:, None], pts[rows], Xt[rows], u[:, :, 0])
            w = self.codistribution.evaluate_unchecked(p)
            o = self.codistribution.orientation(p)
            if o is None:
                return w
            extra = np.zeros((w.shape[0], 1, w.shape[2]))
            extra[:, 0, 0] = o
            return np.concatenate([w, extra], axis=1)

        out = integrate_backward(rhs, self._start_with_sensitivity(pts), rtol=rtol, atol=atol, max_steps=max_steps,
                                 monitor=forms)
        y = np.where(out.resolved[:, None, None], out.y, np.nan)  # an unresolved row has no value
        return Characteristics(y[:, :, 0], y[:, :, 1:], out.resolved, out.steps)

    # ------------------------------------------------------------ the contract
    def value(self, x: ArrayLike) -> np.ndarray:
        """h(x) = z(0) on the characteristic through x, shape (r,) or (N, r)."""
        pts, single = as_points(x, self.n, "x")
        h = self._integrate(pts, with_sensitivity=False)[0]
        return h[0] if single else h

    def differential(self, x: ArrayLike) -> np.ndarray:
        """Dh(x) by ``dh`` (finite differences or sensitivity), shape (r, n) or (N, r, n)."""
        pts, single = as_points(x, self.n, "x")
        if self.dh_method == "sensitivity":
            D = self._integrate(pts, with_sensitivity=True)[1]
        else:
            D = self._finite_difference(pts)
        return D[0] if single else D

    def differential_one(self, x: np.ndarray) -> np.ndarray:
        """Dh(x) at one validated configuration, shape (r, n): the core's when it serves the design."""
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
        :class:`~extjac.task_maps.FrameTaskMap` the core holds, for r = 1; None with the
        Python backend, for closed-form ω, for collocation and for r > 1.
        """
        module = backend.core()
        if module is None or self.r != 1 or self.direction is not None:  # one equation, along a coordinate
            return None
        # built for the design as it is now: a caller may have changed a parameter
        key = (self.codistribution, self.leaf, self.zero_leaf, self.steps, self.dh, self.fd_step, self.integrator,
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
        """Central differences of h, all 2 n N perturbed points in one batch, shape (N, r, n)."""
        N, n = pts.shape
        E = np.eye(n) * self.fd_step
        batch = np.concatenate([(pts[:, None, :] + E).reshape(-1, n), (pts[:, None, :] - E).reshape(-1, n)])
        h = self._integrate(batch, with_sensitivity=False)[0]  # (2 N n, r)
        hp, hm = h[: N * n].reshape(N, n, self.r), h[N * n :].reshape(N, n, self.r)
        return np.swapaxes((hp - hm) / (2 * self.fd_step), 1, 2)

    def _replace(self, **changes: Any) -> GeometricAugmenter:
        """The same design with some constructor arguments changed."""
        args: dict[str, Any] = dict(
            codistribution=self.codistribution, zero_leaf=self.zero_leaf, leaf=self.leaf, steps=self.steps,
            dh=self.dh, fd_step=self.fd_step, info=self.info, integrator=self.integrator,
            nodes=self.nodes, max_sweeps=self.max_sweeps, direction=self.direction,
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
        """(h (B, r), Dh (B, r, n) or None) for a batch, by the integrator the design asks for."""
        use = self.integrator
        if use == "auto":
            # collocation evaluates ω at ~M·sweeps·N points against RK4's 4·steps·N:
            # it wins only where the per-call overhead, not the per-point cost, sets the
            # price — a vectorised closed form on a small batch, not Pinocchio's loop
            small = self.codistribution.vectorised and x.shape[0] <= AUTO_COLLOCATION_MAX
            use = "collocation" if small and self.r == 1 and self.direction is None else "rk4"
        if use == "rk4":
            return self._rk4(x, with_sensitivity)
        h, Dh = self._collocation(x, with_sensitivity)
        return h[:, None], None if Dh is None else Dh[:, None, :]

    def _collocation(self, x: np.ndarray, with_sensitivity: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """(h (B,), Dh (B, n) or None) by Chebyshev collocation in t (module docstring), r = 1;
        points whose Picard sweeps do not converge are integrated by RK4 instead."""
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
            h[bad] = hb[:, 0]
            if Dh is not None and Db is not None:
                Dh[bad] = Db[:, 0]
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


def leaf_directions(direction: ArrayLike, n: int, r: int) -> np.ndarray:
    """Leaf directions as V (n, r) with orthonormal columns spanning the given ones.

    Args:
        direction: One vector (n,) for r = 1, or r vectors as the columns of (n, r).

    Raises:
        AugmenterError: The wrong shape, not finite, or not spanning r dimensions.
    """
    D = np.asarray(direction, dtype=float) if _numeric(direction) else None
    if D is None or D.size != n * r or (D.ndim == 2 and D.shape != (n, r)) or D.ndim > 2:
        raise AugmenterError(f"the leaf direction must be {r} vector(s) of length {n} (shape ({n}, {r})), "
                             f"got {describe(direction)}")
    D = D.reshape(n, r)
    if not np.all(np.isfinite(D)):
        raise AugmenterError(f"the leaf direction must be finite, got {np.round(D.T, 6).tolist()}")
    if np.allclose(D.T @ D, np.eye(r), rtol=0.0, atol=1e-14):
        return D.copy()  # already orthonormal (e.g. read back from a file): kept as it is
    Q, R = np.linalg.qr(D)
    scale = float(np.max(np.linalg.norm(D, axis=0)))
    if scale == 0.0 or float(np.min(np.abs(np.diag(R)))) <= 1e-12 * scale:
        raise AugmenterError(f"the leaf direction(s) {np.round(D.T, 6).tolist()} do not span {r} dimension(s)")
    return Q * np.sign(np.diag(R))  # the first column points along the first vector given


def _largest_components(V: np.ndarray) -> tuple[int, ...]:
    """r distinct coordinates, one per column of V (n, r), each the largest |entry| left."""
    chosen: list[int] = []
    for a in range(V.shape[1]):
        order = np.argsort(-np.abs(V[:, a]), kind="stable")
        chosen.append(int(next(j for j in order if j not in chosen)))
    return tuple(chosen)


def _numeric(value: Any) -> bool:
    """Whether ``value`` converts to a float array (not text, not objects)."""
    if isinstance(value, (str, bytes)):
        return False
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


class Characteristics(NamedTuple):
    """The characteristics through a batch of points, integrated adaptively.

    Attributes:
        h: h(x), shape (N, r); NaN where not ``resolved``.
        Dh: Dh(x), shape (N, r, n); NaN where not ``resolved``.
        resolved: (N,) bool: the characteristic reached t = 0 in the regular region within the steps.
        steps: (N,) accepted steps of each point.
    """

    h: np.ndarray
    Dh: np.ndarray
    resolved: np.ndarray
    steps: np.ndarray


def _leaf_tuple(leaf: int | Sequence[int] | None) -> tuple[int, ...] | None:
    """The leaf coordinates asked for as a tuple (one integer: r = 1), or None; validated by
    the codistribution (:class:`~extjac.codistribution.TaskCodistribution`) or against it."""
    if leaf is None:
        return None
    if isinstance(leaf, (int, np.integer)):
        return (int(leaf),)
    return tuple(leaf)


def _check_leaf_matches(wanted: tuple[int, ...] | None, actual: tuple[int, ...]) -> None:
    """Refuse leaf coordinates other than the codistribution's (ω is normalised on those)."""
    if wanted is None or wanted == actual:
        return
    if len(wanted) == 1 and len(actual) == 1:
        raise AugmenterError(f"leaf coordinate {wanted[0]} (0-based) differs from the codistribution's {actual[0]}")
    raise AugmenterError(f"leaf coordinates {list(wanted)} (0-based) differ from the codistribution's {list(actual)}")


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
