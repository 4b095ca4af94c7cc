r"""A MuJoCo model of an extjac robot, built from its Pinocchio model, and a
computed-torque law on it.

The model is generated as MJCF from the Pinocchio model the controller uses (locked
joints already folded into their parents' inertias): one body per joint, placed at
the joint's placement in its parent, holding the joint (a hinge or a slide along the
joint's axis) and the inertia Pinocchio gives that joint's body (mass, centre of mass,
rotational inertia at the centre of mass, in the joint's frame). Frames become sites.
Nothing visual is carried over: dynamics need only the inertias. The simulated arm
has no contacts, no joint limits, no damping, no friction and no armature, so its
equations of motion are exactly the rigid-body ones,

.. math::  M(q)\,\ddot q + b(q, \dot q) = \tau, \qquad b = C(q, \dot q)\,\dot q + g(q),

with gravity as in the Pinocchio model (−9.81 m/s² along z).

MuJoCo is the ``sim`` extra: it is imported when an arm is built, never by
``import extjac``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._frozen import Frozen
from .._validation import as_point
from ..errors import InvalidValueError, SimulationError, UnknownFrameError
from ..robot import Robot

__all__ = ["INTEGRATORS", "MujocoArm", "computed_torque", "mjcf_of"]

#: MuJoCo's integrators by their MJCF names. RK4 (the default here) integrates the
#: arm's continuous dynamics under a torque held over each step, as a robot's drives do.
INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")


def mujoco_module() -> Any:
    """The ``mujoco`` module.

    Raises:
        SimulationError: MuJoCo is not installed.
    """
    try:
        import mujoco
    except ImportError:
        raise SimulationError("the simulated arm needs MuJoCo: install extjac[sim]") from None
    return mujoco


def _numbers(values: ArrayLike) -> str:
    """Floats as MJCF text that reads back to the same doubles (repr round-trips)."""
    return " ".join(repr(float(v)) for v in np.asarray(values, dtype=float).reshape(-1))


def _place(element: ET.Element, placement: Any) -> None:
    """Set an element's ``pos`` and ``quat`` (w, x, y z) from a Pinocchio SE3."""
    import pinocchio as pin

    x, y, z, w = pin.Quaternion(placement.rotation).coeffs()
    element.set("pos", _numbers(placement.translation))
    element.set("quat", _numbers([w, x, y, z]))


def _joint_axis(model: Any, jid: int) -> tuple[str, np.ndarray]:
    """A 1-dof joint's MuJoCo type and unit axis in its own frame, from its motion
    subspace S (6 × 1, linear over angular): a hinge if S is a pure rotation, a slide
    if it is a pure translation.

    Raises:
        SimulationError: A joint that both turns and slides (helical): MuJoCo has none.
    """
    joint = model.joints[jid]
    data = joint.createData()
    joint.calc(data, np.array([1.0, 0.0]) if joint.nq == 2 else np.zeros(joint.nq))
    s = np.asarray(data.S, dtype=float).reshape(6)
    linear, angular = s[:3], s[3:]
    if np.linalg.norm(linear) == 0.0 and np.linalg.norm(angular) > 0.0:
        return "hinge", angular / np.linalg.norm(angular)
    if np.linalg.norm(angular) == 0.0 and np.linalg.norm(linear) > 0.0:
        return "slide", linear / np.linalg.norm(linear)
    raise SimulationError(f"joint {model.names[jid]!r} ({joint.shortname()}) has no MuJoCo counterpart: "
                          "a simulated arm has revolute and prismatic joints only")


def _body_name(model: Any, jid: int) -> str:
    """The name of the link a joint moves (its first body frame), else the joint's."""
    import pinocchio as pin

    for frame in model.frames:
        if frame.parentJoint == jid and frame.type == pin.FrameType.BODY:
            return str(frame.name)
    return f"{model.names[jid]}_body"


def _add_body(parent: ET.Element, model: Any, jid: int) -> ET.Element:
    """The MJCF body of joint ``jid``: placement, inertia, joint."""
    body = ET.SubElement(parent, "body", name=_body_name(model, jid))
    _place(body, model.jointPlacements[jid])
    inertia = model.inertias[jid]
    i = np.asarray(inertia.inertia, dtype=float)
    ET.SubElement(body, "inertial", pos=_numbers(inertia.lever), mass=repr(float(inertia.mass)),
                  fullinertia=_numbers([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]))
    kind, axis = _joint_axis(model, jid)
    ET.SubElement(body, "joint", name=str(model.names[jid]), type=kind, axis=_numbers(axis), limited="false")
    return body


