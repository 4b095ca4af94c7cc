"""Where a controller's loop went too fast for a joint, and how its position-limit excess is told."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..status import LimitViolation

__all__ = ["SpeedViolation", "position_message", "speed_violation"]


@dataclass(frozen=True)
class SpeedViolation:
    """The worst excess over a joint's velocity limit in a run.

    Attributes:
        joint: The joint's name.
        coordinate: Its 0-based coordinate.
        time: When (s from the run's start, at the end of the tick).
        speed: Its speed there, |Δv|/Δt (rad/s or m/s).
        limit: Its velocity limit.
    """

    joint: str
    coordinate: int
    time: float
    speed: float
    limit: float

    @property
    def factor(self) -> float:
        """How many times its limit the joint moved."""
        return self.speed / self.limit

    def __str__(self) -> str:
        return (f"joint {self.joint!r} moves at {self.speed:.4g} at t = {self.time:.4g} s, {self.factor:.3g}x its "
                f"velocity limit {self.limit:.4g}")

    def to_dict(self) -> dict[str, Any]:
        """The record, JSON-ready."""
        return {"joint": self.joint, "coordinate": self.coordinate, "time": self.time, "speed": self.speed,
                "limit": self.limit, "factor": self.factor}


def speed_violation(V: np.ndarray, limits: np.ndarray, rate: float, names: tuple[str, ...],
                    slack: float = 1e-9) -> SpeedViolation | None:
    """The worst joint speed above its limit in the displacements V (K+1, n) of K ticks, or None."""
    if V.shape[0] < 2:
        return None
    speed = np.abs(np.diff(V, axis=0)) * rate
    with np.errstate(invalid="ignore"):
        excess = np.where(np.isfinite(limits), speed / limits, 0.0)
    tick, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    if not excess[tick, j] > 1.0 + slack:
        return None
    name = names[j] if j < len(names) else f"x{j + 1}"
    return SpeedViolation(name, int(j), float((tick + 1) / rate), float(speed[tick, j]), float(limits[j]))


def position_message(violation: LimitViolation) -> str:
    """One line on a controller run's position-limit excess (its ``theta`` is a time in s)."""
    side = "above its upper" if violation.value > violation.bound else "below its lower"
    return (f"joint {violation.joint!r} leaves its position limits at t = {violation.theta:.6g} s: it reaches "
            f"{violation.value:.6g}, {side} limit {violation.bound:.6g} by {violation.by:.3g}")
