"""Reading URDF files into Pinocchio models, with messages that name the problem.

The kinematic model is built first and on its own: a URDF whose meshes cannot be
found still loads (with a warning and empty geometry models), so that any robot can
be computed with even when only its ``.urdf`` file is at hand.
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from ..errors import ExtjacWarning, InvalidValueError, URDFError

__all__ = ["MESH_POLICIES", "build_from_urdf", "captured_stderr", "default_package_dirs", "package_search_dirs"]

#: What :func:`build_from_urdf` does when a mesh cannot be found: ``"optional"`` warns
#: and loads the kinematics without that geometry, ``"required"`` raises URDFError.
MESH_POLICIES = ("optional", "required")

#: The advice appended to every "could not be found" message.
PACKAGE_DIR_HINT = "use --package-dir DIR (package_dirs=[...] in Python)"


@contextlib.contextmanager
def captured_stderr() -> Iterator[dict[str, str]]:
    """Capture what C++ code writes to file descriptor 2 (urdfdom's error messages)."""
    sink: dict[str, str] = {"text": ""}
    try:
        saved = os.dup(2)
    except OSError:  # no usable stderr: nothing to capture
        yield sink
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield sink
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            sink["text"] = tmp.read().decode(errors="replace")


def _check_urdf_xml(path: Path) -> None:
    """Structural checks with clear messages before handing the file to Pinocchio."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise URDFError(str(path), f"malformed XML: {exc}") from None
    except OSError as exc:
        raise URDFError(str(path), exc.strerror or str(exc)) from None
    if root.tag != "robot":
        raise URDFError(str(path), f"root element is <{root.tag}>, expected <robot>")
    links = {el.get("name") for el in root.findall("link")}
    if not links:
        raise URDFError(str(path), "no <link> elements")
    for j in root.findall("joint"):
        for role in ("parent", "child"):
            el = j.find(role)
            ref = None if el is None else el.get("link")
            if ref is None:
                raise URDFError(str(path), f"joint {j.get('name')!r} has no <{role} link=...>")
            if ref not in links:
                raise URDFError(
                    str(path), f"joint {j.get('name')!r} refers to {role} link {ref!r}, which is not defined"
                )


def default_package_dirs(path: str | os.PathLike[str]) -> list[str]:
    """Where ``package://NAME/...`` is looked for by default, nearest first.

    The URDF's folder and every folder above it up to the filesystem root (a
    description package usually sits one or two levels above its ``urdf/``
    folder), then the entries of ``ROS_PACKAGE_PATH`` and the ``share`` folders of
    the ``AMENT_PREFIX_PATH`` entries (ROS 1 and ROS 2 workspaces) that exist.

    Args:
        path: The URDF file.

    Returns:
        Directory paths, without duplicates.
    """
    dirs = [str(parent) for parent in Path(path).resolve().parents]
    for entry in os.environ.get("ROS_PACKAGE_PATH", "").split(os.pathsep):
        if entry and Path(entry).is_dir():
            dirs.append(str(Path(entry).resolve()))
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if entry and (Path(entry) / "share").is_dir():
            dirs.append(str((Path(entry) / "share").resolve()))
    return list(dict.fromkeys(dirs))


def package_search_dirs(
    path: str | os.PathLike[str], package_dirs: Sequence[str | os.PathLike[str]] | None = None
) -> list[str]:
    """The directories searched for the ``package://`` resources of a URDF: the given
    ``package_dirs`` first, then :func:`default_package_dirs` (without duplicates)."""
    given = [str(Path(d).expanduser()) for d in package_dirs or ()]
    return list(dict.fromkeys(given + default_package_dirs(path)))


def _parser_failure(failure: Exception, stderr: str) -> str:
    """One line: Pinocchio's message and what urdfdom wrote to stderr."""
    lines = (d.strip() for d in stderr.splitlines())
    detail = [d for d in lines if d and not d.startswith("at line")]
    reason = str(failure).rstrip(".")
    if detail:
        reason = f"{reason} ({'; '.join(detail)})"
    return reason


