"""Reading URDF files into Pinocchio models, with messages that name the problem.

The kinematic model is built first and on its own: a URDF whose meshes cannot be
found still loads (with a warning and empty geometry models), so that any robot can
be computed with even when only its ``.urdf`` file is at hand.
"""

from __future__ import annotations

import codecs
import contextlib
import math
import os
import re
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from .._io import MAX_INPUT_BYTES, read_input_bytes
from .._validation import describe
from ..errors import ExtjacWarning, InputFileError, InvalidValueError, URDFError

__all__ = ["MESH_POLICIES", "build_from_urdf", "captured_stderr", "default_package_dirs", "package_search_dirs"]

#: What :func:`build_from_urdf` does when a mesh cannot be found: ``"optional"`` warns
#: and loads the kinematics without that geometry, ``"required"`` raises URDFError.
MESH_POLICIES = ("optional", "required")

#: The largest URDF file read (bytes).
MAX_URDF_BYTES = MAX_INPUT_BYTES

#: The largest magnitude accepted for a number of a URDF's origins and axes (m or rad):
#: far beyond any robot, far below where products of lengths lose all precision.
MAX_URDF_MAGNITUDE = 1e6

#: The largest magnitude accepted for a joint limit (m or rad). Some URDFs write ±1e16
#: for "no limit" (Gazebo's habit); far larger ones overflow in widths and midpoints.
MAX_URDF_LIMIT = 1e18

#: The smallest norm of a movable joint's axis (Pinocchio normalises it; zero has no direction).
MIN_AXIS_NORM = 1e-9

#: The encoding declaration at the start of an XML document.
_ENCODING_DECLARATION = re.compile(rb"""(?:\xef\xbb\xbf)?\s*<\?xml[^>]*?\bencoding\s*=\s*["']([A-Za-z][\w.:-]*)["']""")

#: What an encoding message advises.
_ENCODING_HINT = "save the file as UTF-8 (encoding=\"UTF-8\")"

#: Why a URDF without a movable joint is refused.
NO_MOVABLE_JOINT = ("has no movable joint (revolute, continuous or prismatic): nothing to compute with; "
                    "a robot needs at least one")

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


def _read_xml(path: Path) -> tuple[ET.Element, str]:
    """The root element of a URDF file and its text, read within :data:`MAX_URDF_BYTES`.

    The bytes are read once through the bounded reader (a FIFO or a device is refused
    at once) and parsed from memory, so the encoding the file declares is honoured or
    refused here rather than misread later.
    """
    try:
        data = read_input_bytes(path, MAX_URDF_BYTES)
    except InputFileError as exc:
        raise URDFError(str(path), exc.reason) from None
    _check_encoding(path, data)
    try:
        return ET.fromstring(data), data.decode("utf-8")
    except ET.ParseError as exc:
        raise URDFError(str(path), f"malformed XML: {exc}") from None
    except (LookupError, ValueError) as exc:  # an encoding Python does not know
        raise URDFError(str(path), f"malformed XML: {exc}; {_ENCODING_HINT}") from None


def _check_encoding(path: Path, data: bytes) -> None:
    """The bytes are UTF-8, and a declared encoding other than UTF-8 reads them the same (ASCII).

    Pinocchio's URDF parser reads every file as UTF-8, whatever its declaration says.
    """
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise URDFError(str(path), f"is not UTF-8 text (byte {exc.start}); {_ENCODING_HINT}") from None
    found = _ENCODING_DECLARATION.match(data)
    if found is None:
        return
    declared = found.group(1).decode("ascii")
    try:
        known = codecs.lookup(declared).name
    except LookupError:
        raise URDFError(str(path), f"unknown XML encoding {declared!r}; {_ENCODING_HINT}") from None
    if known != "utf-8" and not data.isascii():
        raise URDFError(str(path), f"XML encoding {declared!r} is not supported; {_ENCODING_HINT}")


