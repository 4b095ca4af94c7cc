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

import contextlib
import os
import warnings
import xml.etree.ElementTree as ET
from abc import ABC, abstractmethod
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import backend
from ..errors import ExtjacError
from ..regulation import RegulateOptions, regulate
from ..robot import Robot

if TYPE_CHECKING:
    from ..augmenters import Augmenter

__all__ = [
    "EXTJAC_NAMES",
    "PEER_NAMES",
    "PeerUnavailable",
    "Solver",
    "check_forward_kinematics",
    "kinematic_urdf",
    "make_solver",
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


@contextlib.contextmanager
def _quiet_fds() -> Iterator[None]:
    """Silence what C++ code prints on file descriptors 1 and 2 (e.g. KDL's parser)."""
    saved = [os.dup(1), os.dup(2)]
    with open(os.devnull, "w") as null:
        try:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def kinematic_urdf(robot: Robot, directory: str | os.PathLike) -> Path:
    """A copy of the robot's URDF without visual and collision elements.

    The peers need no meshes, and some (the Robotics Toolbox's xacro step) fail on
    ``package://`` references they cannot resolve; the kinematics are untouched.
    """
    source = Path(robot.source)
    if not source.is_file():
        raise PeerUnavailable(f"robot {robot.name!r} has no URDF file to give the peers (source {robot.source!r})")
    tree = ET.parse(source)
    for link in tree.getroot().iter("link"):
        for tag in ("visual", "collision"):
            for element in link.findall(tag):
                link.remove(element)
    out = Path(directory) / f"{robot.name}_kinematics.urdf"
    tree.write(out)
    return out


def _root_link(urdf: Path) -> str:
    root = ET.parse(urdf).getroot()
    links = {link.get("name", "") for link in root.iter("link")}
    children = {_child_link(joint) for joint in root.iter("joint")}
    roots = sorted(links - children)
    return roots[0]


def _child_link(joint: ET.Element) -> str:
    """The name of a URDF joint's child link."""
    child = joint.find("child")
    if child is None:
        raise PeerUnavailable(f"joint {joint.get('name')!r} of the URDF has no <child> element")
    return child.get("link", "")


def _version(module: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(module)
    except PackageNotFoundError:
        return "?"


# ---------------------------------------------------------------------- extjac
class ExtjacSolver(Solver):
    """extjac's discrete algorithm (Eq. 3, Δθ = γ = 1) in the log chart, via :func:`regulate`,
    with the backend in use (``python=False``) or the Python reference."""

    def __init__(
        self, robot: Robot, frame: str, tol: float, augmenter: Augmenter | None = None, max_iterations: int = 100,
        python: bool = False,
    ):
        from ..inverses import ExtendedJacobian, PseudoInverse
        from ..task_maps import FrameTaskMap

        self.robot = robot
        self.task = FrameTaskMap(robot, frame, "log")
        self.inverse = PseudoInverse() if augmenter is None else ExtendedJacobian(augmenter)
        self.name = ("extjac-pinv" if augmenter is None else "extjac-fitted") + ("-python" if python else "")
        self.library = f"extjac {_version('extjac')} ({'Python' if python else backend.active()})"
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


# ------------------------------------------------------------------ Pinocchio CLIK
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


# ----------------------------------------------------------------------- TRAC-IK
class TracIK(Solver):
    """TRAC-IK through pytracik: KDL's Newton and an SQP run concurrently, with restarts."""

    def __init__(self, robot: Robot, frame: str, tol: float, urdf: Path, timeout: float = 0.005):
        try:
            import pytracik
        except ImportError as exc:
            raise PeerUnavailable(f"trac-ik needs pytracik: {exc}") from None
        self.pytracik = pytracik
        with _quiet_fds():  # KDL's parser prints a warning about the root link's inertia
            self.solver = pytracik.TRAC_IK(_root_link(urdf), frame, urdf.read_text(), timeout, tol / 2,
                                           pytracik.SolveType.Speed)
        n = pytracik.get_num_joints(self.solver)
        if n != robot.nq:
            raise PeerUnavailable(f"trac-ik's chain to {frame!r} has {n} joints, the model {robot.nq}")
        # pytracik 0.0.3 reads the limits as [0, 0] (its parser drops <safety_controller>):
        # set the model's own
        pytracik.set_joint_limits(self.solver, list(robot.model.lowerPositionLimit),
                                  list(robot.model.upperPositionLimit))
        self.name, self.library = "trac-ik", f"pytracik {_version('pytracik')}"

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


# ------------------------------------------------------------------ Robotics Toolbox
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
        self.library = f"roboticstoolbox-python {_version('roboticstoolbox-python')}"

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


# --------------------------------------------------------------------------- pink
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
        self.name, self.library = "pink", f"pin-pink {_version('pin-pink')} + daqp {_version('daqp')}"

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


# --------------------------------------------------------------------------- IKPy
class IKPy(Solver):
    """IKPy: scipy least squares on its own forward kinematics."""

    def __init__(self, robot: Robot, frame: str, tol: float, urdf: Path):
        try:
            import ikpy.chain
        except ImportError as exc:
            raise PeerUnavailable(f"ikpy is not installed: {exc}") from None
        root = ET.parse(urdf).getroot()
        parent_joint = {_child_link(j): j.get("name") for j in root.iter("joint")}
        if frame not in parent_joint:
            raise PeerUnavailable(f"ikpy: frame {frame!r} is not a child link of a joint in {urdf.name}")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # fixed links flagged active in the default mask
            full = ikpy.chain.Chain.from_urdf_file(str(urdf), base_elements=[_root_link(urdf)],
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
        self.name, self.library = "ikpy", f"ikpy {_version('ikpy')}"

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


def make_solver(name: str, robot: Robot, frame: str, tol: float, workdir: str | os.PathLike,
                augmenter: Augmenter | None = None) -> Solver:
    """Build one solver by name (see :data:`EXTJAC_NAMES` and :data:`PEER_NAMES`).

    Raises:
        PeerUnavailable: Its library is missing or cannot model this robot frame.
        InvalidValueError: Unknown name, or ``extjac-fitted`` without an augmenter.
    """
    from ..errors import InvalidValueError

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

