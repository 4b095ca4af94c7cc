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

Two integrators (:class:`~extjac.augmenters.geometric_settings.GeometricSettings`):
``"collocation"`` puts all time nodes of a small batch in one ω evaluation per Picard
sweep (:mod:`~extjac.augmenters.collocation`; points that do not converge in
``max_sweeps`` are integrated by RK4 instead); ``"rk4"`` is the classical fixed-step
RK4 over ``steps`` steps, cheaper for large batches (e.g. the error E(h) over D).
``"auto"`` (default) picks collocation for batches of at most
``AUTO_COLLOCATION_MAX`` points when ω is a vectorised closed form (Eq. 26), and
RK4 otherwise (ω through Pinocchio costs per point, so fewer points win). The
collocation serves r = 1 along a coordinate only: otherwise ``"auto"`` picks RK4 and
``"collocation"`` is refused.

Dh two ways: central finite differences of h, or forward sensitivity, the
variational equation of the characteristic ODE integrated with the same RK4
(:mod:`~extjac.augmenters.characteristics`). The compiled core integrates r = 1
only; for r > 1 the Python reference integrates (ω itself may still come from the core).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Literal, NamedTuple, overload

import numpy as np
from numpy.typing import ArrayLike

from .. import backend
from .._deadline import current_deadline
from .._validation import as_point, as_points
from ..codistribution import Codistribution, TaskCodistribution, singular_forms_error
from ..errors import AugmenterError, CodistributionError, InvalidValueError
from ..quadrature.region import check_coordinate_bound
from ..task_maps import FrameTaskMap, TaskMap
from .adaptive import integrate_backward
from .base import Augmenter, DesignInfo
from .characteristics import Foliation, rk4_backward
from .collocation import ChebyshevNodes, chebyshev_integration, collocate
from .geometric_settings import AUTO_COLLOCATION_MAX, GeometricSettings
from .leaves import design_forms

__all__ = ["Characteristics", "GeometricAugmenter"]


