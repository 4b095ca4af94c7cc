r"""Time scaling of a loop: slow the loop down where a joint would exceed its velocity
limit, keeping the path (and so the repeatability) as it is.

The loop's joint path x(θ) comes from a dry run at the nominal timing, sampled at
the nominal ticks θ_i. Between two samples the joints move at

.. math::  |\dot v_j| = \frac{|\Delta v_{ij}|}{\Delta\theta}\,\dot\theta,

so the interval must last at least σ_i = max(1, max_j |Δv_ij| / (v̄_j μ Δt)) nominal
ticks, v̄_j the velocity limit and μ < 1 a margin for the re-sampling. The loop's
new duration is Σ σ_i Δt, rounded up to whole ticks (the loop then ends on a tick,
where its drift is measured); θ(t) is piecewise linear through the scaled samples,
and the ticks take the targets y(θ(k Δt)). With velocity limits only, this is the
time-optimal parametrisation of the path capped at the nominal speed.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["DEFAULT_MARGIN", "TimeLaw", "scale_loop"]

#: The fraction μ of each velocity limit the scaled loop aims at.
DEFAULT_MARGIN = 0.95


class TimeLaw(NamedTuple):
    """When the ticks of one scaled loop reach which point of the path.

    Attributes:
        theta: The path parameter at each tick after the loop's start, shape (K,): the
            last is the loop's end.
        duration: The loop's duration (s), K ticks.
        slowdown: The largest σ_i: how many times slower than nominal the slowest part runs.
    """

    theta: np.ndarray
    duration: float
    slowdown: float


def scale_loop(thetas: np.ndarray, v: np.ndarray, velocity_limits: np.ndarray, rate: float,
               margin: float = DEFAULT_MARGIN) -> TimeLaw:
    """The time law of one loop from its dry run.

    Args:
        thetas: The nominal ticks' path parameters θ_0 < … < θ_N (θ_0 the loop's start),
            shape (N+1,); a nominal tick is 1/rate s.
        v: Joint displacements at those ticks (rad or m), shape (N+1, n).
        velocity_limits: v̄ (rad/s or m/s, inf where none), shape (n,).
        rate: Control rate (Hz).
        margin: μ in (0, 1].

    Returns:
        The ticks' θ after θ_0; at nominal timing where no joint is too fast.
    """
    dt = 1.0 / rate
    speed = np.abs(np.diff(v, axis=0)) / dt  # nominal joint speeds in each interval
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(velocity_limits), speed / (margin * velocity_limits), 0.0)
    sigma = np.maximum(1.0, np.max(ratio, axis=1, initial=0.0))
    nominal = len(thetas) - 1
    if np.all(sigma == 1.0):
        return TimeLaw(np.asarray(thetas[1:], dtype=float), nominal * dt, 1.0)
    ticks = int(np.ceil(np.sum(sigma) - 1e-9))
    times = np.concatenate(([0.0], np.cumsum(sigma))) * (ticks / np.sum(sigma))  # in ticks, the end on a tick
    theta = np.interp(np.arange(1, ticks + 1, dtype=float), times, thetas)
    theta[-1] = thetas[-1]
    return TimeLaw(theta, ticks * dt, float(np.max(sigma)))
