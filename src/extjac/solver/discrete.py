r"""The discrete algorithm (Eq. 3):

.. math::  x_{k+1} = x_k + \Delta\theta\, J^{\#}(x_k)\Big(\frac{dy_d}{d\theta} - \gamma\,(k(x_k) - y_d(\theta_k))\Big),

with velocity norm Σ ‖Δx/Δθ‖² Δθ. A step stops the run at a singularity when the
condition number of the inverted matrix crosses ``cond_max`` or the sign of its
determinant changes (the step jumped over a singular configuration).
"""

from __future__ import annotations

import numpy as np

from .._deadline import deadline
from ..errors import ChartError, OutOfTime
from ..robot import JointLimits
from ..status import Singularity, Status
from .system import Budget, IKSystem, Run, limit_reached

__all__ = ["run_discrete"]


def run_discrete(
    system: IKSystem, x0: np.ndarray, theta_max: float, step: float, budget: Budget,
    clamp: JointLimits | None = None,
) -> Run:
    """Iterate Eq. 3 from x0 with steps Δθ = ``step`` up to θmax, each iterate projected
    onto ``clamp`` when given, until the budget is spent.

    A step whose velocity or iterate is not finite (a divergence) stops the run with
    status ``FAILED``; the iterates up to there are kept.
    """
    n_steps = int(np.ceil(theta_max / step - 1e-12))
    inverse = system.inverse
    xs, dxs, errs, thetas = [x0.copy()], [], [], [0.0]
    x = x0.copy()
    status, singularity, failure = Status.COMPLETED, None, ""
    sign = None
    crossed = False
    for k in range(n_steps):
        limit = limit_reached(k, budget)
        if limit:
            status = limit
            break
        theta = k * step
        try:
            with deadline(budget.deadline):  # an expensive inverse gives up there too
                (dx, cond, new_sign), J, e = system.velocity(theta, x)
        except ChartError:
            singularity = Singularity("chart", float("inf"), x, inverse.cond_max, float(theta))
            status = singularity.status
            break
        except OutOfTime:
            status = Status.TIMEOUT
            break
        crossed = sign is not None and new_sign is not None and new_sign != sign
        if crossed or not cond <= inverse.cond_max:
            singularity = Singularity(inverse.classify(x, J), cond, x, inverse.cond_max, float(theta))
            status = singularity.status
            break
        sign = new_sign
        x_new = x + step * dx
        if clamp is not None:  # the iterate is projected onto the limits
            x_new = clamp.clamp(x_new)
            dx = (x_new - x) / step
        if not (np.all(np.isfinite(x_new)) and np.all(np.isfinite(dx))):
            status, failure = Status.FAILED, f"the step from theta = {theta:g} diverged to non-finite joint values"
            break
        dxs.append(dx)
        errs.append(e)
        x = x_new
        xs.append(x.copy())
        thetas.append((k + 1) * step)
        system.reached(thetas[-1])
    system.reached(theta_max)
    previous = dxs[-1] if dxs else np.zeros_like(x0)
    last_dx, e_last, end = _at_end(system, thetas[-1], xs[-1], singularity is None, budget, previous)
    errs.append(e_last)
    if status is Status.COMPLETED and end is not None:
        singularity, status = end, end.status
    steps = np.array(dxs).reshape(len(dxs), x0.shape[0])
    velocity_norm = float(np.sum(steps**2) * step)
    if singularity is not None:
        message = _singular_message(singularity, len(steps), step, crossed)
    elif status is Status.COMPLETED:
        message = f"reached theta = {thetas[-1]:g} in {len(steps)} steps of {step:g}"
    else:
        message = f"stopped at theta = {thetas[-1]:g} ({status}) after {len(steps)} steps"
        message += f": {failure}" if failure else ""
    dX = np.vstack([steps, last_dx[None]])
    return Run(np.array(thetas), np.array(xs), dX, np.array(errs), velocity_norm, status, message, singularity)


def _at_end(
    system: IKSystem, theta: float, x: np.ndarray, regular: bool, budget: Budget, previous: np.ndarray
) -> tuple[np.ndarray, np.ndarray, Singularity | None]:
    """dx/dθ and the task error at the last iterate, and the singularity there if the run
    ends on one (dx/dθ is then 0: the inverse is not defined). ``regular``: the run did
    not stop at a singularity (else dx/dθ is 0 without looking). Past the deadline of
    ``budget`` dx/dθ is ``previous``, the last step's (an expensive inverse gives up)."""
    inverse = system.inverse
    try:
        with deadline(budget.deadline):
            (dx, cond, _), J, e = system.velocity(theta, x)
    except OutOfTime:
        return previous, system.errors(np.array([theta]), x[None])[0], None
    except ChartError:
        return np.zeros_like(x), system.errors(np.array([theta]), x[None])[0], (
            Singularity("chart", float("inf"), x, inverse.cond_max, float(theta)) if regular else None)
    if not regular:
        return np.zeros_like(x), e, None
    if not (cond <= inverse.cond_max and np.all(np.isfinite(dx))):
        return np.zeros_like(x), e, Singularity(inverse.classify(x, J), cond, x, inverse.cond_max, float(theta))
    return dx, e, None


def _singular_message(s: Singularity, steps: int, step: float, crossed: bool) -> str:
    if s.kind == "chart":
        why = "the orientation chart is singular there: gimbal lock"
    elif crossed:
        why = f"the determinant of the inverted matrix changed sign in the last step of {step:g}"
    else:
        why = f"condition number {s.condition:.3g} > {s.limit:.3g}"
    where = np.round(s.x, 6).tolist()
    return f"stopped at step {steps} (theta = {s.theta:g}): {s.kind} singularity at x = {where} ({why})"
