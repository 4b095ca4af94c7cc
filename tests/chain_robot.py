"""A hand-made serial chain of many revolute joints (a URDF written on the fly), for the
checks that must stay polynomial in the number of joints."""

from __future__ import annotations

from pathlib import Path

import extjac

_AXES = ("0 0 1", "0 1 0", "1 0 0")


def chain_urdf(n: int = 15, name: str = "chain15") -> str:
    """A spatial chain of n revolute joints (axes z, y, x in turn, ±2.5 rad), 0.1 m links
    with a 2 cm offset, and a ``tool`` frame 5 cm past the last joint."""
    parts = [f'<robot name="{name}">', '  <link name="base"/>']
    parent = "base"
    for i in range(1, n + 1):
        origin = "0 0 0.05" if i == 1 else "0.02 0 0.1"
        parts.append(f'  <link name="link{i}"/>')
        parts.append(
            f'  <joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="link{i}"/>'
            f'<origin xyz="{origin}" rpy="0 0 0"/><axis xyz="{_AXES[(i - 1) % 3]}"/>'
            '<limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>'
        )
        parent = f"link{i}"
    parts.append('  <link name="tool"/>')
    parts.append(
        f'  <joint name="tool_joint" type="fixed"><parent link="{parent}"/><child link="tool"/>'
        '<origin xyz="0 0 0.05" rpy="0 0 0"/></joint>'
    )
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def write_chain(directory: Path, n: int = 15) -> Path:
    """Write the chain's URDF into ``directory``; returns its path."""
    path = Path(directory) / f"chain{n}.urdf"
    path.write_text(chain_urdf(n, f"chain{n}"))
    return path


def load_chain(directory: Path, n: int = 15) -> extjac.Robot:
    """The chain as a :class:`~extjac.robot.Robot`."""
    return extjac.load_robot(str(write_chain(directory, n)))
