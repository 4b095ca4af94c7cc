"""What the peers that read a URDF themselves need: the robot's URDF without meshes,
its root link, a joint's child link, and silence from C++ parsers."""

from __future__ import annotations

import contextlib
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path

from ...robot import Robot
from .base import PeerUnavailable

__all__ = ["child_link", "kinematic_urdf", "quiet_fds", "root_link"]


@contextlib.contextmanager
def quiet_fds() -> Iterator[None]:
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


def root_link(urdf: Path) -> str:
    """The name of a URDF's root link (the first, sorted, that is no joint's child)."""
    root = ET.parse(urdf).getroot()
    links = {link.get("name", "") for link in root.iter("link")}
    children = {child_link(joint) for joint in root.iter("joint")}
    roots = sorted(links - children)
    return roots[0]


def child_link(joint: ET.Element) -> str:
    """The name of a URDF joint's child link."""
    child = joint.find("child")
    if child is None:
        raise PeerUnavailable(f"joint {joint.get('name')!r} of the URDF has no <child> element")
    return child.get("link", "")
