"""Loading robots: POLYCRANK, example-robot-data models, URDF files, Pinocchio models.

:func:`load_robot` can cut a robot down to the chain that moves one frame
(``tip="FRAME"``: Baxter's left arm, TIAGo's arm) and lock joints; it loads the
kinematics of a URDF even when its meshes cannot be found (with a warning).
"""

from __future__ import annotations

import contextlib
import difflib
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._validation import name_list
from ..errors import (
    InvalidValueError,
    RobotLoadError,
    UnknownFrameError,
    UnknownRobotError,
    URDFError,
)
from .descriptions import BUILTIN_ROBOTS, builtin_joint_map, builtin_urdf_path
from .floating import base_joints_to_fix
from .joint_map import JointMap
from .locking import locked_models
from .robot import Robot, find_frame
from .urdf import build_from_urdf, captured_stderr, package_search_dirs

__all__ = [
    "chain_joints",
    "close_robot_names",
    "frame_list",
    "frame_names",
    "keep_moving_joints",
    "known_robot_names",
    "load_robot",
    "moving_joints",
]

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


def close_robot_names(spec: str, limit: int = 3) -> list[str]:
    """The known robot names closest to ``spec`` (difflib, case-insensitive), best first.

    Args:
        spec: A robot name that is not known (e.g. ``"xarm"``).
        limit: At most this many names.

    Returns:
        E.g. ``["xarm7"]`` for ``"xarm"``; empty when nothing is close.
    """
    known = known_robot_names()
    by_lower = {n.lower(): n for n in known}
    return [by_lower[n] for n in difflib.get_close_matches(spec.lower(), list(by_lower), n=limit, cutoff=0.6)]


def chain_joints(model: Any, frame: str, robot: str = "") -> list[str]:
    """Names of the joints that move a frame: from the base to the frame's parent joint.

    Args:
        model: A ``pinocchio.Model``.
        frame: The frame's name (a link's frame is preferred over a joint's of the same
            name, as in :meth:`Robot.frame_id`).
        robot: The robot's name, for messages.

    Returns:
        The joint names, base first.

    Raises:
        UnknownFrameError: No frame has that name (the message lists the frames).
        RobotLoadError: The frame is fixed to the base (no joint moves it).
    """
    fid = find_frame(model, frame)
    if fid is None:
        raise UnknownFrameError(frame, [f.name for f in model.frames], robot)
    chain = []
    jid = model.frames[fid].parentJoint
    while jid > 0:
        chain.append(str(model.names[jid]))
        jid = model.parents[jid]
    if not chain:
        raise RobotLoadError(f"tip frame {frame!r} of {robot!r} is fixed to the base: no joint moves it")
    return chain[::-1]


def frame_list(frames: object, name: str = "frames") -> tuple[str, ...]:
    """A list of distinct frame names, as a non-empty tuple.

    Raises:
        InvalidValueError: Not a list of str (a single str included), empty, or a name twice.
    """
    names = tuple(name_list(frames, name))
    if not names:
        raise InvalidValueError(f"{name} must name at least one frame")
    return names


def frame_names(frames: object, name: str = "frames") -> tuple[str, ...]:
    """One frame's name or a list of distinct names (:func:`frame_list`), as a non-empty tuple.

    Raises:
        InvalidValueError: Neither a str nor a list of distinct str, or an empty list.
    """
    return (frames,) if isinstance(frames, str) else frame_list(frames, name)


def moving_joints(model: Any, frames: str | Sequence[str], robot: str = "") -> list[str]:
    """Names of the joints that move at least one of the frames, in the model's order:
    the union of their :func:`chain_joints`.

    Raises:
        UnknownFrameError: A frame is not in the model (the message names it).
        RobotLoadError: A frame is fixed to the base.
        InvalidValueError: ``frames`` neither a name nor a list of distinct names.
    """
    moving: set[str] = set()
    for frame in frame_names(frames):
        moving.update(chain_joints(model, frame, robot))
    return [str(model.names[j]) for j in range(1, model.njoints) if model.names[j] in moving]