def mjcf_of(robot: Robot, frames: Sequence[str], timestep: float = 1e-3, integrator: str = "RK4") -> str:
    """The MJCF text of a robot's rigid-body model, with a site at each of ``frames``.

    Args:
        robot: The robot (its Pinocchio model, locked joints already removed).
        frames: Frames to mark with sites of the same names (for their poses).
        timestep: The simulation step (s), above 0.
        integrator: One of :data:`INTEGRATORS`.

    Returns:
        An MJCF document: gravity from the Pinocchio model, contacts disabled, no
        geometry, one hinge or slide per joint (no limits, damping or armature).

    Raises:
        UnknownFrameError: A frame the robot does not have (the message lists them).
        InvalidValueError: A timestep not above 0, or an unknown integrator.
        SimulationError: A joint MuJoCo has no counterpart for.
    """
    if not (isinstance(timestep, (int, float)) and np.isfinite(timestep) and timestep > 0):
        raise InvalidValueError(f"timestep must be a finite number of seconds above 0, got {timestep!r}")
    if integrator not in INTEGRATORS:
        raise InvalidValueError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    model = robot.model
    root = ET.Element("mujoco", model=robot.name)
    ET.SubElement(root, "compiler", angle="radian")
    option = ET.SubElement(root, "option", timestep=repr(float(timestep)), integrator=integrator,
                           gravity=_numbers(model.gravity.linear))
    # no geometry to touch, and a NaN should show, not reset the state
    ET.SubElement(option, "flag", contact="disable", autoreset="disable")
    bodies = {0: ET.SubElement(root, "worldbody")}
    for jid in range(1, model.njoints):
        bodies[jid] = _add_body(bodies[model.parents[jid]], model, jid)
    for name in frames:
        fid = robot.frame_id(name)
        frame = model.frames[fid]
        _place(ET.SubElement(bodies[frame.parentJoint], "site", name=name), frame.placement)
    return ET.tostring(root, encoding="unicode")


class MujocoArm(Frozen):
    """The MuJoCo twin of an extjac robot: its model, one simulation state, and the
    correspondence between Pinocchio's q and MuJoCo's joint positions.

    MuJoCo's joint positions ``qpos`` are angles (rad) and displacements (m), one per
    joint; an unbounded revolute joint, (cos θ, sin θ) in Pinocchio's q, is θ there.

    Args:
        robot: The robot to simulate.
        frames: Frames whose poses the arm reports (default: the robot's tips).
        timestep: The simulation step (s): the controller's tick for a fixed-rate loop.
        integrator: One of :data:`INTEGRATORS`.

    Raises:
        SimulationError: MuJoCo is not installed, a joint has no MuJoCo counterpart,
            or MuJoCo refuses the model (its message).
        UnknownFrameError: A frame the robot does not have.

    Example:
        >>> arm = MujocoArm(extjac.load_robot("panda", tip="panda_hand"))  # doctest: +SKIP
        >>> arm.reset(q)  # doctest: +SKIP
    """

    def __init__(self, robot: Robot, frames: Sequence[str] | None = None, timestep: float = 1e-3,
                 integrator: str = "RK4"):
        mujoco = mujoco_module()
        self.robot = robot
        self.frames = tuple(robot.tips if frames is None else frames)
        self.mjcf = mjcf_of(robot, self.frames, timestep, integrator)
        try:
            self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        except ValueError as exc:
            raise SimulationError(f"MuJoCo refuses the model of {robot.name}: {str(exc).strip()}") from None
        self.data = mujoco.MjData(self.model)
        pin_model = robot.model
        # MuJoCo numbers its joints depth-first through the MJCF; keep Pinocchio's order apart
        dofs = [int(self.model.jnt_dofadr[mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT,
                                                            str(pin_model.names[j]))])
                for j in range(1, pin_model.njoints)]
        v_index = robot.q_layout[1]
        self.dof_index = np.empty(robot.nx, dtype=int)
        self.dof_index[v_index] = dofs
        self.dof_index.setflags(write=False)
        self._freeze()

    @property
    def timestep(self) -> float:
        """The simulation step (s)."""
        return float(self.model.opt.timestep)

    def qpos_of(self, q: ArrayLike) -> np.ndarray:
        """MuJoCo's joint positions (MuJoCo's order) at Pinocchio's configuration q (nq,)."""
        q = as_point(q, self.robot.nq, "q")
        q_index, v_index, unbounded = self.robot.q_layout
        angles = q[q_index].copy()
        angles[unbounded] = np.arctan2(q[q_index[unbounded] + 1], q[q_index[unbounded]])  # (cos θ, sin θ) → θ
        qpos = np.empty(self.robot.nx)
        qpos[self.dof_index[v_index]] = angles
        return qpos

    def joint_positions(self) -> np.ndarray:
        """The simulated joint positions (rad, m) in Pinocchio's joint order, shape (n,)."""
        return np.array(self.data.qpos[self.dof_index], dtype=float)

    def reset(self, q: ArrayLike, dq: ArrayLike | None = None) -> None:
        """Put the arm at Pinocchio's q with joint velocities dq (rad/s, m/s, in
        Pinocchio's order; default at rest), time 0, no applied forces, and compute
        everything MuJoCo derives from that state (``mj_forward``)."""
        mujoco = mujoco_module()
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.qpos_of(q)
        if dq is not None:
            self.data.qvel[self.dof_index] = as_point(dq, self.robot.nx, "dq")
        mujoco.mj_forward(self.model, self.data)

    def dynamics(self) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's M(q) (mj_fullM) and bias forces b(q, q̇) = C q̇ + g (qfrc_bias) at the
        current state, in Pinocchio's joint order: shapes (n, n) and (n,)."""
        mujoco = mujoco_module()
        mujoco.mj_forward(self.model, self.data)
        full = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, full)
        d = self.dof_index
        return full[np.ix_(d, d)], np.array(self.data.qfrc_bias[d], dtype=float)

    def frame_pose(self, frame: str) -> tuple[np.ndarray, np.ndarray]:
        """A frame's position (m, (3,)) and rotation ((3, 3)) in the world at the current state.

        Raises:
            UnknownFrameError: ``frame`` is not one of the arm's :attr:`frames`.
        """
        if frame not in self.frames:
            raise UnknownFrameError(frame, self.frames, self.robot.name)
        mujoco = mujoco_module()
        mujoco.mj_kinematics(self.model, self.data)
        site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, frame)
        return np.array(self.data.site_xpos[site]), np.array(self.data.site_xmat[site]).reshape(3, 3)

    def __repr__(self) -> str:
        return f"MujocoArm({self.robot.name!r}, nv={self.model.nv}, timestep={self.timestep:g} s)"


