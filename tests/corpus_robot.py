"""Bad-input cases: URDFs and robot loading (run by tests/test_bad_inputs.py).

Each malformed URDF is a small real file written to the test's folder; the command
line loads it with ``extjac info --robot FILE`` (or locks joints with ``--lock``).
"""

from __future__ import annotations

import os
from pathlib import Path

import extjac
from corpus import Case, write
from extjac import errors


def joint(name: str, parent: str, child: str, *, xyz: str = "0 0 0.1", axis: str = "0 0 1",
          limit: str = 'lower="-1" upper="1"', kind: str = "revolute") -> str:
    """One URDF joint; ``limit`` holds the <limit> attributes other than effort and velocity."""
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit {limit} effort="1" velocity="1"/></joint>')


def urdf(links: str, joints: str, declaration: str = "") -> str:
    """A robot of the space-separated ``links`` and the ``joints`` text."""
    body = "".join(f'<link name="{n}"/>' for n in links.split()) + joints
    return f'{declaration}<robot name="r">{body}</robot>'


def chain(n: int) -> str:
    """The joints of an n-dof chain l0 - l1 - ... - ln (j1 ... jn)."""
    return "".join(joint(f"j{i}", f"l{i - 1}", f"l{i}") for i in range(1, n + 1))


TWO_JOINTS = joint("j1", "a", "b") + joint("j2", "b", "c")

#: Files written by :func:`make_robot_files`: name -> text (str) or bytes.
ROBOT_FILES: dict[str, str | bytes] = {
    "arm.urdf": urdf("a b c", TWO_JOINTS),
    "still.urdf": urdf("a", ""),
    "fixed.urdf": urdf("a b", joint("weld", "a", "b", kind="fixed")),
    "far.urdf": urdf("a b c", joint("j1", "a", "b", xyz="1e308 0 0") + joint("j2", "b", "c")),
    "nan.urdf": ('<robot name="r"><link name="a"/><link name="b"><inertial><origin xyz="nan 0 0"/>'
                 '<mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>'
                 + joint("j1", "a", "b") + "</robot>"),
    "short.urdf": urdf("a b", joint("j1", "a", "b", axis="0 1")),
    "foo.urdf": urdf("a b c", TWO_JOINTS, '<?xml version="1.0" encoding="foo"?>'),
    "latin1.urdf": urdf("a b c", TWO_JOINTS, '<?xml version="1.0" encoding="ISO-8859-1"?>').replace(
        'name="r"', 'name="r\xe9"').encode("latin-1"),
    # UTF-8 bytes that the declared encoding would read otherwise
    "mislabelled.urdf": urdf("a b c", TWO_JOINTS, '<?xml version="1.0" encoding="ISO-8859-1"?>').replace(
        'name="r"', 'name="r\xe9"').encode("utf-8"),
    "utf16.urdf": urdf("a b c", TWO_JOINTS).encode("utf-16"),
    # the 10-dof chain's joints listed twice (under other names): every link has two parents
    "twice.urdf": urdf(" ".join(f"l{i}" for i in range(11)),
                       chain(10) + chain(10).replace('name="j', 'name="again_j')),
    "duplicate.urdf": urdf("a b c", joint("j1", "a", "b") + joint("j1", "b", "c")),
    "loop.urdf": urdf("a b", joint("j1", "a", "b") + joint("j2", "b", "a")),
    "island.urdf": urdf("a b c d", joint("j1", "a", "b") + joint("j2", "c", "d") + joint("j3", "d", "c")),
    "two_roots.urdf": urdf("a b c", joint("j1", "a", "b")),
    "inverted.urdf": urdf("a b c", joint("j1", "a", "b", limit='lower="1" upper="-1"') + joint("j2", "b", "c")),
    "no_lower.urdf": urdf("a b", joint("slide", "a", "b", kind="prismatic", limit='upper="-0.5"')),
    "zero_axis.urdf": urdf("a b c", joint("j1", "a", "b", axis="0 0 0") + joint("j2", "b", "c")),
    "word_limit.urdf": urdf("a b", joint("j1", "a", "b", limit='lower="low" upper="1"')),
}


def make_robot_files(tmp: Path) -> None:
    """The files of :data:`ROBOT_FILES`, a FIFO and a symlink to /dev/zero."""
    for name, content in ROBOT_FILES.items():
        if isinstance(content, bytes):
            (tmp / name).write_bytes(content)
        else:
            write(tmp / name, content)
    os.mkfifo(tmp / "fifo.urdf")
    os.symlink("/dev/zero", tmp / "zero.urdf")


def urdf_case(name: str, file: str, fragment: str, error: type = errors.URDFError) -> Case:
    """A URDF that ``load_robot`` and ``extjac info --robot FILE`` refuse."""
    return Case(name, error, fragment, lambda t: extjac.load_robot(t / file),
                lambda t: ["info", "--robot", str(t / file)], inputs=make_robot_files)


