"""What a batched run of the controller did, tick by tick."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["ControllerRun"]


class ControllerRun(NamedTuple):
    """The ticks of :meth:`~extjac.controller.Controller.run`, up to the first that failed.

    Attributes:
        x: The configuration after each tick (rad), shape (K, n) for the K ticks done.
        iterations: Newton updates of each tick, shape (K,).
        residual: max |F| at the end of each tick (m, rad), shape (K,).
        position_error: ‖p(x) − p_d‖ after each tick (m), shape (K,).
        orientation_error: ‖angles(x) − angles_d‖ after each tick (rad, in the chart), shape (K,).
        condition: Condition number of the last matrix inverted in each tick, shape (K,).
        seconds: Wall-clock time of each tick (s), shape (K,).
        error: What stopped the run before its last target (the exception the failing tick
            raised: a singularity, a chart singularity, a target out of reach), or None.
    """

    x: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    condition: np.ndarray
    seconds: np.ndarray
    error: Exception | None

    @property
    def ticks(self) -> int:
        """The number of ticks done."""
        return int(self.x.shape[0])