def _check_urdf_xml(path: Path) -> str:
    """The text of a URDF file, after structural and numeric checks with clear messages.

    Pinocchio is given this text, not the path: what it parses is what was checked
    (the file may change after it was read).
    """
    root, text = _read_xml(path)
    if root.tag != "robot":
        raise URDFError(str(path), f"root element is <{root.tag}>, expected <robot>")
    links = _unique_names(path, root.findall("link"), "link")
    if not links:
        raise URDFError(str(path), "no <link> elements")
    joints = root.findall("joint")
    _unique_names(path, joints, "joint")
    _check_tree(path, links, joints)
    for kind in ("joint", "link"):
        for owner in root.findall(kind):
            for origin in owner.iter("origin"):  # a joint's, and a link's inertial, visual, collision
                for attribute in ("xyz", "rpy"):
                    _numbers(path, origin, attribute, f"{kind} {owner.get('name')!r}")
    for joint in joints:
        _check_joint(path, joint)
    return text


def _unique_names(path: Path, elements: list[ET.Element], kind: str) -> list[str]:
    """The names of the links or joints, each defined once."""
    names: dict[str, None] = {}  # insertion-ordered, with set-like look-ups
    for element in elements:
        name = element.get("name")
        if name is None:
            raise URDFError(str(path), f"a <{kind}> has no name")
        if name in names:
            raise URDFError(str(path), f"{kind} {name!r} is defined more than once; names must be unique")
        names[name] = None
    return list(names)


def _check_tree(path: Path, links: list[str], joints: list[ET.Element]) -> None:
    """The joints make the links a tree: each link has at most one parent, one root, all connected."""
    defined = set(links)
    parent_of: dict[str, str] = {}
    children: dict[str, list[str]] = {}
    for j in joints:
        name = j.get("name")
        ends = {}
        for role in ("parent", "child"):
            el = j.find(role)
            ref = None if el is None else el.get("link")
            if ref is None:
                raise URDFError(str(path), f"joint {name!r} has no <{role} link=...>")
            if ref not in defined:
                raise URDFError(str(path), f"joint {name!r} refers to {role} link {ref!r}, which is not defined")
            ends[role] = ref
        child = ends["child"]
        if child in parent_of:
            raise URDFError(str(path), f"link {child!r} has two parents: it is the child of joints "
                                       f"{parent_of[child]!r} and {name!r}; each link can have one parent joint")
        parent_of[child] = str(name)
        children.setdefault(ends["parent"], []).append(child)
    roots = [link for link in links if link not in parent_of]
    if len(roots) != 1:
        what = "none (the joints form a loop)" if not roots else ", ".join(map(repr, roots))
        raise URDFError(str(path), f"a URDF needs exactly one root link (a link no joint moves), found {what}")
    reached = _descendants(roots[0], children)
    stray = [link for link in links if link not in reached]
    if stray:
        raise URDFError(str(path), f"links {', '.join(map(repr, stray))} are not connected to the root link "
                                   f"{roots[0]!r} (the joints between them form a loop)")


def _descendants(root: str, children: dict[str, list[str]]) -> set[str]:
    """The links reached from ``root`` through ``children`` (``root`` included)."""
    reached, todo = {root}, [root]
    while todo:
        for child in children.get(todo.pop(), []):
            if child not in reached:
                reached.add(child)
                todo.append(child)
    return reached


def _numbers(path: Path, element: ET.Element | None, attribute: str, owner: str, count: int = 3,
             bound: float = MAX_URDF_MAGNITUDE) -> list[float]:
    """The ``count`` finite numbers of an attribute, each of magnitude at most ``bound``
    (empty when the element or the attribute is absent)."""
    text = None if element is None else element.get(attribute)
    if text is None:
        return []
    where = f"{owner} <{element.tag} {attribute}={text!r}>"  # type: ignore[union-attr]
    expected = f"expected {count} number{'s' if count > 1 else ''}"
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        raise URDFError(str(path), f"{where}: {expected}") from None
    if len(values) != count:
        raise URDFError(str(path), f"{where}: {expected}, got {len(values)}")
    bad = [v for v in values if not abs(v) <= bound]
    if bad:
        raise URDFError(str(path), f"{where}: {bad[0]:g} is not a finite number of magnitude at most "
                                   f"{bound:g} (m or rad)")
    return values


