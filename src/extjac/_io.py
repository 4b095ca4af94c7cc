"""Reading input files within bounds, and writing output files safely: never a half-written file."""

from __future__ import annotations

import contextlib
import json
import os
import stat
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputFileError, OutputError

#: The largest input file read (bytes): far above any URDF or augmenter file, far below memory.
MAX_INPUT_BYTES = 64 * 2**20


def _kind(mode: int) -> str:
    """What a non-regular file is, in words."""
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def read_input_bytes(path: str | os.PathLike, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes.

    The file is opened without blocking and checked before it is read, so a FIFO, a
    device (``/dev/zero``) or a symlink to one is refused at once instead of blocking or
    filling memory.

    Raises:
        InputFileError: The file is missing, unreadable, not a regular file or too large.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputFileError(path, "file not found") from None
    except OSError as exc:
        raise InputFileError(path, f"cannot be read: {exc.strerror or exc}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise InputFileError(path, f"is {_kind(mode)}; expected a regular file")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise InputFileError(path, f"cannot be read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if size > limit:
        raise InputFileError(path, f"is larger than the limit of {limit} bytes")
    return b"".join(chunks)


def read_input_text(path: str | os.PathLike, limit: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes (see :func:`read_input_bytes`).

    Raises:
        InputFileError: As :func:`read_input_bytes`, or the bytes are not UTF-8.
    """
    data = read_input_bytes(path, limit)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError(Path(path), f"is not UTF-8 text (byte {exc.start})") from None


#: Where no output file belongs: kernel and device file systems (``/dev/stdout`` is
#: ``/proc/self/fd/1``, a pipe or the terminal).
SYSTEM_TREES = (Path("/proc"), Path("/sys"), Path("/dev"))


def check_output_path(path: str | os.PathLike, what: str = "output") -> Path:
    """The real path an output will be written to, refusing what cannot hold a file.

    A symlink is followed (the file it points to is replaced, not the link).

    Raises:
        OutputError: The path is empty; its directory is missing, not a directory or
            not writable; it names a directory, a device, a FIFO or a socket (or a
            symlink to one), a file under /proc, /sys or /dev, or the command's own
            standard input, output or error.
    """
    text = os.fspath(path)
    if not str(text).strip():
        raise OutputError(f"{what}: the path is empty; give a file name")
    given = Path(text).expanduser()
    real = Path(os.path.realpath(given))
    via = f" (a symlink to {real})" if given.is_symlink() else ""
    system = [tree for tree in SYSTEM_TREES if real == tree or tree in real.parents]
    if system:
        raise OutputError(f"{what} {text}{via}: is in {system[0]}, a kernel or device file system; "
                          "outputs must be regular files")
    _check_folder(real.parent, f"{what} {text}{via}")
    try:
        st = os.stat(real)
    except FileNotFoundError:
        return real
    except OSError as exc:
        raise OutputError(f"{what} {text}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{what} {text}{via}: is {_kind(st.st_mode)}; outputs must be regular files")
    if _is_standard_stream(st):
        raise OutputError(f"{what} {text}: is this command's own standard input, output or error; "
                          "give a file of its own")
    return real


def _check_folder(folder: Path, where: str) -> None:
    """The folder of an output exists, is a directory and can be written."""
    if not folder.exists():
        raise OutputError(f"{where}: directory {folder} does not exist")
    if not folder.is_dir():
        raise OutputError(f"{where}: {folder} is not a directory")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(f"{where}: directory {folder} is not writable")


def _is_standard_stream(st: os.stat_result) -> bool:
    """Whether ``st`` is the file behind stdin, stdout or stderr (a redirection)."""
    for fd in (0, 1, 2):
        try:
            other = os.fstat(fd)
        except OSError:
            continue
        if (other.st_dev, other.st_ino) == (st.st_dev, st.st_ino):
            return True
    return False


def check_output_paths(paths: Mapping[str, str | os.PathLike | None]) -> dict[str, Path]:
    """:func:`check_output_path` for each {what: path} (None: not asked for), and no file twice.

    Raises:
        OutputError: As :func:`check_output_path`, or two outputs are the same file.
    """
    real: dict[str, Path] = {}
    for what, path in paths.items():
        if path is None:
            continue
        target = check_output_path(path, what)
        twice = [other for other, p in real.items() if p == target]
        if twice:
            raise OutputError(f"{twice[0]} and {what} are the same file {path}; give each output its own path")
        real[what] = target
    return real


def to_jsonable(value: Any) -> Any:
    """Numpy arrays and scalars (nested in dicts, lists, tuples) as plain JSON values."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename.

    Raises:
        OutputError: The folder does not exist or cannot be written.
    """
    return write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename.

    Raises:
        OutputError: The folder does not exist or cannot be written, or ``path`` is not
            a regular file (see :func:`check_output_path`).
    """
    path = check_output_path(path, "cannot write")
    folder = path.parent
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600 files; outputs follow the umask
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise OutputError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise
    return path


def write_json_atomic(path: str | os.PathLike, doc: Any) -> Path:
    """Write ``doc`` as indented JSON to ``path`` atomically."""
    return write_text_atomic(path, json.dumps(doc, indent=1) + "\n")


def ensure_directory(path: str | os.PathLike) -> Path:
    """Create an output directory (and its parents) or raise :class:`OutputError`."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create output directory {path}: {exc.strerror or exc}") from None
    if not os.access(path, os.W_OK):
        raise OutputError(f"output directory {path} is not writable")
    return path
