r"""Which implementation runs the one-point hot paths: the compiled core or the Python reference.

The core (``extjac._core``, C++ on Pinocchio's C++ API) holds the task map and its
chart, the joint map, both right inverses, polynomial and geometric Dh and the
regulation loop; the Python modules are its readable reference, and the tests
compare the two. ``EXTJAC_BACKEND=python`` selects the reference, ``core`` insists
on the core (an error where it is missing), unset means the core where it was built
and the reference otherwise, with one :class:`~extjac.errors.ExtjacWarning` saying why.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import warnings
from collections.abc import Iterator
from types import ModuleType

from .errors import BackendError, ExtjacWarning

__all__ = ["BACKENDS", "active", "available", "compiled", "core", "threads", "unavailable_reason", "use"]

#: The implementations: the compiled core, and the Python reference.
BACKENDS = ("core", "python")

_loaded: ModuleType | None = None
_reason: str | None = None  # why the core cannot be used, once tried
_tried = False
_selected: str | None = None  # set by use(); None: from EXTJAC_BACKEND
_warned = False
_env: str | None = None  # EXTJAC_BACKEND, read once


def _load() -> ModuleType | None:
    """The core module if it imports and was built against the Pinocchio in use."""
    global _loaded, _reason, _tried
    if _tried:
        return _loaded
    _tried = True
    try:
        import pinocchio  # loads libpinocchio_default first, as the core links against it

        # the optional extension module, by name: it may be missing
        _core = importlib.import_module(f"{__package__}._core")
    except ImportError as exc:
        _reason = f"extjac was installed without its compiled core ({exc})"
        return None
    if pinocchio.__version__ != _core.PINOCCHIO_VERSION:
        _reason = (f"the compiled core was built against Pinocchio {_core.PINOCCHIO_VERSION} but "
                   f"{pinocchio.__version__} is installed; reinstall extjac")
        return None
    _loaded = _core
    return _loaded


def _requested() -> str:
    """The backend asked for: by :func:`use`, else ``EXTJAC_BACKEND``, else "auto"."""
    global _env
    if _selected is not None:
        return _selected
    if _env is not None:
        return _env
    value = os.environ.get("EXTJAC_BACKEND", "").strip().lower()
    if value in ("", "auto"):
        value = "auto"
    elif value not in BACKENDS:
        raise BackendError(f"EXTJAC_BACKEND={os.environ['EXTJAC_BACKEND']!r} is not a backend; "
                           f"valid: {', '.join(BACKENDS)} (or unset for the core where it is built)")
    _env = value
    return value


def core() -> ModuleType | None:
    """The core module when the core is the active backend, else None.

    Raises:
        BackendError: ``EXTJAC_BACKEND`` (or :func:`use`) asks for the core and it is
            unavailable, or names no backend.
    """
    requested = _requested()
    if requested == "python":
        return None
    module = _load()
    if module is None:
        if requested == "core":
            raise BackendError(f"the compiled core was asked for but is unavailable: {_reason}")
        _warn_once()
    return module


def compiled() -> ModuleType | None:
    """The core module where it can be loaded, whichever backend is selected, else None.

    What an object builds its compiled twin with, once, when it is made; its hot
    paths still ask :func:`core` at every call, so the selection stays the caller's.
    """
    return _load()


def _warn_once() -> None:
    global _warned
    if not _warned:
        _warned = True
        warnings.warn(f"{_reason}: running the Python implementation (slower, same results); "
                      "set EXTJAC_BACKEND=python to silence this", ExtjacWarning, stacklevel=3)


def threads() -> int:
    """Threads the core's batched evaluations use (over many configurations at once):
    ``EXTJAC_THREADS`` if set to a positive integer, else one per core."""
    value = os.environ.get("EXTJAC_THREADS", "").strip()
    if value.isdigit() and int(value) > 0:
        return min(int(value), 256)
    return os.cpu_count() or 1


def available() -> bool:
    """Whether the compiled core can be used here."""
    return _load() is not None


def unavailable_reason() -> str | None:
    """Why the core cannot be used, or None if it can."""
    _load()
    return _reason


def active() -> str:
    """The backend the hot paths use now: ``"core"`` or ``"python"``."""
    return "core" if core() is not None else "python"


@contextlib.contextmanager
def use(backend: str) -> Iterator[None]:
    """Run the block with ``backend`` (``"core"`` or ``"python"``), e.g. to compare them.

    Objects made outside the block follow it too: each hot path asks at every call.

    Raises:
        BackendError: An unknown backend, or the core asked for where it is unavailable.
    """
    global _selected
    if backend not in BACKENDS:
        raise BackendError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if backend == "core" and _load() is None:
        raise BackendError(f"the compiled core is unavailable: {_reason}")
    previous, _selected = _selected, backend
    try:
        yield
    finally:
        _selected = previous
