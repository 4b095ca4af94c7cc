"""The one owner of extjac's meshcat server: a child process on loopback that never
outlives extjac.

:class:`MeshcatServer` starts the script ``extjac/viz/_meshcat_server.py`` — meshcat's
ZeroMQ/websocket bridge with its web server and its ZeroMQ socket on 127.0.0.1 only —
reads the two addresses it reports, and stops it on :meth:`MeshcatServer.close`
(also a context manager, and registered with :mod:`atexit`). The child goes with
extjac on every path:

* a normal exit, an exception or Ctrl-C: ``close()`` (directly, from ``finally`` or
  from ``atexit``) terminates the child's process group, then kills it, and reaps it;
* extjac killed outright (SIGTERM without a handler, SIGKILL): the child exits when
  its stdin — a pipe whose other end only extjac holds — reaches end of file, and on
  Linux the kernel kills it as well (``PR_SET_PDEATHSIG``, armed when the server is
  started from the main thread: the kernel ties it to the starting thread).

The child runs in a session (so a process group) of its own: a Ctrl-C at the
terminal reaches extjac alone, which then stops the server in order. Its output
never reaches the terminal: stderr goes to the null device and stdout is read by
the owner up to the addresses.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import TracebackType
from typing import IO

from .._validation import positive
from ..errors import ViewerError

__all__ = ["LOOPBACK", "START_TIMEOUT_S", "STOP_TIMEOUT_S", "MeshcatServer"]

#: The only address the server listens on.
LOOPBACK = "127.0.0.1"
#: Seconds the child has to report its addresses (it imports tornado, zmq and meshcat).
START_TIMEOUT_S = 30.0
#: Seconds the child has to exit after SIGTERM before it is killed.
STOP_TIMEOUT_S = 2.0
#: Lines of the child's stdout read while waiting for its addresses.
MAX_STARTUP_LINES = 200
#: Bytes of one such line kept.
MAX_LINE_BYTES = 4096

_ZMQ_PREFIX = f"tcp://{LOOPBACK}:"
_WEB_PREFIX = f"http://{LOOPBACK}:"


class MeshcatServer:
    """A meshcat server child process on 127.0.0.1, stopped with :meth:`close`.

    Starting it blocks until the child reports where it listens.

    Args:
        timeout: Seconds to wait for the child's addresses (s, positive).

    Attributes:
        zmq_url: Its ZeroMQ address (``tcp://127.0.0.1:PORT``), for
            ``meshcat.Visualizer(zmq_url=...)``.
        web_url: Its viewer's web address (``http://127.0.0.1:PORT/static/``).

    Raises:
        InvalidValueError: A timeout that is not positive and finite.
        ViewerError: The child cannot be started, fails, or does not report its
            addresses in time (it is stopped first).
    """

    def __init__(self, timeout: float = START_TIMEOUT_S) -> None:
        limit = positive(timeout, "timeout")
        self.zmq_url = ""
        self.web_url = ""
        self._proc: subprocess.Popen[bytes] | None = None
        self._closed = False
        atexit.register(self.close)
        try:
            self._proc = _spawn()
            self.zmq_url, self.web_url = _read_addresses(self._proc, limit)
        except BaseException:
            self.close()
            raise

    @property
    def pid(self) -> int | None:
        """The child's process id (None if it was never started)."""
        return None if self._proc is None else self._proc.pid

    @property
    def running(self) -> bool:
        """Whether the child is still running."""
        return self._proc is not None and self._proc.poll() is None

    def close(self) -> None:
        """Stop the child and reap it; safe to call again, from any exit path.

        Closing its stdin asks it to exit; its process group is then sent SIGTERM and,
        after :data:`STOP_TIMEOUT_S` s, SIGKILL.
        """
        if self._closed:
            return
        proc = self._proc
        if proc is not None:
            if proc.stdin is not None:
                with contextlib.suppress(OSError):
                    proc.stdin.close()
            # poll() reaps an exited child; until then its pid (the group's id) stays ours
            if proc.poll() is None:
                _signal_group(proc, kill=False)
                try:
                    proc.wait(STOP_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    _signal_group(proc, kill=True)
                    proc.wait()
        self._closed = True
        atexit.unregister(self.close)

    def __enter__(self) -> MeshcatServer:
        return self

    def __exit__(self, kind: type[BaseException] | None, value: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()

    def __repr__(self) -> str:
        state = "running" if self.running else "stopped"
        return f"MeshcatServer({self.web_url or 'not started'}, pid={self.pid}, {state})"


def _command() -> list[str]:
    """The child's command line: this interpreter and environment, with the working
    directory kept off ``sys.path`` where Python allows it (``-P``), so that no file
    there shadows a module the server imports."""
    if not sys.executable:
        raise ViewerError("cannot start the meshcat server: no Python interpreter (sys.executable is empty)")
    flags = ["-P"] if sys.version_info >= (3, 11) else []
    script = Path(__file__).with_name("_meshcat_server.py")
    command = [sys.executable, *flags, str(script), "--parent", str(os.getpid())]
    if threading.current_thread() is threading.main_thread():
        command.append("--pdeathsig")  # the kernel ties it to this thread: only the main one lives as long
    return command


def _spawn() -> subprocess.Popen[bytes]:
    """Start the child: stdin a pipe it watches for end of file, stdout a pipe for its
    addresses, stderr the null device, in its own session (so its own process group)."""
    command = _command()
    # a new session on POSIX, a new process group elsewhere: no terminal Ctrl-C reaches it
    posix = os.name == "posix"
    flags = 0 if posix else getattr(subprocess, "CREATE_NEW_PROCESS_GROUP", 0)
    try:
        return subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                close_fds=True, start_new_session=posix,
                                creationflags=flags)
    except OSError as exc:
        raise ViewerError(f"cannot start the meshcat server: {exc}") from None


def _read_addresses(proc: subprocess.Popen[bytes], timeout: float) -> tuple[str, str]:
    """The (ZeroMQ, web) addresses the child reports within ``timeout`` s, both on loopback."""
    assert proc.stdout is not None
    lines: queue.Queue[str | None] = queue.Queue()
    reader = threading.Thread(target=_read_lines, args=(proc.stdout, lines), name="meshcat-start", daemon=True)
    reader.start()
    found: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    while "web_url" not in found:
        try:
            line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            raise ViewerError(f"the meshcat server did not report its address within {timeout:g} s") from None
        if line is None:
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(STOP_TIMEOUT_S)
            code = proc.poll()
            if code is None:  # still running: it said too much or its pipe failed (the owner stops it)
                raise ViewerError(f"the meshcat server sent no address in its first {MAX_STARTUP_LINES} lines")
            raise ViewerError(f"the meshcat server exited (code {code}) before reporting its address")
        key, _, value = line.partition("=")
        if key == "error":
            raise ViewerError(f"cannot start the meshcat server: {value}")
        if key in ("zmq_url", "web_url"):
            found[key] = value
    zmq_url, web_url = found.get("zmq_url", ""), found["web_url"]
    if not zmq_url.startswith(_ZMQ_PREFIX) or not web_url.startswith(_WEB_PREFIX):
        raise ViewerError(f"the meshcat server is not on loopback only: zmq {zmq_url!r}, web {web_url!r}; "
                          f"expected {_ZMQ_PREFIX}PORT and {_WEB_PREFIX}PORT")
    return zmq_url, web_url


def _read_lines(stream: IO[bytes], lines: queue.Queue[str | None]) -> None:
    """Pass the child's stdout lines on until its web address or an error (None at its
    end), then close the pipe: this thread alone reads and closes it."""
    try:
        for _ in range(MAX_STARTUP_LINES):
            raw = stream.readline(MAX_LINE_BYTES)
            if not raw:
                break
            line = raw.decode("utf-8", "replace").strip()
            lines.put(line)
            if line.startswith(("web_url=", "error=")):
                return
        lines.put(None)
    except (OSError, ValueError):
        lines.put(None)
    finally:
        with contextlib.suppress(OSError):
            stream.close()


def _signal_group(proc: subprocess.Popen[bytes], *, kill: bool) -> None:
    """SIGTERM (or SIGKILL) to the child's process group; the child alone off POSIX."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        if os.name == "posix":
            os.killpg(proc.pid, signal.SIGKILL if kill else signal.SIGTERM)
        elif kill:
            proc.kill()
        else:
            proc.terminate()