def keep_moving_joints(robot: Robot, frames: str | Sequence[str]) -> Robot:
    r"""The robot with the joints that move none of ``frames`` locked (removed from the
    model, fixed at their value in the reference configuration ``q_reference``, as
    ``load_robot(lock_joints=...)`` does), from the loaded model: nothing is parsed again.

    A joint moves a frame when it is on the chain from the base to the frame's parent
    joint (:func:`chain_joints`); the others cannot change the task k(x) of these frames,
    so their columns of J are zero and they only widen the problem. The result has
    ``excluded_joints`` (and ``locked_joints``) extended by them; where every joint moves
    some frame it is ``robot`` itself. A joint map x = T v + c keeps the rows and columns
    of the joints kept, T' = T_kk, with the locked joints' share in the offset,
    c' = c_k + T_ke v_e(q_reference).

    Args:
        robot: The robot.
        frames: A frame's name or a list of them (e.g. TIAGo's ``"arm_tool_link"``).

    Returns:
        The reduced :class:`Robot` (its ``tip`` and other attributes unchanged).

    Raises:
        UnknownFrameError: A frame is not in the model (the message names it).
        RobotLoadError: A frame is fixed to the base (no joint moves it), or T_kk is singular.
        InvalidValueError: ``frames`` neither a name nor a list of distinct names.
    """
    model = robot.model
    moving = set(moving_joints(model, frames, robot.name))
    excluded = [str(model.names[j]) for j in range(1, model.njoints) if model.names[j] not in moving]
    if not excluded:
        return robot
    q_ref = np.asarray(robot.q_reference, dtype=float)
    reduced, visual, collision, q_kept = locked_models(model, robot.visual_model, robot.collision_model, excluded,
                                                       q_ref, robot.name)
    return Robot(
        name=robot.name, model=reduced, visual_model=visual, collision_model=collision,
        joint_map=_kept_joint_map(robot, set(excluded)), source=robot.source, package_dirs=robot.package_dirs,
        q_reference=np.array(q_kept, dtype=float), locked_joints=robot.locked_joints + tuple(excluded),
        tip=robot.tip, excluded_joints=robot.excluded_joints + tuple(excluded),
        fixed_base_joints=robot.fixed_base_joints,
    )


def _kept_joint_map(robot: Robot, excluded: set[str]) -> JointMap:
    """The joint map of the joints kept: T_kk, and c_k + T_ke v_e with the excluded joints'
    displacements v_e at the reference configuration (x and v share their indices)."""
    jm, model = robot.joint_map, robot.model
    kept_v = sorted(model.joints[j].idx_v for j in range(1, model.njoints) if model.names[j] not in excluded)
    if jm.is_identity:
        return JointMap.identity(len(kept_v))
    gone_v = sorted(set(range(robot.nx)) - set(kept_v))
    v_ref = jm.to_v(robot.x_from_q(np.asarray(robot.q_reference)))
    T = np.asarray(jm.matrix)
    offset = np.asarray(jm.offset)[kept_v] + T[np.ix_(kept_v, gone_v)] @ v_ref[gone_v]
    return JointMap(T[np.ix_(kept_v, kept_v)], offset)


def _off_chain(model: Any, tips: Sequence[str], lock: list[str], fixed_base: list[str], name: str) -> list[str]:
    """The joints that move none of ``tips`` and are not in ``lock``, in model order.

    Raises:
        RobotLoadError: A tip only the fixed floating base moves (the base's own link).
    """
    for frame in tips:
        chain = chain_joints(model, frame, name)
        if set(chain) <= set(fixed_base):
            raise RobotLoadError(f"tip frame {frame!r} of {name!r} is fixed to the base: only the floating base "
                                 f"{', '.join(chain)} moves it, and it is fixed at the reference pose")
    keep = set(moving_joints(model, tips, name)) | set(lock)
    return [str(model.names[j]) for j in range(1, model.njoints) if model.names[j] not in keep]


