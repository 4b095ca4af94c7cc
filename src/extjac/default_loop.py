"""The default loop of ``repeat``: a circle (or figure eight) placed and sized so that the
pseudo-inverse stays inside the joint limits from the start.

The default is a 5 cm horizontal loop through the tool's start position. Where the
pseudo-inverse's run of it (the user's number of loops) leaves the joint limits, the
loop is tried at half the size, a quarter, an eighth, then in the two vertical planes
(each at those sizes), in that order: the first the pseudo-inverse tracks inside the
limits is the loop. The
choice is said in one line (:attr:`LoopChoice.reason`). A loop the user gives is run
as given: its status says where it leaves the limits.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .cyclic import RepeatOptions, repeat
from .inverses import PseudoInverse
from .paths import CirclePath, Figure8Path, SelectedPath, TaskPath
from .status import Status
from .task_maps import FrameTaskMap, MultiFrameTaskMap, TaskMap

__all__ = ["DEFAULT_CYCLES", "DEFAULT_NORMAL", "DEFAULT_SIZE", "LoopChoice", "choose_loop", "loop_path"]

#: The default loop's radius (circle) or half-length (figure eight), m.
DEFAULT_SIZE = 0.05
#: The loops ``repeat`` runs by default (and a loop is chosen for, also by ``fit --path``).
DEFAULT_CYCLES = 5
#: The default loop's plane: horizontal.
DEFAULT_NORMAL = (0.0, 0.0, 1.0)
#: The planes tried, in order: horizontal, then the two vertical ones.
_NORMALS = ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0))
#: The sizes tried, as fractions of the default.
_SCALES = (1.0, 0.5, 0.25, 0.125)
_PLANES = {(0.0, 0.0, 1.0): "horizontal", (0.0, 1.0, 0.0): "x-z", (1.0, 0.0, 0.0): "y-z"}


class LoopChoice(NamedTuple):
    """The loop chosen and why.

    Attributes:
        size: Radius or half-length (m).
        normal: Normal of its plane.
        inside: Whether the pseudo-inverse's run stays inside the joint limits.
        reason: One line saying what was chosen, or that no loop tried stays inside.
    """

    size: float
    normal: tuple[float, float, float]
    inside: bool
    reason: str


def loop_path(task: TaskMap, x0: np.ndarray, shape: str, size: float, period: float,
              normal: tuple[float, float, float]) -> TaskPath:
    """The circle or figure eight through k(x0) (each frame's position traces it; a partial
    task follows its components of its whole frame's loop)."""
    if isinstance(task, FrameTaskMap) and task.partial:
        return SelectedPath(loop_path(task.whole, x0, shape, size, period, normal), task.selection.rows)
    start = task.value(x0)
    positions = tuple(int(o) for o in task.offsets) if isinstance(task, MultiFrameTaskMap) else (0,)
    kind = CirclePath if shape == "circle" else Figure8Path
    return kind(start, size, period, normal, positions=positions)


def choose_loop(task: TaskMap, x0: np.ndarray, shape: str = "circle", period: float = 10.0,
                cycles: int = DEFAULT_CYCLES,
                options: RepeatOptions | None = None, inverse: PseudoInverse | None = None) -> LoopChoice:
    """The default loop for ``task`` from x0 (see the module's docstring).

    Args:
        task: The task.
        x0: The start (rad), shape (n,).
        shape: ``"circle"`` or ``"figure8"``.
        period: θ-length of a loop.
        cycles: Loops the pseudo-inverse is run for.
        options: How the loops are tracked (the repeat's own).
        inverse: The pseudo-inverse to try the loops with (the run's cond_max and damping;
            default ``PseudoInverse()``).

    Returns:
        The first loop whose pseudo-inverse run stays inside the limits, else the default
        one with ``inside`` False; the default one where its run fails for another reason
        than the limits (the run itself then says why).
    """
    tried = 0
    pinv = PseudoInverse() if inverse is None else inverse
    for normal in _NORMALS:
        for scale in _SCALES:
            size = DEFAULT_SIZE * scale
            path = loop_path(task, x0, shape, size, period, normal)
            result = repeat(task, pinv, x0, path, cycles, options)
            tried += 1
            if result.status.success:
                return LoopChoice(size, normal, True, _reason(shape, size, normal, tried))
            if tried == 1 and result.status is not Status.OUTSIDE_LIMITS:
                # not the limits (a singular start, a budget): the run itself will say so
                return LoopChoice(size, normal, True, _reason(shape, size, normal, tried))
    return LoopChoice(DEFAULT_SIZE, DEFAULT_NORMAL, False,
                      f"no {shape} of {DEFAULT_SIZE * _SCALES[-1]:g} to {DEFAULT_SIZE:g} m in the horizontal or a "
                      f"vertical plane keeps the pseudo-inverse inside the joint limits from this start: running the "
                      f"default {DEFAULT_SIZE:g} m horizontal one (give --x0, --radius or --normal)")


def _reason(shape: str, size: float, normal: tuple[float, float, float], tried: int) -> str:
    if tried == 1:
        return f"the default {size:g} m horizontal {shape}: the pseudo-inverse stays inside the joint limits"
    return (f"the default {DEFAULT_SIZE:g} m horizontal {shape} takes the pseudo-inverse outside the joint limits: "
            f"running a {size:g} m one in the {_PLANES[normal]} plane, which stays inside")
