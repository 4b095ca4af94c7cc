"""How a run of :func:`~extjac.solver.solve` goes: :class:`SolveOptions`, its defaults
and the valid range of each setting.

The options are checked once, when they are made: a run never starts from a setting
out of its range, and a changed setting is a new object
(``dataclasses.replace(options, gamma=2.0)``, checked again).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validation import describe, integer, real
from .._validation import positive as _positive
from ..errors import InvalidValueError
from ..paths import bounded
from .limit_checks import check_limit_mode

__all__ = [
    "ATOL_RANGE",
    "DEFAULT_ATOL",
    "DEFAULT_GAMMA",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_N_SAMPLES",
    "DEFAULT_RTOL",
    "DEFAULT_STEP",
    "DEFAULT_THETA_MAX",
    "DEFAULT_TIME_BUDGET",
    "DEFAULT_TOLERANCE",
    "MAX_DISCRETE_GAIN",
    "MAX_GAMMA",
    "MAX_N_SAMPLES",
    "MAX_STEPS_LIMIT",
    "RTOL_RANGE",
    "THETA_MAX_RANGE",
    "SolveOptions",
    "check_setting",
]

#: The defaults of :func:`~extjac.solver.solve`: the paper's γ = 1 and θmax = 10
#: (Table 1), Eq. 3's Δθ = 1, the integrator's relative tolerance, and the limits that
#: keep a solve from hanging.
DEFAULT_GAMMA = 1.0
DEFAULT_THETA_MAX = 10.0
DEFAULT_STEP = 1.0
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12
DEFAULT_N_SAMPLES = 1001
DEFAULT_MAX_STEPS = 100_000
DEFAULT_TIME_BUDGET = 600.0
#: The task error (m, and rad for the angles) a run must end within to have done
#: its job: 1 mm, 1 mrad. Eq. 2 divides the error by e^{γ θmax} (e^10 ≈ 2.2e4 with
#: the defaults), so runs that start within about 20 of the target end within it; a
#: tighter tolerance needs a longer run (or :func:`extjac.regulation.regulate`).
DEFAULT_TOLERANCE = 1e-3

#: The valid ranges of the numeric settings. γ: the error falls as e^{−γθ}, to rounding
#: level within θ = 40/γ, so a larger gain only makes Eq. 2 stiffer (and γ (k − y_d)
#: closer to overflow).
MAX_GAMMA = 1e6
#: θmax: below, no step is taken; above, no run ends in a sane number of steps.
THETA_MAX_RANGE = (1e-6, 1e6)
#: The integrator's tolerances: scipy raises a relative tolerance below 100 ε itself
#: (with a warning), and one of 1 or more controls nothing (the upper end is open);
#: atol is absolute (rad).
RTOL_RANGE = (100 * float(np.finfo(float).eps), 1.0)
ATOL_RANGE = (0.0, 1.0)
#: The discrete algorithm multiplies the task error by (1 − γΔθ) per step (to first
#: order), so it converges only for 0 < γΔθ < 2 (γΔθ = 1: Newton's step).
MAX_DISCRETE_GAIN = 2.0
#: The most samples a trajectory has (10,000 cycles of :func:`~extjac.cyclic.repeat`
#: at 100 samples each), and steps a run may be allowed.
MAX_N_SAMPLES = 1_000_001
MAX_STEPS_LIMIT = 100_000_000


def _rtol(rtol: object) -> float:
    """The relative tolerance, in [100 ε, 1)."""
    low, high = RTOL_RANGE
    text = f"rtol must be a finite number in [{low:.3g}, {high:g})"
    try:
        v = real(rtol, "rtol")
    except InvalidValueError:
        raise InvalidValueError(f"{text}, got {describe(rtol)}") from None
    if not low <= v < high:
        raise InvalidValueError(f"{text}, got {v:g}")
    return v


def _flag(value: object) -> bool:
    """``discrete``: True or False (numpy's too)."""
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidValueError(f"discrete must be True or False, got {describe(value)}")
    return bool(value)


#: Each setting's check: the value converted (a float, an int, a bool), or one
#: :class:`InvalidValueError` naming the setting, its value and the valid range.
_CHECKS: dict[str, Callable[[object], object]] = {
    "gamma": lambda v: bounded(v, "gamma", 0.0, MAX_GAMMA),
    "theta_max": lambda v: bounded(v, "theta_max", *THETA_MAX_RANGE),
    "discrete": _flag,
    "step": lambda v: _positive(v, "step"),
    "rtol": _rtol,
    "atol": lambda v: real(v, "atol", minimum=ATOL_RANGE[0], maximum=ATOL_RANGE[1]),
    "n_samples": lambda v: integer(v, "n_samples", minimum=2, maximum=MAX_N_SAMPLES),
    "max_steps": lambda v: integer(v, "max_steps", minimum=1, maximum=MAX_STEPS_LIMIT),
    "time_budget": lambda v: _positive(v, "time_budget"),
    "tolerance": lambda v: _positive(v, "tolerance"),
    "limits": check_limit_mode,  # type: ignore[dict-item]
}


def check_setting(name: str, value: object) -> object:
    """One setting of :class:`SolveOptions` (``"gamma"``, ``"max_steps"``, ...), checked
    and converted as the options check it, for the option objects that share it
    (:class:`~extjac.cyclic.RepeatOptions`).

    Raises:
        InvalidValueError: The value is out of the setting's range (the message names
            the setting, the value and the range).
    """
    return _CHECKS[name](value)


@dataclass(frozen=True)
class SolveOptions:
    """How :func:`~extjac.solver.solve` runs; every field is checked when the options
    are made, with a message naming it, its value and its valid range.

    Attributes:
        gamma: Convergence gain γ in (0, :data:`MAX_GAMMA`]: the task error decays as
            e^{−γθ}. The discrete algorithm needs γ Δθ < :data:`MAX_DISCRETE_GAIN`.
        theta_max: Length of the run in θ, in :data:`THETA_MAX_RANGE`.
        discrete: Use the discrete algorithm (Eq. 3) instead of the ODE (Eq. 2).
        step: Δθ of the discrete algorithm (Eq. 3 has Δθ = 1), > 0; with
            ``discrete``, at most θmax and at least θmax / ``max_steps`` (so that the
            steps can reach θmax).
        rtol: Relative tolerance of the ODE integration, in :data:`RTOL_RANGE` (the
            upper end open).
        atol: Absolute tolerance of the ODE integration (rad), in :data:`ATOL_RANGE`.
        n_samples: Number of θ samples returned by the continuous solver, 2 to
            :data:`MAX_N_SAMPLES`.
        max_steps: Largest number of integrator (or discrete) steps, 1 to
            :data:`MAX_STEPS_LIMIT`.
        time_budget: Wall-clock budget in seconds (> 0). Everything in the call
            counts, the sampling of the result too: when it runs out the run stops
            with status ``TIMEOUT`` and what it computed (the samples left are then
            interpolated between the integrator's steps).
        tolerance: Task error (m and rad) the run must end within (> 0).
        limits: The task's joint limits along the run: ``"report"`` (move freely;
            a motion that leaves them is ``OUTSIDE_LIMITS``), ``"clamp"`` (keep the
            motion inside: the discrete iterates are projected onto the limits, the
            continuous velocity loses the components that push a joint past its
            limit, which holds the motion inside to 1e-6, the integration's
            accuracy), or ``"ignore"``.

    Raises:
        InvalidValueError: A field out of its range, or a discrete step that cannot
            converge or reach θmax.
    """

    gamma: float = DEFAULT_GAMMA
    theta_max: float = DEFAULT_THETA_MAX
    discrete: bool = False
    step: float = DEFAULT_STEP
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    n_samples: int = DEFAULT_N_SAMPLES
    max_steps: int = DEFAULT_MAX_STEPS
    time_budget: float = DEFAULT_TIME_BUDGET
    tolerance: float = DEFAULT_TOLERANCE
    limits: str = "report"

    def __post_init__(self) -> None:
        for name, check in _CHECKS.items():
            object.__setattr__(self, name, check(getattr(self, name)))
        if self.discrete:
            self._check_discrete_step()

    def _check_discrete_step(self) -> None:
        """Δθ of the discrete algorithm: γΔθ < 2 (else the error grows), Δθ ≤ θmax, and
        few enough steps to θmax for ``max_steps``."""
        gamma, step, theta_max, max_steps = self.gamma, self.step, self.theta_max, self.max_steps
        if not gamma * step < MAX_DISCRETE_GAIN:
            raise InvalidValueError(
                f"gamma * step must be below {MAX_DISCRETE_GAIN:g} for the discrete algorithm to converge, got "
                f"{gamma:g} * {step:g} = {gamma * step:g}"
            )
        if step > theta_max:
            raise InvalidValueError(f"step must be at most theta_max = {theta_max:g}, got {step:g}")
        needed = theta_max / step
        if needed > max_steps * (1 + 1e-9):  # inf, for a subnormal step, too
            raise InvalidValueError(
                f"step {step:g} is too small: reaching theta_max = {theta_max:g} takes {needed:.3g} steps, more "
                f"than max_steps = {max_steps}; use step >= theta_max / max_steps = {theta_max / max_steps:.3g} "
                "or raise max_steps"
            )
