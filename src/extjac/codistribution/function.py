"""ω from a vectorised closed form (Eq. 26 for POLYCRANK): :class:`FunctionCodistribution`."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .._validation import integer
from .base import Codistribution, check_leaf

__all__ = ["FunctionCodistribution"]


class FunctionCodistribution(Codistribution):
    """ω from a vectorised closed form, e.g. Eq. 26 for POLYCRANK.

    Args:
        function: x (N, n) ↦ ω (N, n) for r = 1, or (N, r, n).
        n: Joint coordinates.
        r: Number of forms.
        leaf: 0-based leaf coordinates.
        name: For reports.
        jacobian_function: x (N, n) ↦ ∂ω (N, [r,] n, n), analytic (optional).
        leaf_function: For r = 1, (points (N, n), leaf) ↦ a function of z (N,)
            giving ω there with the leaf coordinate set to z, (N, n) — a closed form
            that precomputes what does not depend on z (see
            :meth:`Codistribution.leaf_sweep`), or None for a leaf it has no
            shortcut for; optional.
        orientation_function: x (N, n) ↦ (N,), see :meth:`Codistribution.orientation`; optional.
    """

    vectorised = True

    def __init__(
        self,
        function: Callable[[np.ndarray], np.ndarray],
        n: int,
        r: int,
        leaf: Sequence[int],
        name: str = "",
        jacobian_function: Callable[[np.ndarray], np.ndarray] | None = None,
        leaf_function: Callable[[np.ndarray, int], Callable[[np.ndarray], np.ndarray] | None] | None = None,
        orientation_function: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> None:
        """See the class docstring."""
        self.function = function
        self.orientation_function = orientation_function
        self.jacobian_function = jacobian_function
        self.leaf_function = leaf_function
        self.n, self.r = integer(n, "n", minimum=1), integer(r, "r", minimum=1)
        self.leaf = check_leaf(leaf, self.n, self.r)
        self.name = name

    def jacobian_unchecked(self, points: np.ndarray, step: float = 1e-6) -> np.ndarray:
        """∂ω from ``jacobian_function`` when given (``step`` unused), else differences."""
        if self.jacobian_function is None:
            return super().jacobian_unchecked(points, step)
        with np.errstate(divide="ignore", invalid="ignore"):
            D = np.asarray(self.jacobian_function(points), dtype=float)
        return D.reshape(points.shape[0], self.r, self.n, self.n)

    def leaf_sweep(self, points: np.ndarray, leaf: int) -> Callable[[np.ndarray], np.ndarray]:
        """The closed form's ``leaf_function`` sweep where it has one, else the default."""
        sweep = None
        if self.leaf_function is not None and self.r == 1:
            sweep = self.leaf_function(np.asarray(points, dtype=float), int(leaf))
        return super().leaf_sweep(points, leaf) if sweep is None else sweep

    def __repr__(self) -> str:
        return f"FunctionCodistribution({self.name or self.function!r})"

    def orientation(self, points: np.ndarray) -> np.ndarray | None:
        """``orientation_function`` at the points, or None without one."""
        if self.orientation_function is None:
            return None
        return np.asarray(self.orientation_function(points), dtype=float).reshape(points.shape[0])

    def evaluate_unchecked(self, points: np.ndarray) -> np.ndarray:
        """The closed form at ``points``, shape (N, r, n); its divisions by zero give inf."""
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.asarray(self.function(points), dtype=float)
        return w.reshape(points.shape[0], self.r, self.n)
