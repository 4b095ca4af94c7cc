"""The accepted steps of the continuous solver: each step's dense output and the θ where it
starts, and what is read off them (the state at any θ, slopes, checkpoints)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

__all__ = ["DenseOutput", "Pieces", "interpolate_rows"]

#: A step's dense output: θ (scalar or (K,)) ↦ the state there, (n + 1,) or (n + 1, K).
DenseOutput = Callable[[np.ndarray | float], np.ndarray]


@dataclass
class Pieces:
    """The dense outputs of the accepted steps, and the θ where each one starts."""

    start: np.ndarray
    knots: list[float] = field(default_factory=lambda: [0.0])
    dense: list[DenseOutput] = field(default_factory=list)
    #: dx/dθ at each knot (the right-hand side there), once known.
    slopes: list[np.ndarray] = field(default_factory=list)

    def add(self, theta_end: float, piece: DenseOutput, slope: np.ndarray) -> None:
        self.knots.append(theta_end)
        self.dense.append(piece)
        self.slopes.append(slope)

    def slopes_at(self, theta: np.ndarray) -> np.ndarray:
        """dx/dθ at each θ, interpolated linearly between the knots, shape (K, n)."""
        n = self.start.size - 1
        if len(self.slopes) < len(self.knots):  # no right-hand side known: the run never started
            return np.zeros((np.size(theta), n))
        return interpolate_rows(theta, np.array(self.knots), np.array(self.slopes))

    def at_end(self) -> np.ndarray:
        """The state (x, velocity norm) at the last knot."""
        return self.dense[-1](self.knots[-1]) if self.dense else self.start

    def checkpoints(self, per_step: int = 8) -> tuple[np.ndarray, np.ndarray]:
        """θ and x at every step's ends and ``per_step`` − 1 points inside each step:
        where a motion that leaves the joint limits and comes back is caught."""
        n = self.start.size - 1
        if not self.dense:
            return np.zeros(1), self.start[None, :n]
        knots = np.array(self.knots)
        inner = knots[:-1, None] + np.diff(knots)[:, None] * (np.arange(per_step) / per_step)[None, :]
        theta = np.append(inner.ravel(), knots[-1])
        return theta, self.evaluate(theta)[:n].T

    def evaluate(self, theta: np.ndarray) -> np.ndarray:
        """The state at each θ, shape (n + 1, K)."""
        if not self.dense:
            return np.repeat(self.start[:, None], np.size(theta), axis=1)
        theta = np.atleast_1d(theta)
        knots = np.array(self.knots)
        idx = np.clip(np.searchsorted(knots, theta, side="right") - 1, 0, len(self.dense) - 1)
        out = np.empty((self.start.size, theta.size))
        # each step's samples as one slice (of θ sorted by step): no mask over all samples per step
        order = None if np.all(idx[1:] >= idx[:-1]) else np.argsort(idx, kind="stable")
        sorted_idx = idx if order is None else idx[order]
        bounds = np.searchsorted(sorted_idx, np.arange(len(self.dense) + 1))
        for k in np.flatnonzero(np.diff(bounds)):
            part = slice(bounds[k], bounds[k + 1])
            if order is None:
                out[:, part] = self.dense[k](theta[part])
            else:
                out[:, order[part]] = self.dense[k](theta[order[part]])
        return out


def interpolate_rows(theta: np.ndarray, knots: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The rows ``values`` (one per knot, sorted knots) interpolated linearly at each θ,
    shape (K, columns); constant beyond the ends."""
    out = np.empty((np.size(theta), values.shape[1]))
    for j in range(values.shape[1]):  # np.interp per column: no (K, columns) temporaries
        out[:, j] = np.interp(theta, knots, values[:, j])
    return out
