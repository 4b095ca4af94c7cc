"""Floating bases: a free-flyer or planar root joint, fixed at the reference pose unless asked otherwise.

extjac's joint coordinates x are 1-dof joints (revolute, prismatic, unbounded
revolute). A model whose root joint (a joint whose parent is Pinocchio's
``universe``) is a free flyer (6 dof: TALOS, PR2, Romeo, the quadrupeds, the
humanoids of example-robot-data) or planar (3 dof: a mobile base) cannot keep it as
coordinates, so :func:`~extjac.robot.load_robot` locks it, exactly as
``lock_joints=[...]`` would, at the reference configuration: the base stays where the
reference (an SRDF posture or the neutral configuration) puts it, and the rest of the
model is a fixed-base robot. ``free_base=True`` asks to keep the base free and is
refused (:func:`base_joints_to_fix`). A multi-dof joint anywhere else in the model is
refused as before (:class:`~extjac.errors.UnsupportedJointError`).

Mimic and passive joints, as Pinocchio loads them: Pinocchio's URDF parser ignores
``<mimic>`` unless asked (``mimic=True``), so a mimic joint of a URDF or of an
example-robot-data model is a joint of its own, one coordinate of x; a model built with
``mimic=True`` has ``JointModelMimic`` joints (no coordinate of their own), refused with
a line naming the joint (:data:`MIMIC_ADVICE`) unless they are locked. An SRDF's
``<passive_joint>`` is not read by Pinocchio: such a joint is an ordinary joint.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..errors import RobotLoadError, UnsupportedJointError

__all__ = ["FLOATING_BASE_TYPES", "MIMIC_ADVICE", "base_joints_to_fix", "floating_base_joints"]

#: Pinocchio's types of the root joints :func:`floating_base_joints` counts as a floating base.
FLOATING_BASE_TYPES = ("JointModelFreeFlyer", "JointModelPlanar")

#: What the error of a ``JointModelMimic`` joint (a model built with ``mimic=True``) advises.
MIMIC_ADVICE = ("a mimic joint has no coordinate of its own and extjac's joint coordinates x are 1-dof joints; "
                "lock it, or build the model with mimic=False (Pinocchio's default: the joint is then a "
                "coordinate of its own)")


def floating_base_joints(model: Any) -> list[str]:
    """Names of the model's floating root joints, in model order.

    A floating root joint hangs from Pinocchio's ``universe`` (parent 0) and is of one of
    the types :data:`FLOATING_BASE_TYPES` (``joint.shortname()``).

    Args:
        model: A ``pinocchio.Model``.

    Returns:
        E.g. ``["root_joint"]`` for example-robot-data's TALOS; empty for a fixed base.
    """
    return [str(model.names[j]) for j in range(1, model.njoints)
            if model.parents[j] == 0 and model.joints[j].shortname() in FLOATING_BASE_TYPES]


def base_joints_to_fix(model: Any, lock: Sequence[str], free_base: bool, robot: str = "") -> list[str]:
    """The floating root joints :func:`~extjac.robot.load_robot` fixes at the reference pose:
    those not already in ``lock`` (a root the caller locks is the caller's lock).

    Args:
        model: A ``pinocchio.Model``.
        lock: The joints the caller locks.
        free_base: Keep a floating base free: refused where there is one to keep.
        robot: The robot's name, for messages.

    Returns:
        The names, in model order (empty for a fixed base, or one already locked).

    Raises:
        UnsupportedJointError: ``free_base`` and a floating root joint not in ``lock``.
        RobotLoadError: The floating base is all the model has (nothing would be left to move).
    """
    roots = [j for j in floating_base_joints(model) if j not in lock]
    where = f" of robot {robot!r}" if robot else ""
    if roots and free_base:
        raise UnsupportedJointError(
            roots[0], model.joints[model.getJointId(roots[0])].shortname(),
            f"it is the floating base{where} and a free base cannot be kept, as extjac's joint coordinates x are "
            "1-dof joints (revolute, prismatic, unbounded revolute); without free_base=True (--free-base) "
            "the base is fixed at the reference pose",
        )
    if roots and len(roots) == model.njoints - 1:
        raise RobotLoadError(f"robot {robot!r} has nothing to move: its only joint, {', '.join(roots)}, is a "
                             "floating base, fixed at the reference pose (extjac moves 1-dof joints only)")
    return roots
