"""The description packages extjac carries (POLYCRANK), found in an installed copy
or in a source checkout.

A description package is laid out like those of example-robot-data:
``NAME_description/urdf/NAME.urdf``, and optionally ``config/joint_map.json`` with the
joint map x = T v + c of the coordinates its robot is described in
(``{"matrix": [[...]], "offset": [...]}``).
"""

from __future__ import annotations

import contextlib
import json
from importlib import resources
from pathlib import Path

from ..errors import RobotLoadError
from .joint_map import JointMap

__all__ = ["BUILTIN_ROBOTS", "builtin_joint_map", "builtin_urdf_path", "polycrank_urdf_path"]

#: Robots whose description ships with extjac.
BUILTIN_ROBOTS = ("polycrank",)


def _description_dir(name: str) -> Path:
    folder = f"{name}_description"
    candidates = []
    with contextlib.suppress(ModuleNotFoundError, FileNotFoundError, NotADirectoryError):
        candidates.append(Path(str(resources.files("extjac") / "descriptions" / folder)))
    # an editable install or a source checkout: the description beside src/
    candidates.append(Path(__file__).resolve().parents[3] / folder)
    for root in candidates:
        if (root / "urdf" / f"{name}.urdf").is_file():
            return root
    raise RobotLoadError(f"{name}.urdf not found in {', '.join(str(c) for c in candidates)}: reinstall extjac")


def builtin_urdf_path(name: str) -> Path:
    """Path of the URDF of a built-in robot (one of :data:`BUILTIN_ROBOTS`)."""
    return _description_dir(name) / "urdf" / f"{name}.urdf"


def polycrank_urdf_path() -> Path:
    """Path of ``polycrank.urdf``, in an installed copy or in a source checkout."""
    return builtin_urdf_path("polycrank")


def builtin_joint_map(name: str) -> JointMap | None:
    """The joint map a built-in description declares, or None (x = v)."""
    path = _description_dir(name) / "config" / "joint_map.json"
    if not path.is_file():
        return None
    try:
        doc = json.loads(path.read_text())
        return JointMap(doc["matrix"], doc["offset"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise RobotLoadError(f"malformed joint map {path}: {exc}") from None
