"""The legend of an animation page: each method's colour, name, velocity norm and drift."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..solver import Trajectory

__all__ = ["legend_html"]


def legend_html(
    trajectories: Mapping[str, Trajectory], colors: Mapping[str, str] | None = None,
    drift: Mapping[str, float] | None = None,
) -> str:
    """The page's legend: a box in the top-left corner, one row a method (its colour as
    in :func:`build_animation` and the figures, its name, velocity norm, drift)."""
    import html as markup

    from .plots import color_of

    rows = []
    for k, (label, traj) in enumerate(trajectories.items()):
        colour = (colors or {}).get(label) or color_of(label, k)
        moved = "" if drift is None or label not in drift else f", drift {drift[label]:.2g} rad"
        rows.append(f"<div><span style='display:inline-block;width:14px;height:14px;background:{colour};"
                    f"margin-right:6px;vertical-align:middle'></span>{markup.escape(label)}: velocity norm "
                    f"{traj.velocity_norm:.4g}{moved}</div>")
    return ("<div id='extjac-legend' style='position:fixed;top:10px;left:10px;z-index:10;background:rgba(255,255,"
            "255,0.92);padding:8px 10px;border-radius:6px;font:14px system-ui,sans-serif;color:#222'>"
            + "".join(rows) + "</div>")
