"""The figure of a controller's loops: the drift after each loop beside every joint."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .plots import _drift_panel, _finish, _joint_panel, _panel_grid, _save

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..controller.loop import LoopResult

__all__ = ["controller_motion_figure", "plot_controller_motion"]


def plot_controller_motion(results: Mapping[str, LoopResult], path: str | os.PathLike,
                           title: str = "A fixed-rate loop", joint_names: Sequence[str] | None = None) -> Path:
    """Write :func:`controller_motion_figure` as a PNG file.

    Args:
        results: {label: :class:`~extjac.controller.loop.LoopResult`}.
        path: PNG file to write.
        title: Figure title.
        joint_names: Names for the joints' panels (default x1..xn).
    """
    return _save(controller_motion_figure(results, title, joint_names), path)


def controller_motion_figure(results: Mapping[str, LoopResult], title: str = "",
                             joint_names: Sequence[str] | None = None) -> Figure:
    """‖x(kT) − x(0)‖ after each loop (rad, log scale), then one panel a joint: x_j (rad)
    against the time in loops (t over the first loop's duration), one line a method."""
    items = list(results.items())
    n = int(items[0][1].x.shape[1])
    fig, axes, names = _panel_grid(n, joint_names)
    _drift_panel(axes[0], {label: r.drift for label, r in items})
    for i in range(n):
        curves = [(label, r.time / (r.loop_durations[0] or 1.0), r.x[:, i]) for label, r in items]
        _joint_panel(axes[i + 1], names[i], curves, "loop (t / first loop's duration)", 1.2)
    return _finish(fig, axes[n + 1:], title)
