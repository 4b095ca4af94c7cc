"""The settings of a fixed-rate controller, checked once when they are made."""

from __future__ import annotations

from dataclasses import dataclass

from .._validation import integer, real
from ..errors import InvalidValueError
from ..inverses import DEFAULT_COND_MAX, check_cond_max

__all__ = ["LIMIT_MODES", "MAX_RATE", "ControllerOptions"]

#: The highest control rate accepted (Hz): above it a tick is shorter than the core's step.
MAX_RATE = 1e6

#: How the joint limits are kept: ``"report"`` (a loop's joint path is checked at every
#: tick: one that leaves its position or velocity limits ends ``outside_limits``),
#: ``"scale"`` (the loop's timing is slowed down where a joint would exceed its velocity
#: limit, see :mod:`extjac.controller.time_scaling`; the path is unchanged), ``"qp"``
#: (a tick too fast for a joint takes the largest part of its way the velocity limits
#: allow, see :mod:`extjac.controller.velocity_qp`) or ``"ignore"`` (not checked).
LIMIT_MODES = ("report", "scale", "qp", "ignore")


@dataclass(frozen=True)
class ControllerOptions:
    r"""How a :class:`~extjac.controller.Controller` runs its ticks.

    Each tick solves F(x) = 0 for the next target by Newton's method from the last
    tick's x, with F = (k(x) − y, h(x) − h₀) for an extended Jacobian design (the task
    rows only for the pseudo-inverse, and the null-space pull for the posture baseline).

    Attributes:
        rate: Control rate f (Hz), in (0, :data:`MAX_RATE`]: a tick is 1/f s.
        tolerance: Newton stops once every component of F is at most this (m, rad),
            in (0, 1e-3].
        max_iterations: The cap on Newton iterations a tick, 1 to 100.
        tracking_tolerance: A tick whose task error stays above this after the cap
            ends the run (the target is out of reach), in [tolerance, 1] (m, rad).
        cond_max: Condition number of the inverted matrix counted as singular.
        limits: One of :data:`LIMIT_MODES`.

    Raises:
        InvalidValueError: A field of the wrong type or outside its range, naming it.
    """

    rate: float = 1000.0
    tolerance: float = 1e-12
    max_iterations: int = 10
    tracking_tolerance: float = 1e-6
    cond_max: float = DEFAULT_COND_MAX
    limits: str = "report"

    def __post_init__(self) -> None:
        """Check and normalise every field."""
        rate = real(self.rate, "rate", minimum=0.0, maximum=MAX_RATE)
        if not rate > 0:
            raise InvalidValueError(f"rate must be above 0 Hz (and at most {MAX_RATE:g}), got {rate:g}")
        tolerance = real(self.tolerance, "tolerance", minimum=0.0, maximum=1e-3)
        if not tolerance > 0:
            raise InvalidValueError(f"tolerance must be above 0 (and at most 1e-3), got {tolerance:g}")
        fields = {
            "rate": rate,
            "tolerance": tolerance,
            "max_iterations": integer(self.max_iterations, "max_iterations", minimum=1, maximum=100),
            "tracking_tolerance": real(self.tracking_tolerance, "tracking_tolerance", minimum=tolerance, maximum=1.0),
            "cond_max": check_cond_max(self.cond_max),
        }
        if not isinstance(self.limits, str) or self.limits not in LIMIT_MODES:
            raise InvalidValueError(f"limits must be one of {', '.join(LIMIT_MODES)}, got {self.limits!r}")
        for name, value in fields.items():
            object.__setattr__(self, name, value)

    @property
    def period(self) -> float:
        """The tick's length 1/f (s)."""
        return 1.0 / self.rate
