r"""Eq. 26: POLYCRANK's null-space 1-form ω normalised to ω4 = 1 (leaf coordinate x4), its
Jacobian, its singular set and the closed-form :class:`~extjac.codistribution.Codistribution`.

All closed forms are vectorised: one configuration of shape (7,) or a batch (N, 7).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import as_points
from ...codistribution import FunctionCodistribution
from .kinematics import jacobian
from .parameters import L1, L2, L4, L5, LEAF_COORDINATE, N_JOINTS, REDUNDANCY

__all__ = ["codistribution", "omega", "omega_jacobian", "omega_singular"]


def omega(x: ArrayLike) -> np.ndarray:
    """Eq. 26: the 1-form annihilating Jᵀ, normalised to ω4 = 1.

    ω = (−l4 s54 s32 / (l1 s5 s21), l4 s54 s31 / (l2 s5 s21), 0, 1, −l4 s4 / (l5 s5), 0, 0),
    sij = sin(xi − xj). It spans the null space of J(x) wherever x is regular
    (sin x5 ≠ 0 and sin(x2 − x1) ≠ 0) and blows up at the singular configurations.

    Args:
        x: Absolute joint angles (rad), shape (7,) or (N, 7).

    Returns:
        Row vectors, shape (7,) or (N, 7), dimensionless.
    """
    pts, single = as_points(x, N_JOINTS, "x")
    w = _omega_rows(pts)
    return w[0] if single else w


def _omega_rows(pts: np.ndarray) -> np.ndarray:
    """Eq. 26 at validated points (N, 7)."""
    # the six sines in one product and one np.sin: this runs at every sweep of the
    # geometric design's collocation, where the number of numpy calls sets the cost
    s5, s21, s54, s32, s31, s4 = np.sin(pts @ _OMEGA_ANGLES).T
    common = L4 * s54 / (s5 * s21)
    w = np.zeros_like(pts)
    w[:, 0] = (-1.0 / L1) * common * s32
    w[:, 1] = (1.0 / L2) * common * s31
    w[:, 3] = 1.0
    w[:, 4] = (-L4 / L5) * s4 / s5
    return w


def _omega_leaf_sweep(points: np.ndarray, leaf: int) -> Callable[[np.ndarray], np.ndarray] | None:
    """Eq. 26 with x4 (the leaf coordinate) alone changing: of its six sines only
    sin(x5 − x4) and sin x4 depend on x4, so the others are computed once here."""
    if leaf != LEAF_COORDINATE:
        return None  # no shortcut: the generic sweep re-evaluates ω
    P = np.asarray(points, dtype=float)
    s5, s21 = np.sin(P[:, 4]), np.sin(P[:, 1] - P[:, 0])
    x5 = P[:, 4].copy()
    with np.errstate(divide="ignore", invalid="ignore"):
        a1 = (-L4 / L1) * np.sin(P[:, 2] - P[:, 1]) / (s5 * s21)  # ω1 = a1 · sin(x5 − x4)
        a2 = (L4 / L2) * np.sin(P[:, 2] - P[:, 0]) / (s5 * s21)  # ω2 = a2 · sin(x5 − x4)
        a5 = (-L4 / L5) / s5  # ω5 = a5 · sin x4
    w = np.zeros_like(P)
    w[:, 3] = 1.0

    def sweep(z: np.ndarray) -> np.ndarray:
        s54 = np.sin(x5 - z)
        out = w.copy()
        out[:, 0] = a1 * s54
        out[:, 1] = a2 * s54
        out[:, 4] = a5 * np.sin(z)
        return out

    return sweep


# columns: x5, x2 − x1, x5 − x4, x3 − x2, x3 − x1, x4 (the angles of Eq. 26's sines)
_OMEGA_ANGLES = np.array(
    [
        [0, -1, 0, 0, -1, 0],
        [0, 1, 0, -1, 0, 0],
        [0, 0, 0, 1, 1, 0],
        [0, 0, -1, 0, 0, 1],
        [1, 0, 1, 0, 0, 0],
        [0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0],
    ],
    dtype=float,
)


def omega_jacobian(x: ArrayLike) -> np.ndarray:
    """∂ω_j/∂x_l of Eq. 26, analytic, shape (7, 7) or (N, 7, 7) (row j, column l).

    With A = s54/s5, B1 = s32/s21, B2 = s31/s21: ω1 = −(l4/l1) A B1,
    ω2 = (l4/l2) A B2, ω5 = −(l4/l5) s4/s5, and
    ∂A/∂x4 = −c54/s5, ∂A/∂x5 = s4/s5²; ∂B1/∂(x1, x2, x3) = (s32 c21, −s31, c32 s21)/s21²;
    ∂B2/∂(x1, x2, x3) = (s32, −s31 c21, c31 s21)/s21².
    """
    pts, single = as_points(x, N_JOINTS, "x")
    x1, x2, x3, x4, x5 = (pts[:, i] for i in range(5))
    s5, c5, s4, c4 = np.sin(x5), np.cos(x5), np.sin(x4), np.cos(x4)
    s21, c21 = np.sin(x2 - x1), np.cos(x2 - x1)
    s31, c31 = np.sin(x3 - x1), np.cos(x3 - x1)
    s32, c32 = np.sin(x3 - x2), np.cos(x3 - x2)
    s54, c54 = np.sin(x5 - x4), np.cos(x5 - x4)
    A = s54 / s5
    dA = {3: -c54 / s5, 4: s4 / s5**2}
    q = s21**2
    B1, B2 = s32 / s21, s31 / s21
    dB1 = {0: s32 * c21 / q, 1: -s31 / q, 2: c32 * s21 / q}
    dB2 = {0: s32 / q, 1: -s31 * c21 / q, 2: c31 * s21 / q}
    D = np.zeros((pts.shape[0], N_JOINTS, N_JOINTS))
    k1, k2, k5 = -L4 / L1, L4 / L2, -L4 / L5
    for col, d in dB1.items():
        D[:, 0, col] = k1 * A * d
    for col, d in dA.items():
        D[:, 0, col] = k1 * d * B1
    for col, d in dB2.items():
        D[:, 1, col] = k2 * A * d
    for col, d in dA.items():
        D[:, 1, col] = k2 * d * B2
    D[:, 4, 3] = k5 * c4 / s5
    D[:, 4, 4] = -k5 * s4 * c5 / s5**2
    return D[0] if single else D


def omega_singular(x: ArrayLike, tol: float = 1e-9) -> np.ndarray | bool:
    """Whether x is (within ``tol``) one of the paper's singular configurations.

    The paper (Section 5) calls x5 = jπ and x2 − x1 = lπ singular. There the null
    vector of J has no x4 component, so the 1-form of Eq. 26, normalised to ω4 = 1 to
    match the foliation by x4-lines, blows up; J itself keeps full rank 6 there (its
    rank drops elsewhere, e.g. at x4 = x5 = 0 with the arm stretched upwards).
    """
    pts, single = as_points(x, N_JOINTS, "x")
    sing = (np.abs(np.sin(pts[:, 4])) < tol) | (np.abs(np.sin(pts[:, 1] - pts[:, 0])) < tol)
    return bool(sing[0]) if single else sing


def codistribution() -> FunctionCodistribution:
    """Eq. 26 as a closed-form, vectorised :class:`~extjac.codistribution.Codistribution`
    (leaf coordinate x4)."""
    return FunctionCodistribution(
        _omega_rows, N_JOINTS, REDUNDANCY, (LEAF_COORDINATE,), name="Eq. 26", jacobian_function=omega_jacobian,
        leaf_function=_omega_leaf_sweep, orientation_function=_orientation,
    )


def _orientation(pts: np.ndarray) -> np.ndarray:
    """det(J_O) of Eq. 25's Jacobian without its x4 column: it vanishes, changing sign, where
    Eq. 26's normalisation ω4 = 1 fails (x5 = jπ, x2 − x1 = lπ)."""
    return np.asarray(np.linalg.det(np.delete(jacobian(pts), LEAF_COORDINATE, axis=2)))