def _build_geometry(model: Any, path: Path, geometry_type: Any, package_dirs: Sequence[str]) -> tuple[Any, str]:
    """(geometry model, "") or (None, the reason it cannot be built)."""
    import pinocchio as pin

    with captured_stderr() as err:
        try:
            geometry = pin.buildGeomFromUrdf(model, str(path), geometry_type, package_dirs=list(package_dirs))
        except Exception as exc:  # Pinocchio raises ValueError / RuntimeError here
            failure: Exception | None = exc
        else:
            failure = None
    if failure is None:
        return geometry, ""
    return None, _parser_failure(failure, err["text"])


def build_from_urdf(
    path: Path, package_dirs: Sequence[str], *, meshes: str = "optional"
) -> tuple[Any, Any, Any]:
    """(model, visual model, collision model) of a URDF file.

    The kinematic model is built first; the visual and collision models after it,
    each on its own. A geometry model that cannot be built (a mesh that cannot be
    found, or cannot be read) is replaced by an empty ``pinocchio.GeometryModel()``
    and one :class:`~extjac.errors.ExtjacWarning` names the file and the first mesh
    at fault (animations then draw the links as simple shapes). It is an error
    instead when ``meshes="required"``, or when the model has no joint (the file
    then describes nothing to compute with, and its geometry is all there is).

    Args:
        path: The URDF file.
        package_dirs: Directories for ``package://`` URIs (see :func:`package_search_dirs`).
        meshes: ``"optional"`` (warn and load without that geometry) or ``"required"``.

    Returns:
        The Pinocchio model, visual and collision geometry models.

    Raises:
        URDFError: The file is missing or malformed; or a mesh cannot be found and
            ``meshes="required"`` (the message lists the directories searched).
        InvalidValueError: ``meshes`` is not one of :data:`MESH_POLICIES`.
    """
    import pinocchio as pin

    if meshes not in MESH_POLICIES:
        raise InvalidValueError(f"meshes={meshes!r}: expected one of {', '.join(map(repr, MESH_POLICIES))}")
    if not path.is_file():
        raise URDFError(str(path), "file not found" if not path.exists() else "not a file")
    _check_urdf_xml(path)
    with captured_stderr() as err:
        try:
            model = pin.buildModelFromUrdf(str(path))
        except Exception as exc:  # Pinocchio raises ValueError / RuntimeError here
            failure: Exception | None = exc
        else:
            failure = None
    if failure is not None:
        raise URDFError(str(path), _parser_failure(failure, err["text"])) from None
    visual, visual_failure = _build_geometry(model, path, pin.GeometryType.VISUAL, package_dirs)
    collision, collision_failure = _build_geometry(model, path, pin.GeometryType.COLLISION, package_dirs)
    reason = visual_failure or collision_failure
    if not reason:
        return model, visual, collision
    missing = "could not be found" in reason
    if missing:
        reason += f"; searched package directories: {', '.join(package_dirs)}; {PACKAGE_DIR_HINT}"
    if meshes == "required" or model.njoints <= 1:
        raise URDFError(str(path), reason)
    found = re.search(r"Mesh (\S+) could not be found", reason)
    problem = f"mesh {found.group(1)} could not be found" if found else reason.split(";")[0]
    dropped = "visual and collision" if visual is None and collision is None else (
        "visual" if visual is None else "collision")
    consequence = ("animations draw the links as simple shapes" if visual is None
                   else "no collision geometry")
    advice = f"; {PACKAGE_DIR_HINT} to load the meshes" if missing else ""
    warnings.warn(
        f"{path}: {problem}; loaded its kinematics without {dropped} geometry, {consequence}{advice}",
        ExtjacWarning,
        stacklevel=4,
    )
    empty = pin.GeometryModel
    return model, visual if visual is not None else empty(), collision if collision is not None else empty()
