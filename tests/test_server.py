"""The meshcat server child process: loopback only, and gone with extjac however it ends.

Every check reads the operating system's socket and process tables (psutil): the
listening sockets of the whole process tree, and which of its processes are left.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import psutil
import pytest

from extjac.cli import main
from extjac.errors import InvalidValueError, ViewerError
from extjac.viz import server as server_module
from extjac.viz.meshcat import build_animation
from extjac.viz.server import MeshcatServer
from helpers import terminal_signals

pytestmark = pytest.mark.skipif(os.name != "posix", reason="process groups and signals are POSIX")

LOOPBACK = {"127.0.0.1", "::1"}
#: Seconds any wait below may take before the test fails.
WAIT_S = 60.0
#: The animate command: one method, the paper's Problem 1 (a quick solve).
SERVE = ["animate", "--methods", "pinv", "--serve"]


def wait_until(predicate, what, timeout=WAIT_S):
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f"timed out waiting until {what}")
        time.sleep(0.02)


def tree(pid):
    """The process and all its descendants."""
    root = psutil.Process(pid)
    return [root, *root.children(recursive=True)]


def listening(processes):
    """(pid, ip, port) of every listening inet socket of the processes."""
    found = []
    for p in processes:
        with contextlib.suppress(psutil.NoSuchProcess):
            found += [(p.pid, c.laddr.ip, c.laddr.port) for c in p.net_connections(kind="inet")
                      if c.status == psutil.CONN_LISTEN]
    return found


def loopback_ports(processes):
    """The ports the processes listen on, after checking that there is one and all are on loopback."""
    sockets = listening(processes)
    assert sockets, "nothing listens"
    assert {ip for _, ip, _ in sockets} <= LOOPBACK, f"listening beyond loopback: {sockets}"
    return {port for _, _, port in sockets}


def alive(p):
    """Whether a process (the very one: psutil checks its start time) still runs."""
    try:
        return p.is_running() and p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def all_gone(processes, ports):
    """No process of the tree is left, and none of them listens on the ports."""
    wait_until(lambda: not any(alive(p) for p in processes), "every process of the tree has exited")
    pids = {p.pid for p in processes}
    left = [c for c in psutil.net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN and c.laddr.port in ports and c.pid in pids]
    assert not left, f"still listening: {left}"


def read_line(proc, timeout=WAIT_S):
    """One line of a child's stdout, waiting at most ``timeout`` s."""
    data = b""
    deadline = time.monotonic() + timeout
    while not data.endswith(b"\n"):
        ready, _, _ = select.select([proc.stdout], [], [], max(0.0, deadline - time.monotonic()))
        if not ready:
            pytest.fail(f"no line from {proc.args} within {timeout} s (got {data!r})")
        chunk = os.read(proc.stdout.fileno(), 1)
        if not chunk:
            pytest.fail(f"{proc.args} ended its output early (exit {proc.wait()}): {data!r}")
        data += chunk
    return data.decode()


@contextlib.contextmanager
def command(*argv, **popen):
    """A process in a session of its own (as a terminal's foreground job), killed at the end."""
    popen.setdefault("stdin", subprocess.DEVNULL)
    proc = subprocess.Popen([sys.executable, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, preexec_fn=terminal_signals, **popen)
    try:
        yield proc
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=WAIT_S)


@contextlib.contextmanager
def serving():
    """``extjac animate --serve`` as a real process, once its viewer is up: (proc, its tree, ports)."""
    with command("-m", "extjac", *SERVE) as proc:
        line = read_line(proc)
        assert line.startswith("meshcat viewer at http://127.0.0.1:") and line.endswith("(Ctrl-C to stop)\n")
        processes = tree(proc.pid)
        assert len(processes) == 2, processes  # extjac and its server
        yield proc, processes, loopback_ports(processes)


# ------------------------------------------------------------------ the owner, in this process


def test_server_listens_on_loopback_and_stops():
    with MeshcatServer() as server:
        assert server.running and server.web_url.startswith("http://127.0.0.1:")
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
        children = psutil.Process().children(recursive=True)
        assert [c.pid for c in children] == [server.pid]
        ports = loopback_ports(tree(os.getpid()))
        assert {int(server.web_url.split(":")[2].split("/")[0]), int(server.zmq_url.rsplit(":", 1)[1])} <= ports
    assert not server.running
    all_gone(children, ports)
    server.close()  # again: nothing to do
    assert not psutil.Process().children(recursive=True)


def test_a_live_scene_is_on_loopback_and_close_stops_it(polycrank_robot, problem1_trajectories):
    scene = build_animation(polycrank_robot, problem1_trajectories, seconds=0.5)
    try:
        children = psutil.Process().children(recursive=True)
        assert [c.pid for c in children] == [scene.server.pid]
        ports = loopback_ports(tree(os.getpid()))
    finally:
        scene.close()
    all_gone(children, ports)


