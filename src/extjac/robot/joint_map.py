r"""The affine map x = T v + c between Pinocchio's joint displacements v and the
coordinates x the algorithms work in."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validation import check_finite
from ..errors import RobotLoadError, ShapeError

__all__ = ["JointMap"]


@dataclass(frozen=True, eq=False)
class JointMap:
    """The affine map x = T v + c between Pinocchio's joint displacements v and x.

    Attributes:
        matrix: T, shape (n, n), invertible.
        offset: c, shape (n,).
    """

    matrix: np.ndarray
    offset: np.ndarray
    _inverse: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        T = np.array(self.matrix, dtype=float)
        if T.ndim != 2 or T.shape[0] != T.shape[1]:
            raise ShapeError("JointMap matrix", "a square matrix", T.shape)
        c = np.array(self.offset, dtype=float).reshape(-1)
        if c.shape != (T.shape[0],):
            raise ShapeError("JointMap offset", f"{T.shape[0]} values", c.shape)
        check_finite(T, "JointMap matrix")
        check_finite(c, "JointMap offset")
        cond = np.linalg.cond(T)
        if not np.isfinite(cond) or cond > 1e12:
            raise RobotLoadError(f"JointMap matrix is singular (condition number {cond:.3g})")
        for name, value in (("matrix", T), ("offset", c), ("_inverse", np.linalg.inv(T))):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def identity(cls, n: int) -> JointMap:
        """The identity map x = v on n coordinates."""
        return cls(np.eye(n), np.zeros(n))

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return self.matrix.shape[0]

    @property
    def is_identity(self) -> bool:
        """Whether x = v exactly."""
        return bool(np.array_equal(self.matrix, np.eye(self.n)) and not np.any(self.offset))

    @property
    def inverse_matrix(self) -> np.ndarray:
        """T⁻¹, so that dv = T⁻¹ dx and J_x = J_v T⁻¹."""
        return self._inverse

    def to_x(self, v: np.ndarray) -> np.ndarray:
        """x = T v + c for v of shape (..., n)."""
        return v @ self.matrix.T + self.offset

    def to_v(self, x: np.ndarray) -> np.ndarray:
        """v = T⁻¹ (x − c) for x of shape (..., n)."""
        return (x - self.offset) @ self._inverse.T


