"""The legend of an animation page: each method's colour, name, how its run ended, its
velocity norm and drift."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..solver import Trajectory

__all__ = ["REPEATABLE_DRIFT", "legend_html", "outcome"]

#: Largest drift a loop (rad) a legend still calls repeatable: far above a repeatable
#: design's (1e-9 and below), far below a pseudo-inverse's (1e-3 and above).
REPEATABLE_DRIFT = 1e-6


def outcome(traj: Trajectory, drift: float | None = None) -> str:
    """How a run ended, in a legend's word: completed, limits, singular, not repeatable
    (a completed loop that drifts more than :data:`REPEATABLE_DRIFT`), or the status's own."""
    from ..status import Status

    status = traj.status
    if status is Status.OUTSIDE_LIMITS:
        return "limits"
    if status in (Status.KINEMATIC_SINGULARITY, Status.ALGORITHMIC_SINGULARITY, Status.CHART_SINGULARITY):
        return "singular"
    if status.success and drift is not None and not drift <= REPEATABLE_DRIFT:
        return "not repeatable"
    return "completed" if status.success else status.value.replace("_", " ")


def legend_html(
    trajectories: Mapping[str, Trajectory], colors: Mapping[str, str] | None = None,
    drift: Mapping[str, float] | None = None,
) -> str:
    """The page's legend: a box in the top-left corner, one row a method (its colour as
    in :func:`build_animation` and the figures, its name, how its run ended
    (:func:`outcome`), velocity norm, drift)."""
    import html as markup

    from .plots import color_of

    rows = []
    for k, (label, traj) in enumerate(trajectories.items()):
        colour = (colors or {}).get(label) or color_of(label, k)
        loop_drift = None if drift is None else drift.get(label)
        moved = "" if loop_drift is None else f", drift {loop_drift:.2g} rad"
        rows.append(f"<div><span style='display:inline-block;width:14px;height:14px;background:{colour};"
                    f"margin-right:6px;vertical-align:middle'></span>{markup.escape(label)} "
                    f"({outcome(traj, loop_drift)}): velocity norm {traj.velocity_norm:.4g}{moved}</div>")
    return ("<div id='extjac-legend' style='position:fixed;top:10px;left:10px;z-index:10;background:rgba(255,255,"
            "255,0.92);padding:8px 10px;border-radius:6px;font:14px system-ui,sans-serif;color:#222'>"
            + "".join(rows) + "</div>")
