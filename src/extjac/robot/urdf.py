"""Reading URDF files into Pinocchio models, with messages that name the problem."""

from __future__ import annotations

import contextlib
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from ..errors import URDFError

__all__ = ["build_from_urdf", "captured_stderr", "default_package_dirs"]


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


def default_package_dirs(path: Path) -> list[str]:
    """The URDF's folder and its two parents: where ``package://NAME/...`` usually resolves."""
    return [str(parent) for parent in list(path.resolve().parents)[:3]]


def build_from_urdf(path: Path, package_dirs: Sequence[str]) -> tuple[Any, Any, Any]:
    """(model, visual model, collision model) of a URDF file.

    Raises:
        URDFError: The file is missing, malformed, or refers to missing resources.
    """
    import pinocchio as pin

    if not path.is_file():
        raise URDFError(str(path), "file not found" if not path.exists() else "not a file")
    _check_urdf_xml(path)
    with captured_stderr() as err:
        try:
            model, collision, visual = pin.buildModelsFromUrdf(str(path), package_dirs=list(package_dirs))
        except Exception as exc:  # Pinocchio raises ValueError / RuntimeError here
            failure: Exception | None = exc
        else:
            failure = None
    if failure is not None:
        lines = (d.strip() for d in err["text"].splitlines())
        detail = [d for d in lines if d and not d.startswith("at line")]
        reason = str(failure).rstrip(".")
        if detail:
            reason = f"{reason} ({'; '.join(detail)})"
        if "could not be found" in reason and "package://" in reason:
            reason += f"; searched package directories: {', '.join(package_dirs)}"
        raise URDFError(str(path), reason) from None
    return model, visual, collision

