"""``extjac robots``: the robots ``--robot`` accepts by name, and the frames worth tracking.

By default the listing is cheap: every name :func:`~extjac.robot.known_robot_names`
accepts, where it comes from, its description file and whether example-robot-data
gives it a floating base (read from the loader, nothing is loaded). ``--details``
(or naming robots) loads each robot, a floating base fixed at the reference pose as
every command fixes it, and adds its dof and its suggested tip frames
(:func:`tip_frames`); a robot that cannot be loaded is listed with the reason.

Suggested tip frames (:func:`tip_frames`), a simple heuristic:

1. the *leaf joints*: the joints no other joint hangs from (the ends of the chains);
2. the tip of a leaf joint is the last body frame it moves that is not a finger's
   (frames are in the URDF's depth-first order, so the end of its chain, fixed links
   included: ``tool0``, Kinova's ``j2s6s200_end_effector`` rather than its fixed
   finger tips). A finger's frame is one whose name contains one of
   :data:`FINGER_PARTS` (``panda_leftfinger``) or has a word of :data:`FINGER_WORDS`
   (``hand_index_flex_3_link``);
3. a leaf joint that moves finger frames only (a finger joint) has its last one, a
   finger tip, replaced by the hand the finger is mounted on: the first body frame up
   the frame tree that a joint moves and that is not a finger's (``panda_hand``);
   without such a frame (a bare finger, a hand alone) the finger tip stays;
4. duplicates are dropped and the longest chains (most joints moving the frame) come
   first, so the first frame is the arm's end when there is one.

Finger joints (:func:`finger_joints`) are the joints that only move finger frames:
the usual candidates for ``--lock``.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import re
from pathlib import Path
from typing import Any

from .._io import to_jsonable
from ..errors import UnsupportedJointError
from ..robot import BUILTIN_ROBOTS, Robot, known_robot_names, load_robot

__all__ = [
    "FINGER_PARTS",
    "FINGER_WORDS",
    "finger_joints",
    "is_finger_frame",
    "register",
    "robot_entry",
    "tip_frames",
]

#: Parts of a name (case-insensitive, anywhere: ``leftfinger``) that mark a finger's frame.
FINGER_PARTS = ("finger", "thumb", "pinky")
#: Whole words of a name (split at non-letters, case-insensitive) that mark a finger's frame
#: ("mrl": TIAGo's middle-ring-little finger).
FINGER_WORDS = frozenset({"index", "middle", "ring", "little", "mrl"})

def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``robots`` subcommand."""
    p = sub.add_parser(
        "robots",
        help="list the robots --robot accepts by name, their dof and suggested tip frames",
        description="List the robots --robot accepts by name. Without --details nothing is loaded (fast); "
                    "--details, or naming robots, loads each robot for its dof and tip frames (a floating base "
                    "fixed at the reference pose, as every command fixes it).",
    )
    p.add_argument("names", nargs="*", metavar="NAME",
                   help="only these robots (names or URDF paths); implies --details")
    p.add_argument("--details", action="store_true",
                   help="load each robot: dof, tip frames, finger joints")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


# ------------------------------------------------------------------------ the heuristic
def is_finger_frame(name: str) -> bool:
    """Whether a frame's name marks it as part of a finger (:data:`FINGER_PARTS`,
    :data:`FINGER_WORDS`)."""
    low = name.lower()
    return any(part in low for part in FINGER_PARTS) or any(w in FINGER_WORDS for w in re.split(r"[^a-z]+", low))


def _body_frames(model: Any) -> list[int]:
    """Ids of the body frames (links) that some joint moves, in model order."""
    import pinocchio as pin

    return [i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY and f.parentJoint != 0]


def _depth(model: Any, joint: int) -> int:
    """Number of joints from the base to ``joint`` included."""
    depth = 0
    while joint > 0:
        depth += 1
        joint = model.parents[joint]
    return depth


