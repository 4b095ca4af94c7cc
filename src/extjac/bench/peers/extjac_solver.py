"""extjac itself as a benchmark solver: :func:`~extjac.regulation.regulate` in the log chart."""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING

import numpy as np

from ... import backend
from ...regulation import RegulateOptions, regulate
from ...robot import Robot
from .base import Solver, library_version

if TYPE_CHECKING:
    from ...augmenters import Augmenter

__all__ = ["ExtjacSolver"]


class ExtjacSolver(Solver):
    """extjac's discrete algorithm (Eq. 3, Δθ = γ = 1) in the log chart, via :func:`regulate`,
    with the backend in use (``python=False``) or the Python reference."""

    def __init__(
        self, robot: Robot, frame: str, tol: float, augmenter: Augmenter | None = None, max_iterations: int = 100,
        python: bool = False,
    ):
        from ...inverses import ExtendedJacobian, PseudoInverse
        from ...task_maps import FrameTaskMap

        self.robot = robot
        self.task = FrameTaskMap(robot, frame, "log")
        self.inverse = PseudoInverse() if augmenter is None else ExtendedJacobian(augmenter)
        self.name = ("extjac-pinv" if augmenter is None else "extjac-fitted") + ("-python" if python else "")
        self.library = f"extjac {library_version('extjac')} ({'Python' if python else backend.active()})"
        self.tol, self.max_iterations = tol, max_iterations
        self._options = RegulateOptions(tolerance=tol, max_iterations=max_iterations)
        self._python = python
        self._data = robot.model.createData()

    def prepare(self, target: np.ndarray) -> np.ndarray:
        return self.task.target(target)

    def solve(self, prepared: np.ndarray, seed: np.ndarray) -> np.ndarray | None:
        with backend.use("python") if self._python else contextlib.nullcontext():
            res = regulate(self.task, self.inverse, seed, prepared, self._options)
        return res.x if res.success else None

    def fk(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        pin.framesForwardKinematics(self.robot.model, self._data, q)
        return self._data.oMf[self.task.frame_id].homogeneous