def _check_joint(path: Path, joint: ET.Element) -> None:
    """A movable joint's axis is not zero, and its limits are finite numbers with lower ≤ upper."""
    owner = f"joint {joint.get('name')!r}"
    kind = joint.get("type")
    axis = _numbers(path, joint.find("axis"), "xyz", owner)
    if kind != "fixed" and axis and math.hypot(*axis) < MIN_AXIS_NORM:
        raise URDFError(str(path), f"{owner} has the zero axis {' '.join(f'{a:g}' for a in axis)}; "
                                   "give a non-zero direction (e.g. '0 0 1')")
    limit = joint.find("limit")
    lower = _numbers(path, limit, "lower", owner, count=1, bound=MAX_URDF_LIMIT)
    upper = _numbers(path, limit, "upper", owner, count=1, bound=MAX_URDF_LIMIT)
    if kind not in ("revolute", "prismatic") or limit is None:
        return  # other joint types have no position limits
    # an absent bound is 0, as urdfdom reads it
    lo, hi = (lower or [0.0])[0], (upper or [0.0])[0]
    if lo > hi:
        unset = [n for n, v in (("lower", lower), ("upper", upper)) if not v]
        note = f" ({' and '.join(unset)} not given: 0)" if unset else ""
        raise URDFError(str(path), f"{owner} has inverted limits: lower {lo:g} > upper {hi:g}{note}; "
                                   "lower must be at most upper")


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


def _build_geometry(model: Any, text: str, geometry_type: Any, package_dirs: Sequence[str]) -> tuple[Any, str]:
    """(geometry model, "") or (None, the reason it cannot be built) of a URDF's text;
    relative mesh paths are found through ``package_dirs`` (the URDF's folder among them)."""
    import pinocchio as pin

    with captured_stderr() as err:
        try:
            geometry = pin.buildGeomFromUrdfString(model, text, geometry_type, package_dirs=list(package_dirs))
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
    then describes nothing to compute with, and its geometry is all there is); a
    model without a movable joint is refused in any case.

    Before Pinocchio reads the file, its bytes (read within :data:`MAX_URDF_BYTES`,
    regular files only) are checked: UTF-8 XML whose links form a tree (one root,
    one parent joint per link), unique names, numbers of origins, axes and limits
    finite and of magnitude at most :data:`MAX_URDF_MAGNITUDE` (limits
    :data:`MAX_URDF_LIMIT`), non-zero axes and ``lower ≤ upper``.

    Args:
        path: The URDF file.
        package_dirs: Directories for ``package://`` URIs (see :func:`package_search_dirs`).
        meshes: ``"optional"`` (warn and load without that geometry) or ``"required"``.

    Returns:
        The Pinocchio model, visual and collision geometry models.

    Raises:
        URDFError: The file is missing, not a regular file, too large or malformed
            (the message names the link, joint or value at fault); it has no movable
            joint; or a mesh cannot be found and ``meshes="required"`` (the message
            lists the directories searched).
        InvalidValueError: ``meshes`` is not one of :data:`MESH_POLICIES`.
    """
    import pinocchio as pin

    if meshes not in MESH_POLICIES:
        raise InvalidValueError(f"meshes={describe(meshes)}: expected one of {', '.join(map(repr, MESH_POLICIES))}")
    text = _check_urdf_xml(path)
    with captured_stderr() as err:
        try:
            model = pin.buildModelFromXML(text)
        except Exception as exc:  # Pinocchio raises ValueError / RuntimeError here
            failure: Exception | None = exc
        else:
            failure = None
    if failure is not None:
        raise URDFError(str(path), _parser_failure(failure, err["text"])) from None
    visual, visual_failure = _build_geometry(model, text, pin.GeometryType.VISUAL, package_dirs)
    collision, collision_failure = _build_geometry(model, text, pin.GeometryType.COLLISION, package_dirs)
    reason = visual_failure or collision_failure
    missing = "could not be found" in reason
    if missing:
        reason += f"; searched package directories: {', '.join(package_dirs)}; {PACKAGE_DIR_HINT}"
    if reason and (meshes == "required" or model.njoints <= 1):
        raise URDFError(str(path), reason)
    if model.njoints <= 1:
        raise URDFError(str(path), NO_MOVABLE_JOINT)
    if not reason:
        return model, visual, collision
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
