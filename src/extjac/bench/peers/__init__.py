"""The IK solvers the benchmark compares: the contract and checks (base), extjac, the
Pinocchio loops and pink, the URDF-reading peers (TRAC-IK, Robotics Toolbox, IKPy), by name."""

from .base import EXTJAC_NAMES, PEER_NAMES, PeerUnavailable, Solver, check_forward_kinematics
from .registry import make_solver
from .urdf import kinematic_urdf

__all__ = [
    "EXTJAC_NAMES",
    "PEER_NAMES",
    "PeerUnavailable",
    "Solver",
    "check_forward_kinematics",
    "kinematic_urdf",
    "make_solver",
]
