"""Figures with matplotlib (Agg backend, PNG; no display needed).

* :func:`plot_trajectories` — the layout of the paper's Figs 3–4: one panel per joint
  with every algorithm's x_i(θ), and a panel with ‖dx/dθ‖²(θ).
* :func:`plot_repeatability` — joint-space distance from the start after each cycle
  of a closed task path, on a log scale.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._io import write_bytes_atomic

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..cyclic import RepeatResult
    from ..solver import Trajectory

__all__ = ["COLORS", "color_of", "plot_repeat_motion", "plot_repeatability", "plot_trajectories",
           "repeat_motion_figure", "trajectory_figure"]

#: Colours of the paper's four algorithms (and a cycle for others).
COLORS = {
    "pinv": "#1f4e9c",
    "geometric": "#e07b00",
    "variational": "#2a9d3a",
    "eq28": "#2a9d3a",
    "nonoptimal": "#c0282d",
}
_CYCLE = ["#6a3d9a", "#17becf", "#8c564b", "#e377c2", "#7f7f7f"]


def color_of(label: str, index: int = 0) -> str:
    """The colour of an algorithm's curves."""
    return COLORS.get(label, _CYCLE[index % len(_CYCLE)])


def _figure(figsize: tuple[float, float]) -> Figure:
    import matplotlib

    matplotlib.use("Agg", force=True)
    from matplotlib.figure import Figure

    return Figure(figsize=figsize, dpi=100, layout="constrained")


def _save(fig: Figure, path: str | os.PathLike) -> Path:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    return write_bytes_atomic(path, buf.getvalue())


#: A signal whose range is below this (rad) is drawn as constant: on a window of
#: :data:`FLAT_WINDOW` around its mean, so that its ticks read 1.570, 1.571, not
#: 1.5707963267935 … 1.5707963267960 (a joint that does not move, to rounding).
FLAT_RANGE = 1e-6
#: Half-height (rad) of the window of a constant signal.
FLAT_WINDOW = 0.01


def _plain_axis(ax: Any, values: np.ndarray) -> None:
    """Plain y tick labels (no offset, no scientific notation); a near-constant signal
    on a window around its mean."""
    finite = values[np.isfinite(values)]
    if finite.size and float(np.ptp(finite)) < FLAT_RANGE:
        middle = float(np.mean(finite))
        ax.set_ylim(middle - FLAT_WINDOW, middle + FLAT_WINDOW)
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")


def plot_trajectories(
    trajectories: Mapping[str, Trajectory],
    path: str | os.PathLike,
    title: str = "",
    joint_names: Sequence[str] | None = None,
) -> Path:
    """Joint trajectories and squared joint speed of several algorithms, Figs 3–4 style.

    Args:
        trajectories: {label: :class:`~extjac.solver.Trajectory`}.
        path: PNG file to write (1200 × 620 px).
        title: Figure title.
        joint_names: Names for the panels (default x1..xn).

    Returns:
        The path written.
    """
    return _save(trajectory_figure(trajectories, title, joint_names), path)


