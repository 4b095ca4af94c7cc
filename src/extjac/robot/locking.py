"""Locking joints: removing them from a Pinocchio model, fixed at their value in a configuration.

:func:`locked_models` is what ``load_robot(lock_joints=...)``, ``tip=``, a fixed floating
base and :func:`~extjac.robot.keep_moving_joints` share: ``pinocchio.buildReducedModel``
on the kinematic model and its two geometry models, with the checks that keep its
failures in extjac's words.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import RobotLoadError, UnknownJointError

__all__ = ["locked_models"]

#: The name Pinocchio gives the root of every model (the fixed world): no joint to lock.
_ROOT_JOINT = "universe"


def _reduce(model: Any, geometries: list[Any], ids: list[int], q_ref: np.ndarray) -> tuple[Any, list[Any]]:
    """``pinocchio.buildReducedModel``, also for models whose frames share names.

    Pinocchio refuses to reduce a model where a joint and a link have the same name
    ("Several frames match the filter"); the duplicates other than the joint's own
    frame are renamed on a copy for the reduction and named back afterwards.
    """
    import pinocchio as pin

    groups: dict[str, list[int]] = {}
    for i, f in enumerate(model.frames):
        groups.setdefault(str(f.name), []).append(i)
    renamed: dict[str, str] = {}
    work = model
    for frame_name, fids in groups.items():
        if len(fids) < 2:
            continue
        if work is model:
            work = pin.Model(model)  # never rename the caller's model
        keep = next((i for i in fids if model.frames[i].type == pin.FrameType.JOINT), fids[0])
        for i in fids:
            if i != keep:
                temporary = f"{frame_name}#extjac-duplicate-{i}"
                work.frames[i].name = temporary
                renamed[temporary] = frame_name
    try:
        reduced, reduced_geometries = pin.buildReducedModel(work, geometries, ids, q_ref)
    except ValueError as exc:  # the model's own data Pinocchio checks (e.g. inverted velocity bounds)
        raise RobotLoadError(f"Pinocchio cannot lock joints of this model: {' '.join(str(exc).split())}") from None
    for i in range(reduced.nframes):
        if reduced.frames[i].name in renamed:
            reduced.frames[i].name = renamed[reduced.frames[i].name]
    return reduced, list(reduced_geometries)


def _joint_ids(model: Any, lock: list[str], name: str) -> list[int]:
    """Pinocchio ids of the joints to lock, leaving at least one joint to move.

    Raises:
        UnknownJointError: A name is not a joint of the model (``universe``, Pinocchio's
            root, included: it is the fixed world, not a joint).
        RobotLoadError: Every joint of the model would be locked.
    """
    joints = [str(model.names[j]) for j in range(1, model.njoints)]
    ids = []
    for j in lock:
        if j == _ROOT_JOINT or not model.existJointName(j):
            error = UnknownJointError(j, joints, name)
            if j == _ROOT_JOINT:  # the name Pinocchio gives its root: say so, not just "unknown"
                error.args = (f"{error}; {_ROOT_JOINT!r} is Pinocchio's root (the fixed world), not a joint",)
            raise error
        ids.append(model.getJointId(j))
    if joints and len(ids) == len(joints):
        raise RobotLoadError(f"robot {name!r} has nothing to move: locking all {len(joints)} of its joints "
                             "leaves 0 to move; leave at least one joint unlocked")
    return ids


def locked_models(
    model: Any, visual: Any, collision: Any, lock: list[str], q_ref: np.ndarray, name: str
) -> tuple[Any, Any, Any, np.ndarray]:
    """Remove the joints named in ``lock`` from the models, fixed at their value in ``q_ref``.

    Args:
        model: A ``pinocchio.Model``.
        visual, collision: Its geometry models.
        lock: Joint names (a joint's name, also when a link has the same name).
        q_ref: The configuration the joints are fixed at, shape (nq,).
        name: The robot's name, for messages.

    Returns:
        (the reduced model, its visual and collision models, ``q_ref`` without the
        locked joints' entries); the models themselves when ``lock`` is empty.

    Raises:
        UnknownJointError: A name is not a joint (``universe``, Pinocchio's root, included).
        RobotLoadError: Every joint would be locked.
    """
    if not lock:
        return model, visual, collision, q_ref
    ids = _joint_ids(model, lock, name)
    keep_q = np.ones(model.nq, dtype=bool)
    for jid in ids:
        jm = model.joints[jid]
        keep_q[jm.idx_q : jm.idx_q + jm.nq] = False
    reduced, (visual_r, collision_r) = _reduce(model, [visual, collision], ids, q_ref)
    return reduced, visual_r, collision_r, np.asarray(q_ref)[keep_q]