def tip_frames(robot: Robot) -> list[str]:
    """Suggested task frames of a robot: the frames that end its kinematic chains.

    The heuristic of this module's docstring: the last body frame of each leaf joint,
    a finger tip replaced by the hand it is mounted on, longest chains first.

    Args:
        robot: The robot.

    Returns:
        Frame names, e.g. ``['tool0']`` for the UR5, ``['panda_hand']`` for the Panda
        with its fingers (``['panda_hand_tcp']`` with them locked),
        ``['left_gripper_base_link', 'right_gripper_base_link', 'display']`` for
        Baxter; empty for a robot without joints.
    """
    model = robot.model
    body = _body_frames(model)
    moving = set(body)
    has_child = {int(model.parents[j]) for j in range(1, model.njoints)}
    leaves = [j for j in range(1, model.njoints) if j not in has_child]
    tips: list[int] = []
    for joint in leaves:
        own = [i for i in body if model.frames[i].parentJoint == joint]
        if not own:
            continue
        not_fingers = [i for i in own if not is_finger_frame(model.frames[i].name)]
        if not_fingers:
            tip = not_fingers[-1]
        else:
            hand = _hand_of(model, own[-1], moving)
            tip = own[-1] if hand is None else hand
        if tip not in tips:
            tips.append(tip)
    tips.sort(key=lambda i: -_depth(model, model.frames[i].parentJoint))  # stable: model order among equals
    return [str(model.frames[i].name) for i in tips]


def _hand_of(model: Any, frame: int, moving: set[int]) -> int | None:
    """The first moving, non-finger body frame up the frame tree from ``frame``, or None."""
    seen = {frame}
    f = int(model.frames[frame].parentFrame)
    while f not in seen:
        seen.add(f)
        if f in moving and not is_finger_frame(model.frames[f].name):
            return f
        if f == 0:
            return None
        f = int(model.frames[f].parentFrame)
    return None


def finger_joints(robot: Robot) -> list[str]:
    """The joints that only move finger frames (candidates for ``--lock``), in model order.

    A joint counts when its name marks a finger (as for frames, :func:`is_finger_frame`),
    or when every body frame it moves is a finger's, and every joint below it counts
    too. A robot that is all fingers (a hand, ``finger_edu``) has none: there is no arm
    to keep.
    """
    model = robot.model
    body = _body_frames(model)
    children: dict[int, list[int]] = {}
    for j in range(1, model.njoints):
        children.setdefault(int(model.parents[j]), []).append(j)

    def fingers_only(joint: int) -> bool:
        own = [model.frames[i].name for i in body if model.frames[i].parentJoint == joint]
        if is_finger_frame(model.names[joint]):
            return all(fingers_only(c) for c in children.get(joint, []))
        return bool(own) and all(is_finger_frame(n) for n in own) and all(
            fingers_only(c) for c in children.get(joint, []))

    found = [str(model.names[j]) for j in range(1, model.njoints) if fingers_only(j)]
    return [] if len(found) == model.njoints - 1 else found


# ---------------------------------------------------------------------- the listing
def _cheap_entry(name: str) -> dict[str, Any]:
    """What is known about a robot name without loading it."""
    if name in BUILTIN_ROBOTS:
        return {"name": name, "source": "built-in", "base": "fixed",
                "description": f"{name}_description/urdf/{name}.urdf"}
    try:
        from example_robot_data.robots_loader import ROBOTS
    except ImportError:  # pragma: no cover - a declared dependency
        ROBOTS = {}
    loader = ROBOTS.get(name)
    if loader is None:  # not a name: a URDF path, known once loaded
        return {"name": name, "source": "file", "base": None, "description": name}
    file = getattr(loader, "urdf_filename", "") or getattr(loader, "sdf_filename", "")
    sub = getattr(loader, "urdf_subpath", "") if getattr(loader, "urdf_filename", "") else getattr(
        loader, "sdf_subpath", "")
    description = str(Path(getattr(loader, "path", ""), sub, file))
    base = "floating" if getattr(loader, "free_flyer", False) else "fixed"
    return {"name": name, "source": "example-robot-data", "base": base, "description": description}