def trajectory_figure(
    trajectories: Mapping[str, Trajectory], title: str = "", joint_names: Sequence[str] | None = None
) -> Figure:
    """The figure of :func:`plot_trajectories`: a panel per joint (rad against θ), then
    the squared joint speed (rad² against θ)."""
    items = list(trajectories.items())
    n: int = items[0][1].x.shape[1]
    fig, axes, names = _panel_grid(n, joint_names)
    for i in range(n):
        _joint_panel(axes[i], names[i], [(label, traj.theta, traj.x[:, i]) for label, traj in items], "θ", 1.6)
    ax = axes[n]
    for k, (label, traj) in enumerate(items):
        ax.plot(traj.theta, traj.speed_squared, color=color_of(label, k), lw=1.6, label=label)
    ax.set_title("squared joint speed", fontsize=10)
    ax.set_xlabel("θ")
    ax.set_ylabel("‖dx/dθ‖² [rad²]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    return _finish(fig, axes[n + 1 :], title)


def plot_repeatability(
    drifts: Mapping[str, ArrayLike],
    path: str | os.PathLike,
    title: str = "Repeatability on a closed task path",
) -> Path:
    """Joint-space distance from the start after each cycle, log scale.

    Args:
        drifts: {label: distances ‖x(k P) − x0‖ (rad) for cycles k = 1..N}.
        path: PNG file to write (800 × 500 px).
        title: Figure title.
    """
    fig = _figure((8, 5))
    ax = fig.subplots()
    _drift_panel(ax, drifts)
    ax.set_title(title)
    return _save(fig, path)


def plot_repeat_motion(
    results: Mapping[str, RepeatResult],
    path: str | os.PathLike,
    title: str = "Repeatability on a closed task path",
    joint_names: Sequence[str] | None = None,
) -> Path:
    """The drift after each loop beside what every joint does over the loops.

    The first panel is :func:`plot_repeatability`'s (‖x − x0‖ after each loop, rad, log
    scale); then one panel per joint, x_j (rad) against the loops θ / P, one line per
    method in the figures' colours: the pseudo-inverse's joints wander from loop to
    loop, an extended Jacobian's retrace the same curve.

    Args:
        results: {label: :class:`~extjac.cyclic.RepeatResult`}.
        path: PNG file to write (1200 px wide, 310 px a row of four panels).
        title: Figure title.
        joint_names: Names for the panels (default x1..xn).
    """
    return _save(repeat_motion_figure(results, title, joint_names), path)


def repeat_motion_figure(
    results: Mapping[str, RepeatResult], title: str = "", joint_names: Sequence[str] | None = None
) -> Figure:
    """The figure of :func:`plot_repeat_motion`."""
    items = list(results.items())
    n = int(items[0][1].trajectory.x.shape[1])
    fig, axes, names = _panel_grid(n, joint_names)
    _drift_panel(axes[0], {label: r.drift for label, r in items})
    for i in range(n):
        curves = [(label, r.trajectory.theta / r.period, r.trajectory.x[:, i]) for label, r in items]
        _joint_panel(axes[i + 1], names[i], curves, "loop (θ / period)", 1.2)
    return _finish(fig, axes[n + 1 :], title)


def _panel_grid(n: int, joint_names: Sequence[str] | None) -> tuple[Figure, np.ndarray, list[str]]:
    """A figure of n + 1 panels, four a row (12 in wide, 3.1 in a row), its axes
    flattened, and the n joints' names (default x1..xn)."""
    rows = int(np.ceil((n + 1) / 4))
    fig = _figure((12, 3.1 * rows))
    names = list(joint_names) if joint_names else [f"x{i + 1}" for i in range(n)]
    return fig, fig.subplots(rows, 4, squeeze=False).ravel(), names


def _joint_panel(ax: Any, name: str, curves: Sequence[tuple[str, np.ndarray, np.ndarray]], xlabel: str,
                 lw: float) -> None:
    """One joint's panel: a (label, abscissa, x_j in rad) curve a method, in the figures'
    colours, with plain tick labels."""
    for k, (label, t, values) in enumerate(curves):
        ax.plot(t, values, color=color_of(label, k), lw=lw, label=label)
    ax.set_title(name, fontsize=10)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"{name} [rad]")
    _plain_axis(ax, np.concatenate([values for _, _, values in curves]))
    ax.grid(alpha=0.3)


def _finish(fig: Figure, unused: np.ndarray, title: str) -> Figure:
    """The figure with its ``unused`` panels hidden and its title."""
    for ax in unused:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=12)
    return fig


def _drift_panel(ax: Any, drifts: Mapping[str, ArrayLike]) -> None:
    """‖x − x0‖ after each cycle, log scale (values below 1e-16 drawn at 1e-16)."""
    from matplotlib.ticker import MaxNLocator

    floor = 1e-16
    for k, (label, d) in enumerate(drifts.items()):
        d = np.maximum(np.asarray(d, dtype=float), floor)
        ax.semilogy(np.arange(1, d.size + 1), d, "o-", color=color_of(label, k), lw=1.8, label=label)
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("cycle")
    ax.set_ylabel("‖x − x0‖ after the cycle [rad]")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
