r"""The discrete algorithm (Eq. 3):

.. math::  x_{k+1} = x_k + \Delta\theta\, J^{\#}(x_k)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x_k) - y_d(\theta_k))\Big),

with velocity norm Σ ‖Δx/Δθ‖² Δθ. A step stops the run at a singularity when the
condition number of the inverted matrix crosses ``cond_max`` or the sign of its
determinant changes (the step jumped over a singular configuration).
"""

from __future__ import annotations

import time

import numpy as np

from ..robot import JointLimits
from ..status import Singularity, Status
from .system import IKSystem, Run, limit_reached

__all__ = ["run_discrete"]


def run_discrete(
    system: IKSystem, x0: np.ndarray, theta_max: float, step: float, max_steps: int, time_budget: float,
    clamp: JointLimits | None = None,
) -> Run:
    """Iterate Eq. 3 from x0 with steps Δθ = ``step`` up to θmax, each iterate projected
    onto ``clamp`` when given."""
    started = time.perf_counter()
    n_steps = int(np.ceil(theta_max / step - 1e-12))
    inverse = system.inverse
    xs, dxs, errs, thetas = [x0.copy()], [], [], [0.0]
    x = x0.copy()
    status, singularity = Status.COMPLETED, None
    sign = None
    crossed = False
    for k in range(n_steps):
        limit = limit_reached(k, started, max_steps, time_budget)
        if limit:
            status = limit
            break
        theta = k * step
        (dx, cond, new_sign), J, e = system.velocity(theta, x)
        crossed = sign is not None and new_sign is not None and new_sign != sign
        if crossed or not cond <= inverse.cond_max or not np.all(np.isfinite(dx)):
            singularity = Singularity(inverse.classify(x, J), cond, x, inverse.cond_max, float(theta))
            status = singularity.status
            break
        sign = new_sign
        x_new = x + step * dx
        if clamp is not None:  # the iterate is projected onto the limits
            x_new = clamp.clamp(x_new)
            dx = (x_new - x) / step
        dxs.append(dx)
        errs.append(e)
        x = x_new
        xs.append(x.copy())
        thetas.append((k + 1) * step)
        system.reached(thetas[-1])
    system.reached(theta_max)
    # velocity and error at the last point
    last, _, e_last = system.velocity(thetas[-1], xs[-1])
    errs.append(e_last)
    steps = np.array(dxs).reshape(len(dxs), x0.shape[0])
    velocity_norm = float(np.sum(steps**2) * step)
    if singularity is None:
        message = (
            f"reached theta = {thetas[-1]:g} in {len(steps)} steps of {step:g}" if status is Status.COMPLETED
            else f"stopped at theta = {thetas[-1]:g} ({status}) after {len(steps)} steps"
        )
        dX = np.vstack([steps, last.dx[None]])
    else:
        message = _singular_message(singularity, len(steps), step, crossed)
        dX = np.vstack([steps, np.zeros((1, x0.shape[0]))])
    return Run(np.array(thetas), np.array(xs), dX, np.array(errs), velocity_norm, status, message, singularity)


def _singular_message(s: Singularity, steps: int, step: float, crossed: bool) -> str:
    why = (
        f"the determinant of the inverted matrix changed sign in the last step of {step:g}"
        if crossed
        else f"condition number {s.condition:.3g} > {s.limit:.3g}"
    )
    where = np.round(s.x, 6).tolist()
    return f"stopped at step {steps} (theta = {s.theta:g}): {s.kind} singularity at x = {where} ({why})"
