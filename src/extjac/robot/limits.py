r"""Joint limits in the algorithm's coordinates x.

A robot's limits are a box in Pinocchio's joint displacements v,
lower_v ≤ v ≤ upper_v (±inf for unbounded joints). In x = T v + c that box is a
parallelepiped; :class:`JointLimits` answers every question in x: whether a
configuration is inside (:meth:`JointLimits.contains`, :meth:`JointLimits.violation`),
the nearest configuration inside (:meth:`JointLimits.clamp`), and the smallest box
of x containing the limits (:attr:`JointLimits.lower`, :attr:`JointLimits.upper`),
which is the limits themselves when x = v.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidValueError, ShapeError
from .joint_map import JointMap

__all__ = ["JointLimits"]


def _bounding_box(joint_map: JointMap, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The x box containing {T v + c : lo ≤ v ≤ hi}, by interval arithmetic (0·inf = 0)."""
    T = joint_map.matrix
    with np.errstate(invalid="ignore"):
        a, b = T * lo[None, :], T * hi[None, :]
    a = np.where(T == 0, 0.0, a)
    b = np.where(T == 0, 0.0, b)
    return joint_map.offset + np.minimum(a, b).sum(axis=1), joint_map.offset + np.maximum(a, b).sum(axis=1)


@dataclass(frozen=True, eq=False)
class JointLimits:
    """Box limits on the joint displacements v = T⁻¹ (x − c), asked about in x.

    Args:
        joint_map: x = T v + c.
        v_lower: Lower bounds on v (rad or m; −inf for unbounded joints), shape (n,).
        v_upper: Upper bounds on v, shape (n,).
        names: Joint names in the order of the coordinates (for messages).

    Raises:
        ShapeError: A bound does not have n values.
        InvalidValueError: A bound is NaN, or a lower bound exceeds its upper bound.

    Attributes:
        lower: The smallest box of x containing the limits, lower corner, shape (n,).
        upper: Its upper corner. Both equal the limits themselves when x = v.
    """

    joint_map: JointMap
    v_lower: np.ndarray
    v_upper: np.ndarray
    names: tuple[str, ...] = ()
    lower: np.ndarray = field(init=False)
    upper: np.ndarray = field(init=False)
    _inverse: np.ndarray | None = field(init=False, repr=False)
    _bounds: list[tuple[float, float]] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        lo = np.array(self.v_lower, dtype=float)
        hi = np.array(self.v_upper, dtype=float)
        self._check_box(lo, hi)
        x_lo, x_hi = (lo, hi) if self.joint_map.is_identity else _bounding_box(self.joint_map, lo, hi)
        for name, value in (("v_lower", lo), ("v_upper", hi), ("lower", np.array(x_lo)), ("upper", np.array(x_hi))):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_inverse", None if self.joint_map.is_identity else self.joint_map.inverse_matrix)
        object.__setattr__(self, "_bounds", list(zip(lo.tolist(), hi.tolist(), strict=True)))

    def _check_box(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """Bounds of n values each, none NaN, lower ≤ upper (a joint may be held at one value)."""
        n = self.joint_map.n
        for what, bound in (("v_lower", lo), ("v_upper", hi)):
            if bound.shape != (n,):
                raise ShapeError(f"joint limits {what}", f"{n} values", bound.shape)
        for j, (a, b) in enumerate(zip(lo.tolist(), hi.tolist(), strict=True)):
            if np.isnan(a) or np.isnan(b):
                raise InvalidValueError(f"joint {self.joint_name(j)!r} has a NaN limit (lower {a:g}, "
                                        f"upper {b:g}); limits are numbers or ±inf")
            if a > b:
                raise InvalidValueError(f"joint {self.joint_name(j)!r} has inverted limits: lower {a:g} > "
                                        f"upper {b:g}; lower must be at most upper")

    @classmethod
    def unbounded(cls, n: int) -> JointLimits:
        """No limits on n coordinates (x = v)."""
        return cls(JointMap.identity(n), np.full(n, -np.inf), np.full(n, np.inf))

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return self.v_lower.shape[0]

    def _v(self, x: np.ndarray) -> np.ndarray:
        return x if self._inverse is None else self._inverse @ (x - self.joint_map.offset)

    def displacements(self, X: np.ndarray) -> np.ndarray:
        """v = T⁻¹ (x − c) of configurations X, shape (..., n): what the box bounds."""
        return X if self._inverse is None else self.joint_map.to_v(X)

    def joint_name(self, j: int) -> str:
        """The name of coordinate j (0-based) for messages: the joint's, else ``x{j+1}``."""
        return self.names[j] if j < len(self.names) else f"x{j + 1}"

    def contains(self, x: np.ndarray, tol: float = 1e-9) -> bool:
        """Whether one configuration x (n,) is within the limits (up to ``tol``)."""
        # plain floats: this runs once per solve on the hot path of point-to-point IK
        return all(a - tol <= u <= b + tol for (a, b), u in zip(self._bounds, self._v(x).tolist(), strict=True))

    def clamp(self, x: np.ndarray) -> np.ndarray:
        """The nearest point of the box in v coordinates, as x (n,)."""
        v = np.clip(self._v(x), self.v_lower, self.v_upper)
        return v if self._inverse is None else self.joint_map.to_x(v)

    def violation(self, x: ArrayLike, tol: float = 1e-9) -> str | None:
        """Which joint one configuration x (n,) puts outside its limits, or None.

        Returns:
            "joint 'NAME' would be V, below its lower limit L by D" (or above its
            upper limit), for the first joint outside; None if x is inside.
        """
        v = self._v(np.asarray(x, dtype=float))
        for j, (value, lo, hi) in enumerate(zip(v.tolist(), self.v_lower.tolist(), self.v_upper.tolist(), strict=True)):
            if lo - tol <= value <= hi + tol:
                continue
            side, bound = ("below its lower", lo) if value < lo else ("above its upper", hi)
            return (f"joint {self.joint_name(j)!r} would be {value:.6g}, {side} limit {bound:.6g} "
                    f"by {abs(value - bound):.3g}")
        return None
