"""Eq. 24 and its Jacobian: POLYCRANK's task map k(x) in closed form, vectorised over
configurations of shape (7,) or (N, 7), in the paper's absolute joint angles (rad)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..._validation import as_points
from .parameters import L1, L2, L3, L4, L5, L6, N_JOINTS, TASK_DIM

__all__ = ["jacobian", "kinematics"]


def kinematics(x: ArrayLike) -> np.ndarray:
    """Eq. 24: the task map k(x) = (position, ZXZ Euler angles).

    k(x) = (l1c1 + l2c2 + l6c3 + s3(l4s4 + l5s5),
            l1s1 + l2s2 + l6s3 − c3(l4s4 + l5s5),
            l3 + l4c4 + l5c5, x3, x6, x7),   si = sin xi, ci = cos xi.

    Args:
        x: Absolute joint angles (rad), shape (7,) or (N, 7).

    Returns:
        Task points, shape (6,) or (N, 6): position (m), then angles (rad).
    """
    pts, single = as_points(x, N_JOINTS, "x")
    s = np.sin(pts)
    c = np.cos(pts)
    arm = L4 * s[:, 3] + L5 * s[:, 4]
    out = np.empty((pts.shape[0], TASK_DIM))
    out[:, 0] = L1 * c[:, 0] + L2 * c[:, 1] + L6 * c[:, 2] + s[:, 2] * arm
    out[:, 1] = L1 * s[:, 0] + L2 * s[:, 1] + L6 * s[:, 2] - c[:, 2] * arm
    out[:, 2] = L3 + L4 * c[:, 3] + L5 * c[:, 4]
    out[:, 3] = pts[:, 2]
    out[:, 4] = pts[:, 5]
    out[:, 5] = pts[:, 6]
    return out[0] if single else out


def jacobian(x: ArrayLike) -> np.ndarray:
    """The Jacobian J(x) = Dk(x) of Eq. 24 as printed in Section 5.

    Args:
        x: Absolute joint angles (rad), shape (7,) or (N, 7).

    Returns:
        Shape (6, 7) or (N, 6, 7); position rows in m/rad, angle rows dimensionless.
    """
    pts, single = as_points(x, N_JOINTS, "x")
    s = np.sin(pts)
    c = np.cos(pts)
    arm = L4 * s[:, 3] + L5 * s[:, 4]
    J = np.zeros((pts.shape[0], TASK_DIM, N_JOINTS))
    J[:, 0, 0] = -L1 * s[:, 0]
    J[:, 0, 1] = -L2 * s[:, 1]
    J[:, 0, 2] = arm * c[:, 2] - L6 * s[:, 2]
    J[:, 0, 3] = L4 * s[:, 2] * c[:, 3]
    J[:, 0, 4] = L5 * s[:, 2] * c[:, 4]
    J[:, 1, 0] = L1 * c[:, 0]
    J[:, 1, 1] = L2 * c[:, 1]
    J[:, 1, 2] = arm * s[:, 2] + L6 * c[:, 2]
    J[:, 1, 3] = -L4 * c[:, 2] * c[:, 3]
    J[:, 1, 4] = -L5 * c[:, 2] * c[:, 4]
    J[:, 2, 3] = -L4 * s[:, 3]
    J[:, 2, 4] = -L5 * s[:, 4]
    J[:, 3, 2] = 1.0
    J[:, 4, 5] = 1.0
    J[:, 5, 6] = 1.0
    return J[0] if single else J
