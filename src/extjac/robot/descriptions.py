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

from .._io import read_input_text
from .._validation import describe
from ..errors import ExtjacError, InputFileError, InvalidValueError, RobotLoadError
from .joint_map import JointMap

__all__ = ["BUILTIN_ROBOTS", "MAX_JOINT_MAP_BYTES", "builtin_joint_map", "builtin_urdf_path", "polycrank_urdf_path"]

#: Robots whose description ships with extjac.
BUILTIN_ROBOTS = ("polycrank",)

#: The largest ``joint_map.json`` read (bytes): a 256-joint map takes well under this.
MAX_JOINT_MAP_BYTES = 2**20


def _description_dir(name: str) -> Path:
    if not isinstance(name, str) or name not in BUILTIN_ROBOTS:
        raise InvalidValueError(f"unknown built-in robot {describe(name)}; "
                                f"built-in robots are: {', '.join(BUILTIN_ROBOTS)}")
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
    """The joint map a built-in description declares, or None (x = v).

    Raises:
        InvalidValueError: ``name`` is not one of :data:`BUILTIN_ROBOTS`.
        RobotLoadError: ``config/joint_map.json`` exists but is not a regular file of
            at most :data:`MAX_JOINT_MAP_BYTES` bytes holding ``{"matrix": ..., "offset": ...}``
            of a valid :class:`JointMap`.
    """
    path = _description_dir(name) / "config" / "joint_map.json"
    if not path.exists() and not path.is_symlink():
        return None
    try:
        doc = json.loads(read_input_text(path, MAX_JOINT_MAP_BYTES))
    except InputFileError as exc:
        raise RobotLoadError(f"joint map {exc.path}: {exc.reason}") from None
    except ValueError as exc:  # JSONDecodeError, or an integer of thousands of digits
        raise RobotLoadError(f"malformed joint map {path}: not valid JSON ({exc})") from None
    except RecursionError:
        raise RobotLoadError(f"malformed joint map {path}: the JSON nests too deeply") from None
    if not isinstance(doc, dict) or "matrix" not in doc or "offset" not in doc:
        raise RobotLoadError(f'malformed joint map {path}: expected an object with "matrix" and "offset"')
    try:
        return JointMap(doc["matrix"], doc["offset"])
    except (ExtjacError, ValueError, TypeError) as exc:
        raise RobotLoadError(f"malformed joint map {path}: {exc}") from None
