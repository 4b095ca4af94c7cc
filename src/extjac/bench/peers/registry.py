"""Every benchmark solver by name: :func:`make_solver`."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from ...robot import Robot
from .base import EXTJAC_NAMES, PEER_NAMES, Solver
from .extjac_solver import ExtjacSolver
from .pinocchio_loops import Pink, PinocchioCLIK
from .urdf import kinematic_urdf
from .urdf_peers import IKPy, RoboticsToolbox, TracIK

if TYPE_CHECKING:
    from ...augmenters import Augmenter

__all__ = ["make_solver"]


def make_solver(name: str, robot: Robot, frame: str, tol: float, workdir: str | os.PathLike,
                augmenter: Augmenter | None = None) -> Solver:
    """Build one solver by name (see :data:`EXTJAC_NAMES` and :data:`PEER_NAMES`).

    Raises:
        PeerUnavailable: Its library is missing or cannot model this robot frame.
        InvalidValueError: Unknown name, or ``extjac-fitted`` without an augmenter.
    """
    from ...errors import InvalidValueError

    if name in EXTJAC_NAMES:
        python = name.endswith("-python")
        if name.startswith("extjac-pinv"):
            return ExtjacSolver(robot, frame, tol, python=python)
        if augmenter is None:
            raise InvalidValueError(f"{name} needs a fitted augmenter")
        return ExtjacSolver(robot, frame, tol, augmenter, python=python)
    if name == "pinocchio-clik":
        return PinocchioCLIK(robot, frame, tol, dt=0.1, name=name)
    if name == "pinocchio-newton":
        return PinocchioCLIK(robot, frame, tol, dt=1.0, name=name)
    if name == "pink":
        return Pink(robot, frame, tol)
    urdf_path = Path(workdir) / f"{robot.name}_kinematics.urdf"
    urdf = urdf_path if urdf_path.exists() else kinematic_urdf(robot, workdir)
    if name == "trac-ik":
        return TracIK(robot, frame, tol, urdf)
    if name in ("rtb-ik_LM", "rtb-ikine_LM"):
        return RoboticsToolbox(robot, frame, tol, urdf, python=name == "rtb-ikine_LM")
    if name == "ikpy":
        return IKPy(robot, frame, tol, urdf)
    raise InvalidValueError(
        f"unknown solver {name!r}; solvers: {', '.join(EXTJAC_NAMES + PEER_NAMES)}"
    )
