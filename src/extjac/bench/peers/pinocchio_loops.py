"""The peers on Pinocchio: the CLIK loop of Pinocchio's inverse-kinematics example (and
the same loop with Newton's step), and pink's differential IK as a QP."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...robot import Robot
from .base import PeerUnavailable, Solver, library_version

__all__ = ["Pink", "PinocchioCLIK"]


class PinocchioCLIK(Solver):
    """The damped least-squares loop of Pinocchio's inverse-kinematics example."""

    def __init__(self, robot: Robot, frame: str, tol: float, dt: float, name: str, max_iterations: int = 1000):
        import pinocchio as pin

        self.pin, self.model = pin, robot.model
        self.data = robot.model.createData()
        self.fid = robot.frame_id(frame)
        self.eps, self.dt, self.damp, self.max_iterations = tol / 2, dt, 1e-12, max_iterations
        self.name, self.library = name, f"pin {pin.__version__}"

    def prepare(self, target: np.ndarray) -> Any:
        return self.pin.SE3(target[:3, :3].copy(), target[:3, 3].copy())

    def solve(self, oMdes: Any, seed: np.ndarray) -> np.ndarray | None:
        pin, model, data, fid = self.pin, self.model, self.data, self.fid
        q = seed.copy()
        eye = np.eye(6)
        for _ in range(self.max_iterations):
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacement(model, data, fid)
            iMd = data.oMf[fid].actInv(oMdes)
            err = pin.log6(iMd).vector
            if np.linalg.norm(err) < self.eps:
                return q
            J = pin.computeFrameJacobian(model, data, q, fid)
            J = -np.dot(pin.Jlog6(iMd.inverse()), J)
            v = -J.T.dot(np.linalg.solve(J.dot(J.T) + self.damp * eye, err))
            q = pin.integrate(model, q, v * self.dt)
        return None

    def fk(self, q: np.ndarray) -> np.ndarray:
        self.pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.fid].homogeneous


class Pink(Solver):
    """pink: differential IK as a QP (daqp), integrated with dt = 1 until converged."""

    def __init__(self, robot: Robot, frame: str, tol: float, max_iterations: int = 100):
        try:
            import pink
            from pink.tasks import FrameTask
        except ImportError as exc:
            raise PeerUnavailable(f"pink needs pin-pink and qpsolvers[daqp]: {exc}") from None
        self.pink, self.model = pink, robot.model
        self.data = robot.model.createData()
        self.task = FrameTask(frame, position_cost=1.0, orientation_cost=1.0)
        self.fid = robot.frame_id(frame)
        self.eps, self.max_iterations = tol / 2, max_iterations
        self.name, self.library = "pink", f"pin-pink {library_version('pin-pink')} + daqp {library_version('daqp')}"

    def prepare(self, target: np.ndarray) -> Any:
        import pinocchio as pin

        return pin.SE3(target[:3, :3].copy(), target[:3, 3].copy())

    def solve(self, prepared: Any, seed: np.ndarray) -> np.ndarray | None:
        pink = self.pink
        configuration = pink.Configuration(self.model, self.data, seed.copy())
        self.task.set_target(prepared)
        for _ in range(self.max_iterations):
            if np.linalg.norm(self.task.compute_error(configuration)) <= self.eps:
                return configuration.q.copy()
            velocity = pink.solve_ik(configuration, [self.task], 1.0, solver="daqp")
            configuration.integrate_inplace(velocity, 1.0)
        return None

    def fk(self, q: np.ndarray) -> np.ndarray:
        import pinocchio as pin

        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.fid].homogeneous
