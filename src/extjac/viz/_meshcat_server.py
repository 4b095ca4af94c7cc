"""The meshcat server extjac runs as its child (``python -P .../extjac/viz/_meshcat_server.py``).

A :class:`meshcat.servers.zmqserver.ZMQWebSocketBridge` whose web server and ZeroMQ
socket both listen on 127.0.0.1 only. It prints ``zmq_url=...`` and ``web_url=...``
(or one ``error=...`` line) on stdout for its parent, then sends everything it would
print to the null device, and exits as soon as its stdin reaches end of file: the
parent holds the other end of that pipe, so the server goes when the parent goes,
however the parent ends. On Linux the kernel also kills it when the parent dies
(``PR_SET_PDEATHSIG``), if asked to with ``--pdeathsig``.

Only the :mod:`extjac.viz.server` module starts it; it is not a public command. It
is run as a script, not as a module of the package, so that it imports meshcat and
the standard library only (not extjac, Pinocchio, scipy), and it imports nothing of
extjac (hence its own copy of the loopback address).
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from typing import Any

# A script's own folder heads sys.path where -P is not available (Python 3.10): here
# that is extjac/viz, whose meshcat.py would shadow the meshcat package.
if sys.path and os.path.abspath(sys.path[0] or ".") == os.path.dirname(os.path.abspath(__file__)):
    del sys.path[0]

#: The only address the server listens on.
LOOPBACK = "127.0.0.1"
#: prctl(2) option: the signal the kernel sends this process when its parent dies.
_PR_SET_PDEATHSIG = 1
#: Bytes read from stdin at a time while waiting for its end.
_STDIN_CHUNK = 4096


def _die_with_parent(parent_pid: int, pdeathsig: bool) -> None:
    """Be killed with the parent: PR_SET_PDEATHSIG on Linux, and exit at once if the
    parent is already gone (it may die before the signal is armed)."""
    if pdeathsig and sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):  # no prctl: the stdin watch still covers it
            pass
    if os.getppid() != parent_pid:
        os._exit(0)


def _exit_at_end_of_stdin() -> None:
    """Exit the whole process once stdin (the parent's pipe) is closed."""

    def watch() -> None:
        try:
            while os.read(0, _STDIN_CHUNK):
                pass
        finally:
            os._exit(0)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _silence() -> None:
    """Send this process's stdout and stderr to the null device: its parent reads
    only the start-up lines, and nothing else may reach the user's terminal."""
    sys.stdout.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.dup2(devnull, 2)
    os.close(devnull)


def _bridge() -> Any:
    """A meshcat bridge listening on loopback only (HTTP/websocket and ZeroMQ)."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        """meshcat's bridge whose web app binds to loopback, whatever address it is given
        (meshcat calls ``app.listen(port)``, which would listen on every interface)."""

        def make_app(self) -> Any:
            app = super().make_app()
            listen = app.listen

            def listen_on_loopback(port: int, address: str | None = None, **kwargs: Any) -> Any:
                return listen(port, LOOPBACK, **kwargs)

            app.listen = listen_on_loopback
            return app

    return LoopbackBridge(host=LOOPBACK)


def main(argv: list[str] | None = None) -> int:
    """Start the server, report its addresses on stdout and serve until told to stop."""
    parser = argparse.ArgumentParser(prog="extjac.viz._meshcat_server")
    parser.add_argument("--parent", type=int, required=True, help="the parent's process id")
    parser.add_argument("--pdeathsig", action="store_true", help="be killed when the parent thread dies (Linux)")
    args = parser.parse_args(argv)
    _die_with_parent(args.parent, args.pdeathsig)
    _exit_at_end_of_stdin()
    try:
        bridge = _bridge()
    except Exception as exc:
        print(f"error={type(exc).__name__}: {' '.join(str(exc).split())}", flush=True)
        return 1
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    _silence()
    bridge.run()
    return 0


if __name__ == "__main__":
    sys.exit(main())
