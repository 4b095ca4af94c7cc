"""``extjac repeat --report DIR``: the loops' page, ``index.html``, beside its figure and
its animation.

The page holds a table (each method's status, velocity norm ∫‖dx/dθ‖² dθ, largest
drift ‖x − x0‖ and the drift after every loop, rad), the figure of the drift beside
every joint over the loops (embedded), and the animation page, linked and framed.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from .._io import ensure_directory, write_bytes_atomic
from .meshcat import write_animation_html
from .page import animation_frame, embedded_png, html_table, page
from .plots import plot_repeat_motion

if TYPE_CHECKING:
    from ..cyclic import RepeatResult
    from ..robot import Robot

__all__ = ["REPEAT_FILES", "write_repeat_report"]

#: The files the report writes into its folder: (page, figure, animation).
REPEAT_FILES = ("index.html", "loops.png", "animation.html")


def write_repeat_report(
    robot: Robot, results: Mapping[str, RepeatResult], directory: str | Path, title: str,
    frames: Sequence[str] | str | None = None,
) -> dict[str, str]:
    """Write the report's three files into ``directory`` (made if missing).

    Args:
        robot: The robot (for the animation).
        results: {method: :class:`~extjac.cyclic.RepeatResult`}.
        directory: The folder.
        title: The page's title.
        frames: The task frames whose paths the animation traces.

    Returns:
        {"report": page, "figure": PNG, "animation": HTML}, paths as strings.
    """
    out = ensure_directory(Path(directory))
    page_path, figure_path, animation_path = (out / name for name in REPEAT_FILES)
    plot_repeat_motion(results, figure_path, title=title)
    drift = {m: r.largest_drift for m, r in results.items()}
    write_animation_html(robot, {m: r.trajectory for m, r in results.items()}, animation_path, drift=drift,
                         frame=frames)
    cycles = max(len(r.drift) for r in results.values())
    head = ["method", "status", "velocity norm", "largest drift (rad)"] + [f"loop {k}" for k in range(1, cycles + 1)]
    rows = [[html.escape(m), html.escape(str(r.status)), f"{r.velocity_norm:.6f}", f"{drift[m]:.2e}"]
            + [f"{d:.2e}" for d in r.drift] for m, r in results.items()]
    body = ["<h2>Drift after each loop, velocity norm</h2>", html_table(head, rows, names=2),
            "<h2>The drift beside every joint over the loops</h2>", embedded_png(figure_path, "loops"),
            "<h2>Animation</h2>", animation_frame(animation_path.name, "the loops")]
    write_bytes_atomic(page_path, page(title, body))
    return {"report": str(page_path), "figure": str(figure_path), "animation": str(animation_path)}