def robot_entry(name: str, details: bool) -> dict[str, Any]:
    """One robot of the listing, JSON-ready.

    Args:
        name: A name :func:`~extjac.robot.load_robot` accepts (or a URDF path).
        details: Load the robot (a floating base fixed at the reference pose, as
            :func:`~extjac.robot.load_robot` fixes it) for ``dof``, ``tip_frames``,
            ``finger_joints``, ``default_frame``, ``fixed_base_joints``; a robot that
            cannot be loaded gets ``loaded = False`` and the ``reason``.

    Returns:
        ``name``, ``source`` (built-in, example-robot-data, file), ``base`` (fixed,
        floating, or None when unknown), ``description`` (its file), and with
        ``details`` the loaded facts (the dof and frames of the robot with its base fixed).
    """
    entry = _cheap_entry(name)
    if not details:
        return entry
    entry.update(loaded=False, dof=None, tip_frames=[], finger_joints=[], default_frame=None, fixed_base_joints=[],
                 reason=None)
    try:
        robot = load_robot(name)
    except Exception as exc:  # a listing goes on: every failure is a reason, never a traceback
        reason = " ".join(str(exc).split()) or type(exc).__name__
        if "FreeFlyer" in reason:
            entry["base"] = "floating"
        entry["reason"] = f"cannot load: {reason}"
        return entry
    entry.update(base="floating" if robot.fixed_base_joints else "fixed", loaded=True, dof=robot.nx,
                 tip_frames=tip_frames(robot), finger_joints=finger_joints(robot), default_frame=robot.default_frame,
                 fixed_base_joints=list(robot.fixed_base_joints))
    if entry["source"] == "file":
        entry["description"] = robot.source
    return entry


def run(args: argparse.Namespace) -> int:
    """List the robots, with their dof and tip frames when loaded."""
    details = bool(args.details or args.names)
    names = list(args.names) if args.names else known_robot_names()
    if args.names:
        # an unknown name that is no file, or a file that is no robot (unreadable, not a
        # URDF): one line and exit 2, before any work; a robot extjac cannot move (a
        # multi-dof joint past the root) is listed with the reason
        known = set(known_robot_names())
        for name in names:
            if name not in known:
                with contextlib.suppress(UnsupportedJointError):
                    load_robot(name)  # UnknownRobotError with the close names, URDFError, ...
    entries = [robot_entry(n, details) for n in names]
    if args.json:
        print(json.dumps(to_jsonable({"details": details, "count": len(entries), "robots": entries})))
        return 0
    width = max(len(e["name"]) for e in entries) + 2
    if not details:
        print(f"{'NAME':{width}}{'BASE':10}{'SOURCE':20}DESCRIPTION")
        for e in entries:
            print(f"{e['name']:{width}}{e['base'] or '?':10}{e['source']:20}{e['description']}")
        floating = sum(e["base"] == "floating" for e in entries)
        print(f"\n{len(entries)} robots, {floating} with a floating base (fixed at the reference pose). "
              "`extjac robots --details` loads them for their dof and tip frames; `extjac robots NAME ...` "
              "only those; `extjac info --robot NAME` describes one.")
        return 0
    print(f"{'NAME':{width}}{'BASE':10}{'DOF':>4}  TIP FRAMES (--frame), or why it cannot be used")
    for e in entries:
        dof = "-" if e["dof"] is None else str(e["dof"])
        what = ", ".join(e["tip_frames"]) if e["loaded"] else e["reason"]
        if e["loaded"] and e["finger_joints"]:
            what += f"  [finger joints: {len(e['finger_joints'])}, see extjac info]"
        print(f"{e['name']:{width}}{e['base'] or '?':10}{dof:>4}  {what}")
    return 0