class GeometricAugmenter(Augmenter):
    """h(y, z) = z(0) ∈ R^r from the characteristic equations, for a task with r ≥ 1.

    Frozen: a changed setting is a new design (:meth:`with_settings`, :meth:`with_dh`);
    its compiled twin (:meth:`core_augmenter`) is built once, when it is made.

    Args:
        codistribution: ω, or a task map (then ω comes from its Jacobian, normalised
            on ``leaf``).
        zero_leaf: The point c, shape (n,), within ±:data:`~extjac.quadrature.region.MAX_COORDINATE`
            (its leaf entries are ignored).
        leaf: 0-based leaf coordinate k (r = 1), or the r leaf coordinates L in the
            order of ω's rows (default: the codistribution's).
        settings: How the characteristics are integrated and Dh computed (default:
            :class:`~extjac.augmenters.geometric_settings.GeometricSettings` ``()``,
            16 RK4 steps, Dh ``"auto"``).
        info: What the map was designed for (taken from a task map when given one).
        direction: Leaves along directions instead of coordinates: one vector (n,)
            for r = 1 or r columns (n, r), orthonormalised (V); ω is then normalised
            so that ω V = I_r (:class:`~extjac.codistribution.DirectedCodistribution`)
            and ``leaf`` only names the base normalisation. Integrated by RK4 in
            Python. None (default): leaves along the leaf coordinates.

    Raises:
        AugmenterError: Leaf coordinates other than the codistribution's, a zero-leaf of
            the wrong length, collocation for r > 1 or along a direction.
        InvalidValueError: ``settings`` or ``info`` of the wrong type.
        CodistributionError: ω cannot be normalised on the leaf coordinate (e.g. its
            component there vanishes), raised where it happens.
    """

    codistribution: Codistribution
    settings: GeometricSettings
    leaf: tuple[int, ...]  #: the leaf coordinates, 0-based
    direction: np.ndarray | None  #: V (n, r), read-only, or None
    zero_leaf: np.ndarray  #: c, read-only
    _foliation: Foliation  # the homotopy and its characteristic equations
    _nodes: ChebyshevNodes
    _core: Any | None  # the compiled twin (``extjac._core.Geometric``), or None

    def __init__(
        self,
        codistribution: Codistribution | TaskMap,
        zero_leaf: ArrayLike,
        leaf: int | Sequence[int] | None = None,
        settings: GeometricSettings | None = None,
        info: DesignInfo | None = None,
        direction: ArrayLike | None = None,
    ) -> None:
        """See the class docstring."""
        settings = GeometricSettings() if settings is None else settings
        if not isinstance(settings, GeometricSettings):
            raise InvalidValueError(f"settings must be a GeometricSettings or None, got {type(settings).__name__}")
        forms = design_forms(codistribution, leaf, direction)
        cod, V = forms.codistribution, forms.direction
        n, r = cod.n, cod.r
        c = check_coordinate_bound(as_point(zero_leaf, n, "zero_leaf"), "zero_leaf").copy()
        if settings.integrator == "collocation" and (r != 1 or V is not None):
            raise AugmenterError(f"the collocation integrates r = 1 along a coordinate only; this design has r = {r}"
                                 f"{' along a direction' if V is not None else ''}: use rk4")
        if info is not None and not isinstance(info, DesignInfo):
            raise InvalidValueError(f"info must be a DesignInfo or None, got {type(info).__name__}")
        L = [int(j) for j in cod.leaf]
        P = None if V is None else np.eye(n) - V @ V.T
        if P is None:
            c[L] = 0.0
        else:
            c = P @ c
        c.setflags(write=False)  # the core's copy is made from it
        base = info or forms.task_info or DesignInfo()
        self._set(codistribution=cod, settings=settings, leaf=tuple(L), direction=V, zero_leaf=c,
                  _foliation=Foliation(cod, c, L, V, P), _nodes=chebyshev_integration(settings.nodes),
                  info=DesignInfo(base.robot, base.frame, base.chart, n, r))
        self._set(_core=self._core_geometric())

    def __reduce__(self) -> tuple[type[GeometricAugmenter], tuple[Any, ...]]:
        """Pickled as what it was made from: the compiled twin is built again where it is
        unpickled (a Dask worker)."""
        return (GeometricAugmenter, (self.codistribution, self.zero_leaf, self.leaf, self.settings, self.info,
                                     self.direction))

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
            f"steps={self.settings.steps}, dh={self.settings.dh!r})"
        )

    def _rk4(self, x: np.ndarray, with_sensitivity: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Integrate from t = 1 (z = x_L) to t = 0: (h (B, r), Dh (B, r, n)) with Dh = s(0),
        s(1) = the rows e_L, if ``with_sensitivity``, else (h, None). The core integrates where
        it serves the design (:meth:`core_augmenter`, r = 1), with the same arithmetic."""
        B, n = x.shape
        core = self.core_augmenter()
        if core is not None:
            h, Dh = core.integrate(x, with_sensitivity, current_deadline())
            return np.asarray(h).reshape(B, 1), None if Dh is None else np.asarray(Dh).reshape(B, 1, n)
        fol, steps = self._foliation, self.settings.steps
        Xt = fol.tilde_x(x)
        if not with_sensitivity:
            return rk4_backward(lambda t, z: fol.rhs(t, x, Xt, z), fol.start(x), steps), None
        u = rk4_backward(lambda t, u: fol.rhs_with_sensitivity(t, x, Xt, u), fol.start_with_sensitivity(x), steps)
        return u[:, :, 0], u[:, :, 1:]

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
        fol = self._foliation
        Xt = fol.tilde_x(pts)

        def rhs(t: np.ndarray, u: np.ndarray, rows: np.ndarray) -> np.ndarray:
            with np.errstate(all="ignore"):
                return fol.rhs_with_sensitivity(t[:, None], pts[rows], Xt[rows], u, checked=False)

        def forms(t: np.ndarray, u: np.ndarray, rows: np.ndarray) -> np.ndarray:
            # ω and the orientation along the characteristic: a step over a singular
            # configuration flips the orientation's sign (and often ω's) unseen
            p = fol.point(t[:, None], pts[rows], Xt[rows], u[:, :, 0])
            w = self.codistribution.evaluate_unchecked(p)
            o = self.codistribution.orientation(p)
            if o is None:
                return w
            extra = np.zeros((w.shape[0], 1, w.shape[2]))
            extra[:, 0, 0] = o
            return np.concatenate([w, extra], axis=1)

        out = integrate_backward(rhs, fol.start_with_sensitivity(pts), rtol=rtol, atol=atol, max_steps=max_steps,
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
        if self.settings.dh != "auto":
            return self.settings.dh
        return "sensitivity" if self.core_augmenter() is not None else "fd"

    def core_augmenter(self) -> Any | None:
        """This design in the compiled core (``extjac._core.Geometric``), built when it was made, or None.

        The core serves RK4 (``"rk4"``, or ``"auto"``, which picks RK4 for ω through
        Pinocchio) on ω from a :class:`~extjac.codistribution.TaskCodistribution` of a
        :class:`~extjac.task_maps.FrameTaskMap` the core holds, for r = 1; None with the
        Python backend (chosen at every call, :func:`extjac.backend.use`), for closed-form
        ω, for collocation and for r > 1.
        """
        if backend.core() is None:
            return None
        return self._core

    def _core_geometric(self) -> Any | None:
        """The compiled twin of this design, or None where the core is not the backend or
        does not serve the design (see :meth:`core_augmenter`)."""
        module = backend.core()
        if module is None or self.r != 1 or self.direction is not None:  # one equation, along a coordinate
            return None
        cod, s = self.codistribution, self.settings
        if s.integrator not in ("auto", "rk4") or type(cod) is not TaskCodistribution:
            return None
        task = cod.task_map
        if type(task) is not FrameTaskMap:  # a subclass may change the Jacobian ω comes from
            return None
        core_task = task.core_task()
        if core_task is None:
            return None
        return module.Geometric(core_task, self.k, np.array(self.zero_leaf), s.steps, s.dh != "fd", s.fd_step,
                                float(cod.singular_tol))

    def _finite_difference(self, pts: np.ndarray) -> np.ndarray:
        """Central differences of h, all 2 n N perturbed points in one batch, shape (N, r, n)."""
        N, n = pts.shape
        E = np.eye(n) * self.settings.fd_step
        batch = np.concatenate([(pts[:, None, :] + E).reshape(-1, n), (pts[:, None, :] - E).reshape(-1, n)])
        h = self._integrate(batch, with_sensitivity=False)[0]  # (2 N n, r)
        hp, hm = h[: N * n].reshape(N, n, self.r), h[N * n :].reshape(N, n, self.r)
        return np.swapaxes((hp - hm) / (2 * self.settings.fd_step), 1, 2)

    def _replace(self, **changes: Any) -> GeometricAugmenter:
        """The same design with some constructor arguments changed."""
        args: dict[str, Any] = dict(
            codistribution=self.codistribution, zero_leaf=self.zero_leaf, leaf=self.leaf, settings=self.settings,
            info=self.info, direction=self.direction,
        )
        args.update(changes)
        return GeometricAugmenter(**args)

    def with_settings(self, **changes: Any) -> GeometricAugmenter:
        """The same design with some of its :class:`~extjac.augmenters.geometric_settings.GeometricSettings`
        changed (e.g. ``max_sweeps=1``), checked as when it was made."""
        return self._replace(settings=dataclasses.replace(self.settings, **changes))

    def with_dh(self, dh: str) -> GeometricAugmenter:
        """The same design with another way of computing Dh."""
        return self.with_settings(dh=dh)

    def with_steps(self, steps: int) -> GeometricAugmenter:
        """The same design with another number of RK4 steps (and RK4 as its integrator)."""
        return self.with_settings(steps=steps, integrator="rk4")

    def with_integrator(self, integrator: str, nodes: int | None = None) -> GeometricAugmenter:
        """The same design with another integrator (and number of collocation nodes)."""
        return self.with_settings(integrator=integrator, nodes=self.settings.nodes if nodes is None else nodes)

    @overload
    def _integrate(self, x: np.ndarray, with_sensitivity: Literal[False]) -> tuple[np.ndarray, None]: ...
    @overload
    def _integrate(self, x: np.ndarray, with_sensitivity: Literal[True]) -> tuple[np.ndarray, np.ndarray]: ...

    def _integrate(self, x: np.ndarray, with_sensitivity: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """(h (B, r), Dh (B, r, n) or None) for a batch, by the integrator the design asks for."""
        use = self.settings.integrator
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
        """(h (B,), Dh (B, n) or None) by Chebyshev collocation in t (:mod:`~extjac.augmenters.collocation`),
        r = 1; points whose Picard sweeps do not converge are integrated by RK4 instead."""
        h, Dh, converged = collocate(self.codistribution, self.zero_leaf, self.k, x, self._nodes,
                                     self.settings.max_sweeps, with_sensitivity)
        if not np.all(converged):  # e.g. near the faces of D, where characteristics blow up
            bad = ~converged
            hb, Db = self._rk4(x[bad], with_sensitivity)
            h[bad] = hb[:, 0]
            if Dh is not None and Db is not None:
                Dh[bad] = Db[:, 0]
        return h, Dh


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


def _core_singular_error(point: np.ndarray, omega: np.ndarray, leaf: int, singular_tol: float) -> CodistributionError:
    """The error :meth:`Codistribution.check` raises, at the stage point where the core
    found ω singular (``point``, ω there: shape (n,)); called by the core."""
    w = np.asarray(omega, dtype=float)[None, None]
    det = float(Codistribution.leaf_determinant_of(w)[0])
    return singular_forms_error((leaf,), np.asarray(point, dtype=float), det, singular_tol)
