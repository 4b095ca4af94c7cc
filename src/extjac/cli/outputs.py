"""The output files of the commands: checked before any work
(:func:`check_output_files`, :func:`check_output_directory`), and the record of those
written so far that an interruption names (:class:`Outputs`).
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from pathlib import Path

from .._io import check_output_paths
from ..errors import Interrupted, OutputError

__all__ = ["Outputs", "check_output_directory", "check_output_files"]


def check_output_files(**files: str | None) -> None:
    """Refuse, before any work, outputs that cannot be written as asked.

    Args:
        files: {option name with underscores: path or None}.

    Raises:
        OutputError: A path is empty, in a missing directory, a device, a FIFO, a
            directory, or the same file as another output (see
            :func:`extjac._io.check_output_paths`).
    """
    check_output_paths({"--" + option.replace("_", "-"): path for option, path in files.items()})


def check_output_directory(option: str, path: str) -> Path:
    """Refuse, before any work, an output directory that cannot be created or written.

    Nothing is created: the directory (and its missing parents) is made by the command.

    Args:
        option: The option, for the message (``--out``).
        path: The directory.

    Returns:
        The directory as a :class:`~pathlib.Path`.

    Raises:
        OutputError: The path is empty, exists and is not a directory, or its nearest
            existing ancestor is not a writable directory.
    """
    if not path.strip():
        raise OutputError(f"{option}: the path is empty; give a directory name")
    folder = Path(path).expanduser()
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{option} {path}: exists and is not a directory; give a directory")
    ancestor = folder
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"cannot create output directory {path}: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"cannot create output directory {path}: {ancestor} is not writable")
    return folder


class Outputs:
    """The files a command was asked to write, and those written so far.

    An interruption (Ctrl-C, or SIGTERM/SIGHUP, which :func:`extjac.cli.main.main`
    raises as a :class:`KeyboardInterrupt`) inside :meth:`interruptible` becomes an
    :class:`~extjac.errors.Interrupted` that names both lists. The writers are atomic,
    so a file is either complete or untouched; a file replaced since the command
    started counts as written even if the interruption came before :meth:`wrote`
    recorded it (between the writer's rename and the record).

    Example::

        outputs = Outputs("extjac solve", args.plot, args.animate)
        with outputs.interruptible():
            ...
            outputs.wrote(args.plot)
    """

    def __init__(self, what: str, *paths: str | None) -> None:
        """Args:
            what: The command (``extjac solve``), for the message.
            paths: The output files asked for (None: not asked for).
        """
        self.what = what
        self.asked = [str(p) for p in paths if p]
        self.written: list[str] = []
        self._started_ns = time.time_ns()

    def wrote(self, path: str | os.PathLike) -> str:
        """Record ``path`` as written; returns it as text."""
        text = os.fspath(path)
        self.written.append(text)
        return text

    @contextlib.contextmanager
    def interruptible(self) -> Iterator[None]:
        """Turn a :class:`KeyboardInterrupt` into an :class:`~extjac.errors.Interrupted`."""
        try:
            yield
        except KeyboardInterrupt:
            written = self.written + [p for p in self.asked if p not in self.written and self._replaced(p)]
            raise Interrupted(self.what, written=written,
                              not_written=[p for p in self.asked if p not in written]) from None

    def _replaced(self, path: str) -> bool:
        """Whether ``path`` was (atomically) written since the command started."""
        try:
            return os.stat(path).st_mtime_ns >= self._started_ns
        except OSError:
            return False
