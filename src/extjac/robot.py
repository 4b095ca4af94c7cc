r"""Loading robots: POLYCRANK, example-robot-data models, URDF files, Pinocchio models.

A :class:`Robot` holds a Pinocchio model with its visual and collision models and a
:class:`JointMap` from Pinocchio's joint coordinates to the coordinates ``x`` the
algorithms work in:

.. math::  x = T\, v(q) + c,

where :math:`v(q)` is the displacement of ``q`` from the model's neutral
configuration (``pinocchio.difference``; for revolute and prismatic joints simply
``q``, for unbounded revolute joints the angle). ``T`` is the identity unless the
robot's description says otherwise; for POLYCRANK it is the paper's absolute-angle
map :data:`extjac.polycrank.T`.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import polycrank as _pc
from ._validation import as_points, check_finite
from .errors import (
    InvalidValueError,
    RobotLoadError,
    ShapeError,
    UnknownFrameError,
    UnknownJointError,
    UnknownRobotError,
    UnsupportedJointError,
    URDFError,
)

__all__ = ["JointMap", "Robot", "load_robot", "polycrank_urdf_path", "known_robot_names"]


@dataclass(frozen=True, eq=False)
class JointMap:
    """The affine map x = T v + c between Pinocchio's joint displacements v and x.

    Attributes:
        matrix: T, shape (n, n), invertible.
        offset: c, shape (n,).
    """

    matrix: np.ndarray
    offset: np.ndarray
    _inverse: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        T = np.array(self.matrix, dtype=float)
        if T.ndim != 2 or T.shape[0] != T.shape[1]:
            raise ShapeError("JointMap matrix", "a square matrix", T.shape)
        c = np.array(self.offset, dtype=float).reshape(-1)
        if c.shape != (T.shape[0],):
            raise ShapeError("JointMap offset", f"{T.shape[0]} values", c.shape)
        check_finite(T, "JointMap matrix")
        check_finite(c, "JointMap offset")
        cond = np.linalg.cond(T)
        if not np.isfinite(cond) or cond > 1e12:
            raise RobotLoadError(f"JointMap matrix is singular (condition number {cond:.3g})")
        for name, value in (("matrix", T), ("offset", c), ("_inverse", np.linalg.inv(T))):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @classmethod
    def identity(cls, n: int) -> JointMap:
        """The identity map x = v on n coordinates."""
        return cls(np.eye(n), np.zeros(n))

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return self.matrix.shape[0]

    @property
    def is_identity(self) -> bool:
        """Whether x = v exactly."""
        return bool(np.array_equal(self.matrix, np.eye(self.n)) and not np.any(self.offset))

    @property
    def inverse_matrix(self) -> np.ndarray:
        """T⁻¹, so that dv = T⁻¹ dx and J_x = J_v T⁻¹."""
        return self._inverse

    def to_x(self, v: np.ndarray) -> np.ndarray:
        """x = T v + c for v of shape (..., n)."""
        return v @ self.matrix.T + self.offset

    def to_v(self, x: np.ndarray) -> np.ndarray:
        """v = T⁻¹ (x − c) for x of shape (..., n)."""
        return (x - self.offset) @ self._inverse.T


@dataclass(frozen=True, eq=False)
class Robot:
    """A fixed-base robot: Pinocchio models and the joint-coordinate map.

    Attributes:
        name: A short name ("polycrank", "panda", or the URDF's robot name).
        model: The Pinocchio model (locked joints already removed).
        visual_model: Pinocchio geometry model for display.
        collision_model: Pinocchio geometry model for collisions.
        joint_map: x = T v(q) + c.
        source: Where the model came from (a URDF path, or a description).
        package_dirs: Directories searched for ``package://`` resources.
        q_reference: A reference configuration (SRDF posture or neutral), shape (nq,).
        locked_joints: Names of the joints locked when loading.
    """

    name: str
    model: Any
    visual_model: Any
    collision_model: Any
    joint_map: JointMap
    source: str = ""
    package_dirs: tuple[str, ...] = ()
    q_reference: np.ndarray | None = None
    locked_joints: tuple[str, ...] = ()
    _q_index: np.ndarray = field(init=False, repr=False)
    _v_index: np.ndarray = field(init=False, repr=False)
    _unbounded: np.ndarray = field(init=False, repr=False)
    _neutral: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        import pinocchio as pin

        model = self.model
        q_index, v_index, unbounded = [], [], []
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            if joint.nv != 1 or joint.nq not in (1, 2):
                raise UnsupportedJointError(model.names[jid], joint.shortname())
            q_index.append(joint.idx_q)
            v_index.append(joint.idx_v)
            unbounded.append(joint.nq == 2)
        if self.joint_map.n != model.nv:
            raise ShapeError(
                "JointMap", f"{model.nv} coordinates (the model's velocity dimension)", (self.joint_map.n,)
            )
        neutral = pin.neutral(model)
        q_ref = neutral if self.q_reference is None else np.asarray(self.q_reference, float)
        for name, value in (
            ("_q_index", np.array(q_index, dtype=int)),
            ("_v_index", np.array(v_index, dtype=int)),
            ("_unbounded", np.array(unbounded, dtype=bool)),
            ("_neutral", neutral),
            ("q_reference", q_ref),
        ):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ sizes and names
    @property
    def nx(self) -> int:
        """Dimension n of the joint coordinates x (= the model's nv)."""
        return self.model.nv

    @property
    def nq(self) -> int:
        """Dimension of Pinocchio's configuration vector."""
        return self.model.nq

    @property
    def joint_names(self) -> list[str]:
        """Names of the joints, in the order of the coordinates x."""
        order = np.argsort(self._v_index)
        names = [self.model.names[j] for j in range(1, self.model.njoints)]
        return [names[i] for i in order]

    @property
    def frame_names(self) -> list[str]:
        """Names of all the model's frames."""
        return [f.name for f in self.model.frames]

    @property
    def default_frame(self) -> str:
        """The frame used when none is given: ``tool`` if it exists, else the last frame."""
        names = self.frame_names
        return "tool" if "tool" in names else names[-1]

    def frame_id(self, frame: str) -> int:
        """Pinocchio id of a frame, or :class:`UnknownFrameError` listing the frames."""
        if not isinstance(frame, str) or not self.model.existFrame(frame):
            raise UnknownFrameError(str(frame), self.frame_names, self.name)
        return self.model.getFrameId(frame)

    @property
    def x_reference(self) -> np.ndarray:
        """The reference configuration in x coordinates."""
        return self.x_from_q(self.q_reference)

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower joint limits in Pinocchio's v coordinates (−inf for unbounded joints)."""
        return self._v_limits(self.model.lowerPositionLimit, -np.inf)

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper joint limits in Pinocchio's v coordinates (+inf for unbounded joints)."""
        return self._v_limits(self.model.upperPositionLimit, np.inf)

    def _v_limits(self, q_limits: np.ndarray, unbounded_value: float) -> np.ndarray:
        lim = np.full(self.nx, unbounded_value)
        bounded = ~self._unbounded
        lim[self._v_index[bounded]] = np.asarray(q_limits)[self._q_index[bounded]] - self._neutral[
            self._q_index[bounded]
        ]
        return lim

    # -------------------------------------------------------------- coordinate changes
    def q_from_x(self, x: ArrayLike) -> np.ndarray:
        """Pinocchio configurations q for joint coordinates x.

        Args:
            x: Shape (n,) or (N, n).

        Returns:
            Shape (nq,) or (N, nq).
        """
        pts, single = as_points(x, self.nx, "x")
        v = self.joint_map.to_v(pts)
        q = np.repeat(self._neutral[None, :], pts.shape[0], axis=0)
        vi, qi, ub = self._v_index, self._q_index, self._unbounded
        q[:, qi[~ub]] += v[:, vi[~ub]]
        q[:, qi[ub]] = np.cos(v[:, vi[ub]])
        q[:, qi[ub] + 1] = np.sin(v[:, vi[ub]])
        return q[0] if single else q

    def x_from_q(self, q: ArrayLike) -> np.ndarray:
        """Joint coordinates x of Pinocchio configurations q, shape (nq,) or (N, nq)."""
        pts, single = as_points(q, self.nq, "q")
        v = np.empty((pts.shape[0], self.nx))
        vi, qi, ub = self._v_index, self._q_index, self._unbounded
        v[:, vi[~ub]] = pts[:, qi[~ub]] - self._neutral[qi[~ub]]
        v[:, vi[ub]] = np.arctan2(pts[:, qi[ub] + 1], pts[:, qi[ub]])
        x = self.joint_map.to_x(v)
        return x[0] if single else x

    def check_limits(self, x: ArrayLike, name: str = "x", tol: float = 1e-9) -> None:
        """Raise :class:`InvalidValueError` if x is outside the joint limits, naming the joint."""
        pts, _ = as_points(x, self.nx, name)
        v = self.joint_map.to_v(pts)
        lo, hi = self.lower_limits, self.upper_limits
        names = self.joint_names
        for row in v:
            for j in range(self.nx):
                if row[j] < lo[j] - tol or row[j] > hi[j] + tol:
                    side, bound = ("below its lower", lo[j]) if row[j] < lo[j] else ("above its upper", hi[j])
                    raise InvalidValueError(
                        f"{name} is outside the joint limits: joint {names[j]!r} would be {row[j]:.6g}, "
                        f"{side} limit {bound:.6g} by {abs(row[j] - bound):.3g}"
                    )

    def __repr__(self) -> str:
        return f"Robot(name={self.name!r}, nx={self.nx}, source={self.source!r})"


# ---------------------------------------------------------------------------- loading
def polycrank_urdf_path() -> Path:
    """Path of ``polycrank.urdf``, in an installed copy or in a source checkout."""
    candidates = []
    with contextlib.suppress(ModuleNotFoundError, FileNotFoundError, NotADirectoryError):
        candidates.append(
            Path(str(resources.files("extjac") / "descriptions" / "polycrank_description"))
        )
    # An editable install or a source checkout: the description beside src/.
    candidates.append(Path(__file__).resolve().parents[2] / "polycrank_description")
    for root in candidates:
        path = root / "urdf" / "polycrank.urdf"
        if path.is_file():
            return path
    raise RobotLoadError(
        "polycrank.urdf not found in "
        + ", ".join(str(c) for c in candidates)
        + ": reinstall extjac"
    )


_EXAMPLE_NAMES = ("panda", "ur5", "ur10", "kinova", "xarm7", "z1", "talos_arm", "baxter", "tiago")


def known_robot_names() -> list[str]:
    """'polycrank' and the names example-robot-data can load."""
    names = ["polycrank"]
    with contextlib.suppress(ImportError):
        from example_robot_data.robots_loader import ROBOTS

        names += sorted(ROBOTS)
    return names


def _example_names() -> list[str]:
    """A few robot names worth suggesting in an error message."""
    known = set(known_robot_names())
    return [n for n in _EXAMPLE_NAMES if n in known]


@contextlib.contextmanager
def _captured_stderr():
    """Capture what C++ code writes to file descriptor 2 (urdfdom's error messages)."""
    sink = {"text": ""}
    try:
        saved = os.dup(2)
    except OSError:  # no usable stderr: nothing to capture
        yield sink
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield sink
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            sink["text"] = tmp.read().decode(errors="replace")


def _check_urdf_xml(path: Path) -> None:
    """Structural checks with clear messages before handing the file to Pinocchio."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise URDFError(str(path), f"malformed XML: {exc}") from None
    except OSError as exc:
        raise URDFError(str(path), exc.strerror or str(exc)) from None
    if root.tag != "robot":
        raise URDFError(str(path), f"root element is <{root.tag}>, expected <robot>")
    links = {el.get("name") for el in root.findall("link")}
    if not links:
        raise URDFError(str(path), "no <link> elements")
    for j in root.findall("joint"):
        for role in ("parent", "child"):
            el = j.find(role)
            ref = None if el is None else el.get("link")
            if ref is None:
                raise URDFError(str(path), f"joint {j.get('name')!r} has no <{role} link=...>")
            if ref not in links:
                raise URDFError(
                    str(path), f"joint {j.get('name')!r} refers to {role} link {ref!r}, which is not defined"
                )


def _default_package_dirs(path: Path) -> list[str]:
    """The URDF's folder and its two parents: where ``package://NAME/...`` usually resolves."""
    dirs = []
    for parent in list(path.resolve().parents)[:3]:
        dirs.append(str(parent))
    return dirs


def _build_from_urdf(path: Path, package_dirs: Sequence[str]):
    import pinocchio as pin

    if not path.is_file():
        raise URDFError(str(path), "file not found" if not path.exists() else "not a file")
    _check_urdf_xml(path)
    with _captured_stderr() as err:
        try:
            model, collision, visual = pin.buildModelsFromUrdf(str(path), package_dirs=list(package_dirs))
        except Exception as exc:  # Pinocchio raises ValueError / RuntimeError here
            failure = exc
        else:
            failure = None
    if failure is not None:
        detail = err["text"].strip().splitlines()
        detail = [d.strip() for d in detail if d.strip() and not d.strip().startswith("at line")]
        reason = str(failure).rstrip(".")
        if detail:
            reason = f"{reason} ({'; '.join(detail)})"
        if "could not be found" in reason and "package://" in reason:
            reason += f"; searched package directories: {', '.join(package_dirs)}"
        raise URDFError(str(path), reason) from None
    return model, visual, collision


def _lock(model, visual, collision, lock_joints: Iterable[str], q_ref, name: str):
    """Remove ``lock_joints`` from the models, fixed at their value in ``q_ref``."""
    import pinocchio as pin

    lock = list(lock_joints)
    if not lock:
        return model, visual, collision, q_ref
    ids = []
    joints = [model.names[j] for j in range(1, model.njoints)]
    for j in lock:
        if not model.existJointName(j):
            raise UnknownJointError(j, joints, name)
        ids.append(model.getJointId(j))
    keep_q = np.ones(model.nq, dtype=bool)
    for jid in ids:
        jm = model.joints[jid]
        keep_q[jm.idx_q : jm.idx_q + jm.nq] = False
    reduced, (visual_r, collision_r) = pin.buildReducedModel(model, [visual, collision], ids, q_ref)
    return reduced, visual_r, collision_r, np.asarray(q_ref)[keep_q]


def load_robot(
    spec: Any,
    *,
    lock_joints: Iterable[str] = (),
    package_dirs: Sequence[str | os.PathLike] | None = None,
    joint_map: JointMap | None = None,
    visual_model: Any = None,
    collision_model: Any = None,
    name: str | None = None,
) -> Robot:
    """Load a robot.

    Args:
        spec: One of

            * ``"polycrank"``: the paper's POLYCRANK, with x the absolute joint angles;
            * an example-robot-data name such as ``"panda"`` or ``"ur5"``;
            * the path of a URDF file;
            * a ``pinocchio.Model`` (give its geometry models as keyword arguments) or
              a ``pinocchio.RobotWrapper``.
        lock_joints: Joint names to remove from the model, fixed at the reference
            configuration (e.g. Panda's ``panda_finger_joint1``, ``panda_finger_joint2``).
        package_dirs: Directories for ``package://`` URIs of a URDF (default: the
            URDF's folder and its two parents).
        joint_map: x = T v(q) + c; default identity, POLYCRANK's absolute angles for
            ``"polycrank"``.
        visual_model, collision_model: Geometry models accompanying a ``pinocchio.Model``.
        name: Name to give the robot (default: derived from ``spec``).

    Returns:
        The :class:`Robot`.

    Raises:
        UnknownRobotError: ``spec`` is not a known name nor an existing file.
        URDFError: The URDF is missing, malformed, or refers to missing meshes.
        UnknownJointError: A joint to lock is not in the model.
        UnsupportedJointError: The model has a multi-dof joint (e.g. a free flyer).
    """
    import pinocchio as pin

    source = ""
    dirs: list[str] = []
    q_ref = None
    default_map = None
    if isinstance(spec, pin.Model):
        model = spec
        visual = visual_model if visual_model is not None else pin.GeometryModel()
        collision = collision_model if collision_model is not None else pin.GeometryModel()
        robot_name = name or model.name or "model"
        source = "pinocchio.Model"
    elif hasattr(spec, "model") and isinstance(spec.model, pin.Model):
        model = spec.model
        visual = getattr(spec, "visual_model", None) or pin.GeometryModel()
        collision = getattr(spec, "collision_model", None) or pin.GeometryModel()
        q_ref = getattr(spec, "q0", None)
        robot_name = name or model.name or "model"
        source = "pinocchio.RobotWrapper"
    elif isinstance(spec, (str, os.PathLike)):
        text = os.fspath(spec)
        if text.lower() == "polycrank":
            path = polycrank_urdf_path()
            dirs = [str(p) for p in package_dirs] if package_dirs else _default_package_dirs(path)
            model, visual, collision = _build_from_urdf(path, dirs)
            robot_name, source = "polycrank", str(path)
            default_map = JointMap(_pc.T, np.zeros(_pc.N_JOINTS))
        elif _is_erd_name(text):
            model, visual, collision, q_ref, source, dirs = _load_erd(text)
            robot_name = text
        elif text.lower().endswith((".urdf", ".xml")) or os.sep in text or Path(text).exists():
            path = Path(text).expanduser()
            if not path.exists():
                raise URDFError(text, "file not found")
            dirs = [str(p) for p in package_dirs] if package_dirs else _default_package_dirs(path)
            model, visual, collision = _build_from_urdf(path, dirs)
            robot_name, source = model.name or path.stem, str(path)
        else:
            raise UnknownRobotError(text, _example_names())
    else:
        raise UnknownRobotError(repr(spec), _example_names())

    if q_ref is None:
        q_ref = pin.neutral(model)
    model, visual, collision, q_ref = _lock(model, visual, collision, lock_joints, q_ref, robot_name)
    if joint_map is None:
        joint_map = default_map if default_map is not None else JointMap.identity(model.nv)
    return Robot(
        name=name or robot_name,
        model=model,
        visual_model=visual,
        collision_model=collision,
        joint_map=joint_map,
        source=source,
        package_dirs=tuple(dirs),
        q_reference=np.array(q_ref, dtype=float),
        locked_joints=tuple(lock_joints),
    )


def _is_erd_name(text: str) -> bool:
    try:
        from example_robot_data.robots_loader import ROBOTS
    except ImportError:  # pragma: no cover - a declared dependency
        return False
    return text in ROBOTS


def _load_erd(text: str):
    from example_robot_data.robots_loader import ROBOTS

    with _captured_stderr():
        try:
            loader = ROBOTS[text](verbose=False)
        except Exception as exc:
            raise RobotLoadError(f"example-robot-data could not load {text!r}: {exc}") from None
    wrapper = loader.robot
    model_dir = str(Path(loader.model_path).resolve().parents[1])
    return (
        wrapper.model,
        wrapper.visual_model,
        wrapper.collision_model,
        np.array(wrapper.q0, dtype=float),
        str(Path(loader.df_path).resolve()),
        [model_dir],
    )