def _gain(value: ArrayLike, nv: int, name: str) -> np.ndarray:
    """A gain as one value per joint: a number or nv numbers, finite and at least 0."""
    gain = np.broadcast_to(np.asarray(value, dtype=float), (nv,)) if np.ndim(value) == 0 else as_point(value, nv, name)
    if not np.all(np.isfinite(gain) & (gain >= 0)):
        raise InvalidValueError(f"{name} must be finite and at least 0 (one number or {nv}), got {value!r}")
    return gain


def computed_torque(model: Any, data: Any, q_d: ArrayLike, dq_d: ArrayLike, ddq_d: ArrayLike,
                    kp: ArrayLike, kd: ArrayLike) -> np.ndarray:
    r"""The computed-torque law on MuJoCo's own dynamics at the state in ``data``:

    .. math::  \tau = M(q)\,\bigl(\ddot q_d + K_p (q_d - q) + K_d (\dot q_d - \dot q)\bigr) + b(q, \dot q).

    With the model exact, the joint error e = q_d − q then obeys
    ë + K_d ė + K_p e = 0: critically damped for K_d = 2√K_p (kp = 400 s⁻², kd = 40 s⁻¹:
    a time constant of 50 ms).

    Args:
        model: The ``mujoco.MjModel``.
        data: Its ``mujoco.MjData``; MuJoCo's position and velocity stages are run at
            its (qpos, qvel) here, so M and b are those of the current state.
        q_d: Desired joint positions (rad, m), in MuJoCo's order, shape (nv,).
        dq_d: Desired joint velocities (rad/s, m/s), shape (nv,).
        ddq_d: Desired joint accelerations (rad/s², m/s²), shape (nv,).
        kp: Position gain K_p (s⁻²), a number or one per joint.
        kd: Velocity gain K_d (s⁻¹), a number or one per joint.

    Returns:
        The joint torques and forces τ (N·m, N), shape (nv,), to apply through
        ``data.qfrc_applied`` (or motor actuators of unit gear).

    Raises:
        ShapeError: A desired vector or a gain of another size than nv.
        InvalidValueError: A gain negative or not finite.
    """
    mujoco = mujoco_module()
    nv = int(model.nv)
    mujoco.mj_fwdPosition(model, data)
    mujoco.mj_fwdVelocity(model, data)
    wanted = (as_point(ddq_d, nv, "ddq_d") + _gain(kp, nv, "kp") * (as_point(q_d, nv, "q_d") - data.qpos)
              + _gain(kd, nv, "kd") * (as_point(dq_d, nv, "dq_d") - data.qvel))
    tau = np.empty(nv)
    mujoco.mj_mulM(model, data, tau, wanted)
    return tau + data.qfrc_bias