def test_the_socket_check_sees_other_addresses():
    """A socket listening anywhere but 127.0.0.1 or ::1 fails the check (127.0.0.2:
    another address, though one that reaches no other machine)."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.2", 0))
        sock.listen()
        with pytest.raises(AssertionError, match="listening beyond loopback"):
            loopback_ports([psutil.Process()])


def test_start_up_timeout_stops_the_child():
    with pytest.raises(ViewerError, match=r"did not report its address within 1e-06 s"):
        MeshcatServer(timeout=1e-6)
    assert not psutil.Process().children(recursive=True)
    with pytest.raises(InvalidValueError, match="timeout must be positive and finite, got 0"):
        MeshcatServer(timeout=0)


# ------------------------------------------------------------------ extjac animate --serve


def test_ctrl_c_while_serving_exits_130_and_stops_the_server():
    with serving() as (proc, processes, ports):
        os.killpg(proc.pid, signal.SIGINT)  # a terminal's Ctrl-C: the foreground process group
        out, err = proc.communicate(timeout=WAIT_S)
        assert proc.returncode == 130
        assert err.decode().splitlines() == ["extjac: interrupted during serving the animation"]
        assert out == b""  # nothing after the viewer's line
    all_gone(processes, ports)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGKILL], ids=lambda s: s.name)
def test_extjac_ended_by_a_signal_leaves_no_server(sig):
    with serving() as (proc, processes, ports):
        os.kill(proc.pid, sig)  # extjac alone
        proc.wait(timeout=WAIT_S)
        all_gone(processes, ports)


def test_a_short_serve_ends_normally():
    with command("-m", "extjac", *SERVE, "--serve-seconds", "2") as proc:
        read_line(proc)
        processes = tree(proc.pid)
        ports = loopback_ports(processes)
        assert proc.wait(timeout=WAIT_S) == 0
    all_gone(processes, ports)


# ------------------------------------------------------------------ static export


def test_static_export_leaves_no_process(tmp_path, capsys):
    page = tmp_path / "anim.html"
    assert main(["animate", "--methods", "pinv", "--out", str(page)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {page} (")
    assert "extjac-viewer" in page.read_text()
    assert not psutil.Process().children(recursive=True)


def test_static_export_starts_no_server(tmp_path):
    """A static page is made without a server: the export's process starts no child
    and listens on no socket while it runs."""
    page = tmp_path / "anim.html"
    seen, children = [], set()
    with command("-m", "extjac", "animate", "--out", str(page)) as proc:
        while proc.poll() is None:
            with contextlib.suppress(psutil.NoSuchProcess):
                processes = tree(proc.pid)
                children |= {p.pid for p in processes if p.pid != proc.pid}
                seen += listening(processes)
            time.sleep(0.01)
        assert proc.returncode == 0, proc.stderr.read()
    assert not seen and not children, (seen, children)
    assert page.stat().st_size > 100_000


# ------------------------------------------------------------------ each safety net alone


PARENT = textwrap.dedent("""
    import sys, threading, time
    from extjac.viz.server import MeshcatServer
    servers = []
    starter = threading.Thread(target=lambda: servers.append(MeshcatServer()))
    starter.start()
    starter.join()
    print(servers[0].pid, flush=True)
    time.sleep(600)
""")


def test_end_of_stdin_alone_stops_the_child():
    """Started from a thread that has ended (so no parent-death signal): SIGKILL of the
    parent closes the child's stdin, and the child exits."""
    with command("-c", PARENT) as proc:
        child = psutil.Process(int(read_line(proc)))
        assert "--pdeathsig" not in child.cmdline()
        ports = loopback_ports([child])
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=WAIT_S)
        all_gone([child], ports)


SERVER_SCRIPT = Path(server_module.__file__).with_name("_meshcat_server.py")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_parent_death_signal_alone_stops_the_child():
    """The child's stdin kept open by someone else: the kernel's parent-death signal
    still kills it when its parent dies."""
    intermediate = textwrap.dedent(f"""
        import os, subprocess, sys, time
        child = subprocess.Popen([sys.executable, {str(SERVER_SCRIPT)!r}, "--parent",
                                  str(os.getpid()), "--pdeathsig"], stdout=subprocess.PIPE)
        print(child.pid, child.stdout.readline().decode().strip(), flush=True)
        time.sleep(600)
    """)
    # stdin=PIPE held here: the child inherits it and never sees its end while this test runs
    with command("-c", intermediate, stdin=subprocess.PIPE) as proc:
        pid, address = read_line(proc).split()
        assert address.startswith("zmq_url=tcp://127.0.0.1:")
        child = psutil.Process(int(pid))
        ports = loopback_ports([child])
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=WAIT_S)
        all_gone([child], ports)
