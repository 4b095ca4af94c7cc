"""The peers that read the URDF themselves: TRAC-IK (pytracik), the Robotics Toolbox for
Python (ik_LM, ikine_LM) and IKPy."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from ...robot import Robot
from .base import PeerUnavailable, Solver, library_version
from .urdf import child_link, quiet_fds, root_link

__all__ = ["IKPy", "RoboticsToolbox", "TracIK"]


class TracIK(Solver):
    """TRAC-IK through pytracik: KDL's Newton and an SQP run concurrently, with restarts."""

    def __init__(self, robot: Robot, frame: str, tol: float, urdf: Path, timeout: float = 0.005):
        try:
            import pytracik
        except ImportError as exc:
            raise PeerUnavailable(f"trac-ik needs pytracik: {exc}") from None
        self.pytracik = pytracik
        with quiet_fds():  # KDL's parser prints a warning about the root link's inertia
            self.solver = pytracik.TRAC_IK(root_link(urdf), frame, urdf.read_text(), timeout, tol / 2,
                                           pytracik.SolveType.Speed)
        n = pytracik.get_num_joints(self.solver)
        if n != robot.nq:
            raise PeerUnavailable(f"trac-ik's chain to {frame!r} has {n} joints, the model {robot.nq}")
        # pytracik 0.0.3 reads the limits as [0, 0] (its parser drops <safety_controller>):
        # set the model's own
        pytracik.set_joint_limits(self.solver, list(robot.model.lowerPositionLimit),
                                  list(robot.model.upperPositionLimit))
        self.name, self.library = "trac-ik", f"pytracik {library_version('pytracik')}"

    def prepare(self, target: np.ndarray) -> tuple[float, float, float, float, float, float, float]:
        from scipy.spatial.transform import Rotation

        qx, qy, qz, qw = Rotation.from_matrix(target[:3, :3]).as_quat()
        p = target[:3, 3]
        return (float(p[0]), float(p[1]), float(p[2]), float(qx), float(qy), float(qz), float(qw))

    def solve(self, prepared: tuple[float, ...], seed: np.ndarray) -> np.ndarray | None:
        r = self.pytracik.ik(self.solver, seed, *prepared)
        return r[1:] if r[0] >= 0 else None

    def fk(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.pytracik.fk(self.solver, np.asarray(q, float)))


class RoboticsToolbox(Solver):
    """The Robotics Toolbox for Python: Levenberg–Marquardt, C++ (ik_LM) or Python (ikine_LM)."""

    def __init__(self, robot: Robot, frame: str, tol: float, urdf: Path, python: bool):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                import roboticstoolbox as rtb
                from spatialmath import SE3
        except ImportError as exc:
            raise PeerUnavailable(f"the Robotics Toolbox needs roboticstoolbox-python: {exc}") from None
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Robot.URDF is deprecated in 1.5 but still the documented way
            self.rtb_robot = rtb.Robot.URDF(str(urdf))
        self.SE3, self.python, self.end = SE3, python, frame
        # residual E = ½ eᵀe: ‖e‖ ≤ tol/2 needs E ≤ ½ (tol/2)²; the end link is
        # passed explicitly (the Panda's default end is panda_hand_tcp, 0.1034 m further)
        self.tol = 0.5 * (tol / 2) ** 2
        self.name = "rtb-ikine_LM" if python else "rtb-ik_LM"
        self.library = f"roboticstoolbox-python {library_version('roboticstoolbox-python')}"

    def prepare(self, target: np.ndarray) -> Any:
        return self.SE3(target, check=False) if self.python else np.array(target)

    def solve(self, prepared: Any, seed: np.ndarray) -> np.ndarray | None:
        if self.python:
            sol = self.rtb_robot.ikine_LM(prepared, end=self.end, q0=seed, tol=self.tol)
        else:
            sol = self.rtb_robot.ik_LM(prepared, end=self.end, q0=seed, tol=self.tol)
        return np.asarray(sol.q, float) if sol.success else None

    def fk(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.rtb_robot.fkine(np.asarray(q, float), end=self.end).A)


class IKPy(Solver):
    """IKPy: scipy least squares on its own forward kinematics."""

    def __init__(self, robot: Robot, frame: str, tol: float, urdf: Path):
        try:
            import ikpy.chain
        except ImportError as exc:
            raise PeerUnavailable(f"ikpy is not installed: {exc}") from None
        root = ET.parse(urdf).getroot()
        parent_joint = {child_link(j): j.get("name") for j in root.iter("joint")}
        if frame not in parent_joint:
            raise PeerUnavailable(f"ikpy: frame {frame!r} is not a child link of a joint in {urdf.name}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # fixed links flagged active in the default mask
            full = ikpy.chain.Chain.from_urdf_file(str(urdf), base_elements=[root_link(urdf)],
                                                   last_link_vector=None)
            names = [link.name for link in full.links]
            # the chain built from the URDF runs on past the frame (to the Panda's tcp)
            end = names.index(parent_joint[frame]) + 1
            links = full.links[:end]
            mask = [getattr(link, "joint_type", "fixed") != "fixed" for link in links]
            self.chain = ikpy.chain.Chain(links, active_links_mask=mask)
        self.active = np.flatnonzero(mask)
        if len(self.active) != robot.nq:
            raise PeerUnavailable(f"ikpy's chain to {frame!r} has {len(self.active)} joints, the model {robot.nq}")
        self.size = len(links)
        self.name, self.library = "ikpy", f"ikpy {library_version('ikpy')}"

    def _full(self, q: np.ndarray) -> np.ndarray:
        full = np.zeros(self.size)
        full[self.active] = q
        return full

    def solve(self, prepared: np.ndarray, seed: np.ndarray) -> np.ndarray | None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            full = self.chain.inverse_kinematics_frame(prepared, initial_position=self._full(seed),
                                                       orientation_mode="all")
        # IKPy returns its last iterate without a convergence flag: verification decides
        return np.asarray(full, float)[self.active]

    def fk(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self.chain.forward_kinematics(self._full(q)))