def load_robot(
    spec: Any,
    *,
    tip: str | Sequence[str] | None = None,
    lock_joints: Iterable[str] = (),
    package_dirs: Sequence[str | os.PathLike] | None = None,
    joint_map: JointMap | None = None,
    name: str | None = None,
    meshes: str = "optional",
    free_base: bool = False,
) -> Robot:
    """Load a robot.

    A floating base (a free-flyer or planar root joint: TALOS, PR2, the quadrupeds) is
    fixed at the reference configuration, locked as ``lock_joints`` does, and named in
    :attr:`~Robot.fixed_base_joints` (see :mod:`extjac.robot.floating`).

    Args:
        spec: One of

            * ``"polycrank"``: the paper's POLYCRANK, with x the absolute joint angles;
            * an example-robot-data name such as ``"panda"`` or ``"ur5"``;
            * the path of a URDF file;
            * a ``pinocchio.Model`` (kinematics only), or a ``pinocchio.RobotWrapper``,
              which carries the geometry models with the model:
              ``pin.RobotWrapper(model, collision_model, visual_model)``.
        tip: Keep only the chain of joints from the base to this frame's parent
            joint (e.g. Baxter's ``left_gripper``, TIAGo's ``arm_tool_link``) and lock
            every other joint at the reference configuration; the frame is then the
            robot's :attr:`~Robot.default_frame`. A list of frames keeps the joints
            moving any of them (Baxter's ``["left_gripper", "right_gripper"]``; the
            robot's ``tip`` is then their tuple, the first the default frame); on a
            floating-base robot, the chain from the (fixed) base to the frame.
        lock_joints: Joint names to remove from the model, fixed at the reference
            configuration (e.g. Panda's ``panda_finger_joint1``, ``panda_finger_joint2``):
            a list of distinct names (not a single string). A name is a joint's, also
            when a link has the same name. At least one joint must be left to move.
        package_dirs: Directories for ``package://`` URIs of a URDF, searched first;
            then the URDF's folder and every folder above it, ``ROS_PACKAGE_PATH`` and
            ``AMENT_PREFIX_PATH``'s ``share`` folders.
        joint_map: x = T v(q) + c; default identity, POLYCRANK's absolute angles for
            ``"polycrank"``.
        name: Name to give the robot (default: derived from ``spec``).
        meshes: For a URDF: ``"optional"`` (default) loads the kinematics when a mesh
            cannot be found, with one :class:`~extjac.errors.ExtjacWarning` and empty
            geometry models (animations then draw simple shapes); ``"required"``
            raises :class:`~extjac.errors.URDFError` instead.
        free_base: Keep a floating base free instead of fixing it; refused where there
            is one (extjac's joint coordinates x are 1-dof joints).

    Returns:
        The :class:`Robot`.

    Raises:
        UnknownRobotError: ``spec`` is not a known name nor an existing file (the
            message suggests the closest names).
        URDFError: The URDF is missing or malformed, or a mesh cannot be found and
            ``meshes="required"``.
        UnknownFrameError: ``tip`` is not a frame of the model (the message lists them).
        UnknownJointError: A joint to lock is not in the model (the message lists
            the joints; ``universe`` is Pinocchio's root, not a joint).
        InvalidValueError: ``lock_joints`` is a single string, holds a non-string or
            names a joint twice; or a joint's limits are NaN or inverted (a
            ``pinocchio.Model``; a URDF's are refused as URDFError).
        UnsupportedJointError: The model has a multi-dof joint other than a floating
            root (or one with ``free_base``), or a mimic joint of Pinocchio's ``mimic=True``.
        RobotLoadError: No joint is left to move (``tip`` fixed to the base, every
            joint locked, or a model without joints).
    """
    import pinocchio as pin

    lock = name_list(lock_joints, "lock_joints")
    loaded = _load_models(spec, package_dirs, meshes)
    q_ref = pin.neutral(loaded.model) if loaded.q_reference is None else loaded.q_reference
    tips = None if tip is None else frame_names(tip, "tip")
    fixed_base = base_joints_to_fix(loaded.model, lock, free_base, name or loaded.name)
    lock += fixed_base
    if tips is not None:
        lock += _off_chain(loaded.model, tips, lock, fixed_base, loaded.name)
    model, visual, collision, q_ref = locked_models(loaded.model, loaded.visual, loaded.collision, lock, q_ref,
                                                    loaded.name)
    if model.nv == 0:
        why = "every joint is locked" if lock else "it has no joints"
        raise RobotLoadError(f"robot {name or loaded.name!r} has nothing to move: {why}")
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
        locked_joints=tuple(lock),
        tip=None if tips is None else tips[0] if len(tips) == 1 else tips,
        fixed_base_joints=tuple(fixed_base),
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


def _load_models(spec: Any, package_dirs: Sequence[str | os.PathLike] | None, meshes: str = "optional") -> _Models:
    import pinocchio as pin
    from pinocchio.robot_wrapper import RobotWrapper

    if isinstance(spec, pin.Model):
        return _Models(spec, pin.GeometryModel(), pin.GeometryModel(), spec.name or "model", "pinocchio.Model")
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
        dirs = package_search_dirs(path, package_dirs)
        return _Models(*build_from_urdf(path, dirs, meshes=meshes), name, str(path), tuple(dirs),
                       joint_map=builtin_joint_map(name))
    if _is_erd_name(text):
        return _load_erd(text)
    if text.lower().endswith((".urdf", ".xml")) or os.sep in text or Path(text).exists():
        path = Path(text).expanduser()
        if not path.exists():
            raise URDFError(text, "file not found")
        dirs = package_search_dirs(path, package_dirs)
        model, visual, collision = build_from_urdf(path, dirs, meshes=meshes)
        return _Models(model, visual, collision, model.name or path.stem, str(path), tuple(dirs))
    raise UnknownRobotError(text, _example_names(), close_robot_names(text))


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
