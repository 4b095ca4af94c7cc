"""Loading robots: POLYCRANK, example-robot-data models, URDF files, Pinocchio models."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..errors import RobotLoadError, UnknownJointError, UnknownRobotError, URDFError
from .descriptions import BUILTIN_ROBOTS, builtin_joint_map, builtin_urdf_path
from .joint_map import JointMap
from .robot import Robot
from .urdf import build_from_urdf, captured_stderr, default_package_dirs

__all__ = ["known_robot_names", "load_robot"]

_EXAMPLE_NAMES = ("panda", "ur5", "ur10", "kinova", "xarm7", "z1", "talos_arm", "baxter", "tiago")


def known_robot_names() -> list[str]:
    """The built-in robots ('polycrank') and the names example-robot-data can load."""
    names = list(BUILTIN_ROBOTS)
    with contextlib.suppress(ImportError):
        from example_robot_data.robots_loader import ROBOTS

        names += sorted(ROBOTS)
    return names


def _example_names() -> list[str]:
    """A few robot names worth suggesting in an error message."""
    known = set(known_robot_names())
    return [n for n in _EXAMPLE_NAMES if n in known]


def _lock(
    model: Any, visual: Any, collision: Any, lock_joints: Iterable[str], q_ref: np.ndarray, name: str
) -> tuple[Any, Any, Any, np.ndarray]:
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

    loaded = _load_models(spec, package_dirs, visual_model, collision_model)
    q_ref = pin.neutral(loaded.model) if loaded.q_reference is None else loaded.q_reference
    model, visual, collision, q_ref = _lock(loaded.model, loaded.visual, loaded.collision, lock_joints, q_ref,
                                            loaded.name)
    if joint_map is None:
        joint_map = loaded.joint_map if loaded.joint_map is not None else JointMap.identity(model.nv)
    return Robot(
        name=name or loaded.name,
        model=model,
        visual_model=visual,
        collision_model=collision,
        joint_map=joint_map,
        source=loaded.source,
        package_dirs=loaded.package_dirs,
        q_reference=np.array(q_ref, dtype=float),
        locked_joints=tuple(lock_joints),
    )


class _Models(NamedTuple):
    """What a robot specification loads to, before joints are locked."""

    model: Any
    visual: Any
    collision: Any
    name: str
    source: str
    package_dirs: tuple[str, ...] = ()
    q_reference: np.ndarray | None = None
    joint_map: JointMap | None = None


def _load_models(
    spec: Any, package_dirs: Sequence[str | os.PathLike] | None, visual_model: Any, collision_model: Any
) -> _Models:
    import pinocchio as pin
    from pinocchio.robot_wrapper import RobotWrapper

    if isinstance(spec, pin.Model):
        visual = visual_model if visual_model is not None else pin.GeometryModel()
        collision = collision_model if collision_model is not None else pin.GeometryModel()
        return _Models(spec, visual, collision, spec.name or "model", "pinocchio.Model")
    if isinstance(spec, RobotWrapper):
        visual = spec.visual_model if spec.visual_model is not None else pin.GeometryModel()
        collision = spec.collision_model if spec.collision_model is not None else pin.GeometryModel()
        return _Models(spec.model, visual, collision, spec.model.name or "model", "pinocchio.RobotWrapper",
                       q_reference=spec.q0)
    if not isinstance(spec, (str, os.PathLike)):
        raise UnknownRobotError(repr(spec), _example_names())
    text = os.fspath(spec)
    if text.lower() in BUILTIN_ROBOTS:
        name = text.lower()
        path = builtin_urdf_path(name)
        dirs = [str(p) for p in package_dirs] if package_dirs else default_package_dirs(path)
        return _Models(*build_from_urdf(path, dirs), name, str(path), tuple(dirs), joint_map=builtin_joint_map(name))
    if _is_erd_name(text):
        return _load_erd(text)
    if text.lower().endswith((".urdf", ".xml")) or os.sep in text or Path(text).exists():
        path = Path(text).expanduser()
        if not path.exists():
            raise URDFError(text, "file not found")
        dirs = [str(p) for p in package_dirs] if package_dirs else default_package_dirs(path)
        model, visual, collision = build_from_urdf(path, dirs)
        return _Models(model, visual, collision, model.name or path.stem, str(path), tuple(dirs))
    raise UnknownRobotError(text, _example_names())


def _is_erd_name(text: str) -> bool:
    try:
        from example_robot_data.robots_loader import ROBOTS
    except ImportError:  # pragma: no cover - a declared dependency
        return False
    return text in ROBOTS


def _load_erd(text: str) -> _Models:
    from example_robot_data.robots_loader import ROBOTS

    with captured_stderr():
        try:
            loader = ROBOTS[text](verbose=False)
        except Exception as exc:
            raise RobotLoadError(f"example-robot-data could not load {text!r}: {exc}") from None
    wrapper = loader.robot
    model_dir = str(Path(loader.model_path).resolve().parents[1])
    return _Models(wrapper.model, wrapper.visual_model, wrapper.collision_model, text,
                   str(Path(loader.df_path).resolve()), (model_dir,), np.array(wrapper.q0, dtype=float))