def lock_case(name: str, lock: list[str], error: type, fragment: str, cli_fragment: str | None = None) -> Case:
    """Locking joints of arm.urdf (joints j1, j2) through the API and ``--lock``."""
    return Case(name, error, fragment, lambda t: extjac.load_robot(t / "arm.urdf", lock_joints=lock),
                lambda t: ["info", "--robot", str(t / "arm.urdf"), "--lock", *lock],
                cli_fragment=cli_fragment, inputs=make_robot_files)


MAGNITUDE = f"is not a finite number of magnitude at most {1e6:g} (m or rad)"

CASES: list[Case] = [
    urdf_case("URDF without joints", "still.urdf", "still.urdf: has no movable joint (revolute, continuous or "
              "prismatic): nothing to compute with"),
    urdf_case("URDF with fixed joints only", "fixed.urdf", "fixed.urdf: has no movable joint"),
    urdf_case("joint origin of 1e308", "far.urdf", f"joint 'j1' <origin xyz='1e308 0 0'>: 1e+308 {MAGNITUDE}"),
    urdf_case("NaN in a link's inertial origin", "nan.urdf", f"link 'b' <origin xyz='nan 0 0'>: nan {MAGNITUDE}"),
    urdf_case("axis of two numbers", "short.urdf", "joint 'j1' <axis xyz='0 1'>: expected 3 numbers, got 2"),
    urdf_case("limit that is not a number", "word_limit.urdf", "joint 'j1' <limit lower='low'>: expected 1 number"),
    urdf_case("unknown XML encoding", "foo.urdf", "foo.urdf: unknown XML encoding 'foo'; save the file as UTF-8"),
    urdf_case("Latin-1 URDF", "latin1.urdf", "latin1.urdf: is not UTF-8 text (byte "),
    urdf_case("UTF-8 text declared ISO-8859-1", "mislabelled.urdf",
              "XML encoding 'ISO-8859-1' is not supported; save the file as UTF-8"),
    urdf_case("UTF-16 URDF", "utf16.urdf", "utf16.urdf: is not UTF-8 text (byte 0)"),
    urdf_case("URDF that is a FIFO", "fifo.urdf", "fifo.urdf: is a FIFO (named pipe); expected a regular file"),
    urdf_case("URDF linked to /dev/zero", "zero.urdf", "zero.urdf: is a character device; expected a regular file"),
    urdf_case("10-dof chain with its joints listed twice", "twice.urdf",
              "link 'l1' has two parents: it is the child of joints 'j1' and 'again_j1'"),
    urdf_case("joint defined twice", "duplicate.urdf", "joint 'j1' is defined more than once"),
    urdf_case("joints in a loop", "loop.urdf", "exactly one root link (a link no joint moves), found none"),
    urdf_case("links in a loop apart from the root", "island.urdf",
              "links 'c', 'd' are not connected to the root link 'a'"),
    urdf_case("two root links", "two_roots.urdf", "exactly one root link (a link no joint moves), found 'a', 'c'"),
    urdf_case("lower limit above the upper", "inverted.urdf", "joint 'j1' has inverted limits: lower 1 > upper -1"),
    urdf_case("upper limit below the default lower", "no_lower.urdf",
              "joint 'slide' has inverted limits: lower 0 > upper -0.5 (lower not given: 0)"),
    urdf_case("zero joint axis", "zero_axis.urdf", "joint 'j1' has the zero axis 0 0 0; give a non-zero direction"),
    lock_case("locking every joint", ["j1", "j2"], errors.RobotLoadError,
              "robot 'r' has nothing to move: locking all 2 of its joints leaves 0 to move"),
    lock_case("locking a joint twice", ["j1", "j1"], errors.InvalidValueError, "lock_joints names 'j1' more than once"),
    lock_case("locking universe", ["universe"], errors.UnknownJointError,
              "unknown joint 'universe' of robot 'r'; joints are: j1, j2; 'universe' is Pinocchio's root"),
    lock_case("locking an unknown joint", ["j3"], errors.UnknownJointError,
              "unknown joint 'j3' of robot 'r'; joints are: j1, j2"),
    Case("lock_joints holding a number", errors.InvalidValueError, "lock_joints must be a list of names (strings), "
         "got 1 in it", lambda t: extjac.load_robot("polycrank", lock_joints=[1]),
         lambda t: ["info", "--lock", "1"], cli_fragment="unknown joint '1' of robot 'polycrank'"),
    Case("lock_joints as a single string", errors.InvalidValueError,
         "lock_joints must be a list of names, not the single string 'joint1' (write ['joint1'])",
         lambda t: extjac.load_robot("polycrank", lock_joints="joint1"),
         lambda t: ["info", "--lock", "joint"], cli_fragment="unknown joint 'joint' of robot 'polycrank'"),
]
