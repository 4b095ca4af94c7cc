"""The IK solvers the benchmark compares, behind one small contract.

Each :class:`Solver` turns a target placement into its library's own input once,
untimed (:meth:`Solver.prepare`), then answers ``solve(prepared, seed)`` with a
configuration or None — the call that is timed. :meth:`Solver.fk` is the library's
own forward kinematics of the tool frame, which :func:`check_forward_kinematics`
compares with Pinocchio's before any timing (a peer reading the URDF differently
would otherwise be timed on another problem).

The peers come from the ``bench`` extra: TRAC-IK (pytracik), IKPy, pink (with the
daqp QP solver), the Robotics Toolbox for Python (its C++ ``ik_LM`` and Python
``ikine_LM``). Two Pinocchio loops are the baseline every Pinocchio user knows:
the damped least-squares CLIK of Pinocchio's inverse-kinematics example, with its
step DT = 0.1, and the same loop with DT = 1 (Newton's step).

Settings, so that each stops at the benchmark's tolerance ``tol`` (position in m,
orientation in rad), as each library measures its error:
TRAC-IK ε = tol/2 on every twist component (its test is per component), 5 ms
timeout, "Speed"; Robotics Toolbox tol = 0.5 (tol/2)² on its residual ½ eᵀe;
pink and the CLIK loops stop at ‖e‖ ≤ tol/2 on their body-twist error (log6); IKPy
has no tolerance setting. extjac measures exactly the verified errors and stops at
tol. Every answer is verified with Pinocchio all the same.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from ...errors import ExtjacError
from ...robot import Robot

__all__ = [
    "EXTJAC_NAMES",
    "PEER_NAMES",
    "PeerUnavailable",
    "Solver",
    "check_forward_kinematics",
    "library_version",
]

#: extjac's solvers: the pseudo-inverse and the fitted map, with the compiled core and
#: with the Python reference (the ``-python`` rows).
EXTJAC_NAMES = ("extjac-pinv", "extjac-fitted", "extjac-pinv-python", "extjac-fitted-python")
PEER_NAMES = (
    "trac-ik",
    "rtb-ik_LM",
    "rtb-ikine_LM",
    "pink",
    "ikpy",
    "pinocchio-clik",
    "pinocchio-newton",
)


class PeerUnavailable(ExtjacError):
    """A peer library is not installed (``pip install 'extjac[bench]'``)."""


class Solver(ABC):
    """One IK solver on one robot frame.

    Attributes:
        name: Short name in the table.
        library: Library and version.
    """

    name: str = ""
    library: str = ""

    def prepare(self, target: np.ndarray) -> Any:
        """The library's own form of a target placement (4, 4); not timed."""
        return target

    @abstractmethod
    def solve(self, prepared: Any, seed: np.ndarray) -> np.ndarray | None:
        """A configuration q (nq,) reaching the target, or None; this call is timed."""

    @abstractmethod
    def fk(self, q: np.ndarray) -> np.ndarray:
        """The library's placement (4, 4) of the tool frame at q."""


def library_version(module: str) -> str:
    """The installed version of a distribution, or ``"?"``."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(module)
    except PackageNotFoundError:
        return "?"


def check_forward_kinematics(solver: Solver, robot: Robot, frame: str, count: int = 20, seed: int = 1,
                             tol: float = 1e-9) -> float:
    """The largest difference between the solver's and Pinocchio's placement of the frame.

    Raises:
        PeerUnavailable: The difference exceeds ``tol`` at some configuration (the
            peer models another frame or reads the URDF differently), naming it.
    """
    import pinocchio as pin

    rng = np.random.default_rng(seed)
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    data = robot.model.createData()
    fid = robot.frame_id(frame)
    worst = 0.0
    for q in rng.uniform(lo, hi, size=(count, robot.nq)):
        pin.framesForwardKinematics(robot.model, data, q)
        diff = float(np.max(np.abs(np.asarray(solver.fk(q)) - data.oMf[fid].homogeneous)))
        worst = max(worst, diff)
        if not diff <= tol:
            raise PeerUnavailable(
                f"{solver.name}: its forward kinematics of {frame!r} differs from Pinocchio's by {diff:.3g} "
                f"at q = {np.round(q, 4).tolist()}; it is not solving the same problem"
            )
    return worst
