r"""Orientation charts: how a task map turns a tool rotation into task coordinates.

A chart maps a rotation R ∈ SO(3) to k angles (k = 0 for a position-only task, 3 for
Euler angles) and gives the matrix E with  d(angles)/dt = E · ω,  ω the angular
velocity in world axes. The task Jacobian's angular rows are E times the frame's
world angular Jacobian.

The null space of the task Jacobian does not depend on the chart (E is invertible
where the chart is regular), so the null-space 1-forms ω(x) and every augmenting
map are chart-independent; only the error dynamics of the solver use the chart.

Euler charts are *intrinsic* sequences in scipy's notation: ``"zxz"`` means
R = Rz(α) Rx(β) Rz(γ), the paper's chart. Angles come back on the branch closest
to a reference (e.g. the target), so they stay continuous along a motion and
Problem 2 (which starts at x3 = π and targets y4 = π) sees π rather than −π.
"""

from __future__ import annotations

import math
import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from ._registry import Registry
from ._validation import describe, positive, real
from .errors import ChartError, ExtjacWarning, InvalidValueError

__all__ = ["CHART_NAMES", "Chart", "EulerChart", "LogChart", "PositionChart", "get_chart", "register_chart"]

_TWO_PI = 2.0 * np.pi


class Chart(ABC):
    """An orientation chart. Charts are frozen (a changed setting is a new chart) and
    registered by name (:func:`register_chart`).

    Attributes:
        name: The chart's name, as accepted by :func:`get_chart`.
        n_angles: Number of angle coordinates (0 or 3).
    """

    name: str = ""
    n_angles: int = 0

    @abstractmethod
    def angles(self, rotations: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        """Angles of rotations (N, 3, 3) → (N, n_angles), nearest to ``reference``."""

    @abstractmethod
    def rate_matrix(
        self, angles: np.ndarray, rotations: np.ndarray | None = None, reference: np.ndarray | None = None
    ) -> np.ndarray:
        """E, shape (N, n_angles, 3): angle rates = E · ω (world axes).

        Euler charts need only the angles; charts centred on a reference rotation
        (:class:`LogChart`) also use the rotations and the reference.
        """

    def one(
        self, rotation: np.ndarray, angular: np.ndarray, reference: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One rotation: its angles (n_angles,) and the task Jacobian's angle rows E·J_ω.

        The solvers' hot path. Args: ``rotation`` (3, 3); ``angular`` the frame's
        world angular Jacobian (3, n); ``reference`` (n_angles,) or None. The default
        goes through the batched :meth:`angles` and :meth:`rate_matrix`.
        """
        ref = None if reference is None else np.asarray(reference, dtype=float)[None]
        a = self.angles(rotation[None], ref)
        E = self.rate_matrix(a, rotation[None], ref)[0]
        return a[0], E @ angular

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"


@dataclass(frozen=True, repr=False)
class PositionChart(Chart):
    """Position-only tasks: no angles."""

    name = "position"
    n_angles = 0

    def angles(self, rotations: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        return np.zeros((np.shape(rotations)[0], 0))

    def rate_matrix(
        self, angles: np.ndarray, rotations: np.ndarray | None = None, reference: np.ndarray | None = None
    ) -> np.ndarray:
        return np.zeros((np.shape(angles)[0], 0, 3))

    def one(
        self, rotation: np.ndarray, angular: np.ndarray, reference: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(0), np.zeros((0, angular.shape[1]))


@dataclass(frozen=True, repr=False)
class EulerChart(Chart):
    """Intrinsic Euler angles R = R_a(α) R_b(β) R_c(γ) for a sequence "abc".

    Args:
        sequence: Three axis letters, e.g. ``"zxz"`` (proper Euler angles) or
            ``"zyx"`` (Tait–Bryan). Case-insensitive (stored lower-case); always intrinsic.
        singular_tol: |det E⁻¹| below which the chart counts as singular
            (gimbal lock: sin β = 0 for proper, cos β = 0 for Tait–Bryan angles).

    Raises:
        ChartError: Not a sequence of three axes with no axis twice in a row.
        InvalidValueError: ``singular_tol`` not positive and finite.
    """

    sequence: str
    singular_tol: float = 1e-9
    n_angles = 3
    # derived from the sequence in __post_init__ (not arguments, not compared)
    proper: bool = field(init=False, compare=False)
    _scipy_seq: str = field(init=False, compare=False)
    _axes: tuple[np.ndarray, ...] = field(init=False, compare=False)
    _ijk: tuple[int, int, int, int] = field(init=False, compare=False)
    _parity: float = field(init=False, compare=False)
    _axes_list: list[tuple[float, ...]] = field(init=False, compare=False)
    _cross_list: tuple[float, ...] = field(init=False, compare=False)

    def __post_init__(self) -> None:
        """Check the sequence and the tolerance; derive what the closed forms use."""
        sequence = self.sequence
        if not isinstance(sequence, str):
            raise ChartError(f"an Euler sequence must be a string such as 'zxz', got {describe(sequence)}")
        seq = sequence.lower()
        if len(seq) != 3 or set(seq) - set("xyz") or seq[0] == seq[1] or seq[1] == seq[2]:
            raise ChartError(f"invalid Euler sequence {sequence!r}; valid charts: {', '.join(CHART_NAMES)}")
        axes = {"x": np.array([1.0, 0, 0]), "y": np.array([0, 1.0, 0]), "z": np.array([0, 0, 1.0])}
        # for the one-point closed form: axis indices i, j (and k, the third axis),
        # the parity s of (i, j, k), and e_a × e_b for the second column of B
        i, j = "xyz".index(seq[0]), "xyz".index(seq[1])
        k = 3 - i - j
        derived = {
            "sequence": seq,
            "name": seq,
            "singular_tol": positive(self.singular_tol, "singular_tol"),
            "_scipy_seq": seq.upper(),  # upper case: intrinsic rotations in scipy
            "proper": seq[0] == seq[2],
            "_axes": tuple(axes[a] for a in seq),
            "_ijk": (i, j, k, "xyz".index(seq[2])),
            "_parity": 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0,
            "_axes_list": [tuple(float(v) for v in axes[a]) for a in seq],
            "_cross_list": tuple(float(v) for v in np.cross(axes[seq[0]], axes[seq[1]])),
        }
        for name, value in derived.items():  # frozen: set once, through object
            object.__setattr__(self, name, value)

    def _alternative(self, a: np.ndarray) -> np.ndarray:
        """The other angle triple of the same rotation."""
        alt = a.copy()
        alt[:, 0] += np.pi
        alt[:, 1] = -a[:, 1] if self.proper else np.pi - a[:, 1]
        alt[:, 2] += np.pi
        return alt

    def angles(self, rotations: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        """Euler angles (rad), shape (N, 3).

        Without ``reference`` they are scipy's principal values. With one (shape (3,) or
        (N, 3)), each triple is the representative of the rotation closest to it: of
        the two triples describing R, each shifted by multiples of 2π, the nearest.
        """
        # Pinocchio's rotations are orthonormal: assume_valid skips scipy's projection
        # onto SO(3), which costs more than the conversion itself.
        rot = Rotation.from_matrix(np.asarray(rotations, dtype=float), assume_valid=True)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            a = np.atleast_2d(rot.as_euler(self._scipy_seq))
        if any("Gimbal lock" in str(w.message) for w in caught):
            # scipy's own warning blames our line and names no chart: say which chart and why
            warnings.warn(f"chart {self.name!r} is singular (gimbal lock) at one of these rotations: its angles "
                          "are not unique there (the third is set to 0)", ExtjacWarning, stacklevel=2)
        if reference is None:
            return a
        ref = np.broadcast_to(np.asarray(reference, dtype=float), a.shape)
        first, other = (c + _TWO_PI * np.round((ref - c) / _TWO_PI) for c in (a, self._alternative(a)))
        better = np.sum((other - ref) ** 2, axis=1) < np.sum((first - ref) ** 2, axis=1)
        return np.where(better[:, None], other, first)

    def angular_velocity_matrix(self, angles: np.ndarray) -> np.ndarray:
        """B(angles), shape (N, 3, 3): ω = B · d(angles)/dt (world axes).

        Columns: e_a, R_a(α) e_b, R_a(α) R_b(β) e_c.
        """
        ang = np.atleast_2d(np.asarray(angles, dtype=float))
        # Elementary rotations in numpy: building them through scipy's Rotation is
        # slower per call, and this runs at every step of the solver.
        first = _axis_rotation(self.name[0], ang[:, 0])
        both = first @ _axis_rotation(self.name[1], ang[:, 1])
        B = np.empty((ang.shape[0], 3, 3))
        B[:, :, 0] = self._axes[0]
        B[:, :, 1] = first @ self._axes[1]
        B[:, :, 2] = both @ self._axes[2]
        return B

    def _angles_one(self, R: Sequence[Sequence[float]] | np.ndarray) -> tuple[float, float, float]:
        """Closed-form intrinsic Euler angles of one rotation (R as nested lists or an array).

        scipy's Rotation has a large per-call overhead for a single matrix, and this
        runs at every solver step; the batched :meth:`angles` keeps scipy, and the
        tests check the two agree for all 12 sequences.
        Tait–Bryan R = R_i(α) R_j(β) R_k(γ): sin β = s R_ik, α = atan2(−s R_jk, R_kk),
        γ = atan2(−s R_ij, R_ii). Proper R = R_i(α) R_j(β) R_i(γ): cos β = R_ii,
        α = atan2(R_ji, −s R_ki), γ = atan2(R_ij, s R_ik). s: parity of (i, j, k).
        """
        i, j, k, _ = self._ijk
        s = self._parity
        Ri, Rj, Rk = R[i], R[j], R[k]
        if self.proper:
            beta = math.atan2(math.hypot(Ri[j], Ri[k]), Ri[i])
            return math.atan2(Rj[i], -s * Rk[i]), beta, math.atan2(Ri[j], s * Ri[k])
        beta = math.atan2(s * Ri[k], math.hypot(Ri[i], Ri[j]))
        return math.atan2(-s * Rj[k], Rk[k]), beta, math.atan2(-s * Ri[j], Ri[i])

    def one(
        self, rotation: np.ndarray, angular: np.ndarray, reference: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        R = rotation.tolist()  # plain floats: numpy scalars cost much more to index
        a0, a1, a2 = self._angles_one(R)
        if reference is not None:
            r0, r1, r2 = reference.tolist()
            tw = _TWO_PI
            # the nearer of the two triples describing R, each shifted by turns of 2π
            b0 = a0 + tw * round((r0 - a0) / tw)
            b1 = a1 + tw * round((r1 - a1) / tw)
            b2 = a2 + tw * round((r2 - a2) / tw)
            c0, c1, c2 = a0 + math.pi, (-a1 if self.proper else math.pi - a1), a2 + math.pi
            c0 += tw * round((r0 - c0) / tw)
            c1 += tw * round((r1 - c1) / tw)
            c2 += tw * round((r2 - c2) / tw)
            if (c0 - r0) ** 2 + (c1 - r1) ** 2 + (c2 - r2) ** 2 < (b0 - r0) ** 2 + (b1 - r1) ** 2 + (b2 - r2) ** 2:
                a0, a1, a2 = c0, c1, c2
            else:
                a0, a1, a2 = b0, b1, b2
        # B = [e_a, R_a(α) e_b, R_a(α) R_b(β) e_c]; the last column is R e_c because
        # R_c(γ) e_c = e_c, the middle one cos α e_b + sin α (e_a × e_b) as e_b ⊥ e_a.
        # E = B⁻¹ by cross products (rows b2×b3, b3×b1, b1×b2 over det B) in plain
        # floats: numpy's small-array calls cost more than the arithmetic here.
        e1 = self._axes_list[0]
        ca, sa = math.cos(a0), math.sin(a0)
        eb, eab = self._axes_list[1], self._cross_list
        e2 = (ca * eb[0] + sa * eab[0], ca * eb[1] + sa * eab[1], ca * eb[2] + sa * eab[2])
        c = self._ijk[3]
        e3 = (R[0][c], R[1][c], R[2][c])
        r1, r2, r3 = _cross(e2, e3), _cross(e3, e1), _cross(e1, e2)
        det = e1[0] * r1[0] + e1[1] * r1[1] + e1[2] * r1[2]
        if not abs(det) >= self.singular_tol:
            raise core_singular_error(self.name, (a0, a1, a2), abs(det))
        w = 1.0 / det
        E = np.array(((r1[0] * w, r1[1] * w, r1[2] * w), (r2[0] * w, r2[1] * w, r2[2] * w),
                      (r3[0] * w, r3[1] * w, r3[2] * w)))
        return np.array((a0, a1, a2)), E @ angular

    def rate_matrix(
        self, angles: np.ndarray, rotations: np.ndarray | None = None, reference: np.ndarray | None = None
    ) -> np.ndarray:
        """E = B⁻¹, shape (N, 3, 3).

        Raises:
            ChartError: At a gimbal lock (|det B| < ``singular_tol``), naming the angles.
        """
        B = self.angular_velocity_matrix(angles)
        det = np.linalg.det(B)
        bad = np.abs(det) < self.singular_tol
        if np.any(bad):
            i = int(np.argmax(bad))
            raise ChartError(
                f"chart {self.name!r} is singular at angles {np.round(np.atleast_2d(angles)[i], 6).tolist()} "
                f"(|det| = {abs(det[i]):.2e}, gimbal lock); use another chart for this orientation"
            )
        return np.linalg.inv(B)


def _cross(u: Sequence[float], v: Sequence[float]) -> tuple[float, float, float]:
    """u × v for 3-tuples of floats."""
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _axis_rotation(axis: str, angle: np.ndarray) -> np.ndarray:
    """Rotations about a coordinate axis by angles (N,), shape (N, 3, 3)."""
    c, s = np.cos(angle), np.sin(angle)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    R = np.zeros((angle.shape[0], 3, 3))
    k = 3 - i - j
    R[:, k, k] = 1.0
    R[:, i, i] = c
    R[:, j, j] = c
    R[:, i, j] = -s
    R[:, j, i] = s
    return R


@dataclass(frozen=True, repr=False)
class LogChart(Chart):
    r"""Orientation by the SO(3) logarithm relative to a reference (e.g. the target).

    φ(R) = a_ref + Log(Exp(a_ref)ᵀ R), with a_ref the reference's rotation vector
    (world axes): at the reference rotation φ = a_ref, and k(x) − y_d has the angular
    part Log(R_dᵀ R), the usual SO(3) error of point-to-point regulation. It is
    regular everywhere except where the rotation relative to the reference is π (the
    far side of SO(3)) — no gimbal lock. Without a reference, a_ref = 0: φ = Log(R).

    d φ/dt = J_r⁻¹(φ − a_ref) Rᵀ ω with J_r⁻¹(v) = I + ½[v]× + (1/θ² − (1 + cos θ)/(2θ sin θ))[v]×²,
    θ = ‖v‖.
    """

    singular_margin: float = 1e-6
    name = "log"
    n_angles = 3

    def __post_init__(self) -> None:
        """Check the margin (rad), in (0, π).

        Raises:
            InvalidValueError: A margin outside (0, π) or not a number.
        """
        margin = real(self.singular_margin, "singular_margin", minimum=0.0, maximum=math.pi)
        if not 0 < margin < math.pi:
            raise InvalidValueError(f"singular_margin must be in (0, pi) rad, got {describe(self.singular_margin)}")
        object.__setattr__(self, "singular_margin", margin)

    @staticmethod
    def _reference(reference: np.ndarray | None, n: int) -> np.ndarray:
        if reference is None:
            return np.zeros((n, 3))
        return np.array(np.broadcast_to(np.asarray(reference, dtype=float), (n, 3)))

    def angles(self, rotations: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        R = np.asarray(rotations, dtype=float)
        ref = self._reference(reference, R.shape[0])
        R_ref = Rotation.from_rotvec(ref).as_matrix()
        rel = Rotation.from_matrix(np.swapaxes(R_ref, 1, 2) @ R, assume_valid=True).as_rotvec()
        return ref + rel

    def rate_matrix(
        self, angles: np.ndarray, rotations: np.ndarray | None = None, reference: np.ndarray | None = None
    ) -> np.ndarray:
        if rotations is None:
            raise ChartError("the log chart needs the rotations to form its rate matrix")
        a = np.atleast_2d(np.asarray(angles, dtype=float))
        v = a - self._reference(reference, a.shape[0])
        theta = np.linalg.norm(v, axis=1)
        if np.any(theta > np.pi - self.singular_margin):
            i = int(np.argmax(theta))
            raise ChartError(
                f"chart 'log' is singular: the rotation is {theta[i]:.6f} rad (about pi) away from its "
                "reference; regulate toward a nearer orientation"
            )
        K = np.zeros((a.shape[0], 3, 3))
        K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
        K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
        small = theta < 1e-4
        safe = np.where(small, 1.0, theta)
        coef = np.where(small, 1.0 / 12.0 + theta**2 / 720.0,
                        1.0 / safe**2 - (1 + np.cos(safe)) / (2 * safe * np.sin(safe)))
        Jr_inv = np.eye(3) + 0.5 * K + coef[:, None, None] * (K @ K)
        return Jr_inv @ np.swapaxes(np.asarray(rotations, dtype=float), 1, 2)

    def one(
        self, rotation: np.ndarray, angular: np.ndarray, reference: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        # Pinocchio's log3 and Jlog3 (J_r⁻¹ of the log) in C++: cheap for one rotation.
        rel = rotation if reference is None else pin.exp3(reference).T @ rotation
        v = pin.log3(rel)
        theta = math.sqrt(v @ v)
        if theta > np.pi - self.singular_margin:
            raise core_singular_error("log", (0.0, 0.0, 0.0), theta)
        return (v if reference is None else reference + v), pin.Jlog3(rel) @ (rotation.T @ angular)


def core_singular_error(chart: str, angles: tuple[float, float, float], measure: float) -> ChartError:
    """The error of a chart singular at one rotation (the one-point paths, Python and core).

    Args:
        chart: The chart's name.
        angles: The Euler angles there (rad; unused by the log chart).
        measure: |det| of the Euler rate matrix, or the log chart's angle (rad).
    """
    if chart == "log":
        return ChartError(f"chart 'log' is singular: the rotation is {measure:.6f} rad (about pi) away from its "
                          "reference; regulate toward a nearer orientation")
    return ChartError(f"chart {chart!r} is singular at angles {np.round(list(angles), 6).tolist()} "
                      f"(|det| = {measure:.2e}, gimbal lock); use another chart for this orientation")


_CHARTS: Registry[Callable[[], Chart]] = Registry("chart")


def register_chart(name: str, factory: Callable[[], Chart]) -> None:
    """Register the chart ``name``: :func:`get_chart` makes it by calling ``factory()``.

    Raises:
        InvalidValueError: ``name`` is not a lower-case name, or is registered already.
    """
    _CHARTS.register(name, factory)


register_chart("position", PositionChart)
for _sequence in ("zxz", "xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zyz"):
    register_chart(_sequence, partial(EulerChart, _sequence))
register_chart("log", LogChart)

#: Names accepted by :func:`get_chart` (a live view of the registry).
CHART_NAMES = _CHARTS.names


def get_chart(chart: str | Chart) -> Chart:
    """A chart by name (``"position"``, ``"zxz"``, ``"zyx"``, ``"log"``, or any name
    registered with :func:`register_chart`) or the chart itself.

    Raises:
        ChartError: Unknown name, listing the valid ones.
    """
    if isinstance(chart, Chart):
        return chart
    if not isinstance(chart, str):
        raise ChartError(f"chart must be a name or a Chart, got {type(chart).__name__}")
    factory = _CHARTS.get(chart.lower().strip())
    if factory is None:
        raise ChartError(f"unknown chart {describe(chart)}; valid charts: {', '.join(CHART_NAMES)}")
    return factory()
