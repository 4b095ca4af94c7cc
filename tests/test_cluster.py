"""Fits on a real Dask cluster: a scheduler and workers as separate processes on 127.0.0.1.

The coefficients do not depend on who computed which chunk; a worker that dies has
its chunks computed by the others; a scheduler that cannot be reached, or that loses
every worker, ends the fit with one clear message and no file.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import psutil
import pytest

from extjac import FrameTaskMap, load_robot
from extjac.augmenters import FitOptions, MonomialBasis, fit_variational
from extjac.cli import main
from extjac.cluster import DaskRunner, InProcess, dumps_kinematic, open_runner
from extjac.errors import ClusterError
from extjac.quadrature import GaussRule, Region

PANDA = ["--robot", "panda", "--lock", "panda_finger_joint1", "panda_finger_joint2", "--frame", "panda_hand"]


class Cluster:
    """A scheduler and its workers, each its own process, listening on 127.0.0.1."""

    def __init__(self, tmp: Path, workers: int, nanny: bool):
        self.file = tmp / "scheduler.json"
        python = [sys.executable, "-m"]
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        self.processes = [subprocess.Popen(
            [*python, "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(self.file)], **quiet)]
        deadline = time.monotonic() + 60
        while not (self.file.exists() and self.file.stat().st_size) and time.monotonic() < deadline:
            time.sleep(0.1)
        self.address = json.loads(self.file.read_text())["address"]
        env = dict(os.environ, EXTJAC_THREADS="1")
        for _ in range(workers):
            self.processes.append(subprocess.Popen(
                [*python, "distributed.cli.dask_worker", "--scheduler-file", str(self.file), "--nthreads", "1",
                 "--host", "127.0.0.1", "--no-dashboard", "--nanny" if nanny else "--no-nanny"], env=env, **quiet))
        from distributed import Client

        with Client(self.address, timeout=30, set_as_default=False) as client:
            if workers:
                client.wait_for_workers(workers, timeout=90)

    def close(self) -> None:
        for p in self.processes:
            with contextlib.suppress(ProcessLookupError):
                p.terminate()
        for p in self.processes:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


@contextlib.contextmanager
def cluster(tmp: Path, workers: int = 2, nanny: bool = True) -> Iterator[Cluster]:
    c = Cluster(tmp, workers, nanny)
    try:
        yield c
    finally:
        c.close()


@pytest.fixture(scope="module")
def shared_cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Cluster]:
    with cluster(tmp_path_factory.mktemp("dask")) as c:
        yield c


def _fit(capsys: pytest.CaptureFixture[str], tmp_path: Path, name: str, *extra: str) -> dict:
    out = tmp_path / f"{name}.json"
    assert main(["fit", *PANDA, "--degree", "2", "--out", str(out), "--json", *extra]) == 0
    summary = json.loads(capsys.readouterr().out)
    return {"coefficients": np.array(json.loads(out.read_text())["coefficients"]), "summary": summary}


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_a_fit_through_a_scheduler_equals_the_single_process_fit(shared_cluster, capsys, tmp_path):
    """Two worker processes of a scheduler started apart, reached through --scheduler:
    the same coefficients as the fit in this process, to 1e-12 relative."""
    alone = _fit(capsys, tmp_path, "alone")
    far = _fit(capsys, tmp_path, "far", "--scheduler", shared_cluster.address)
    assert _relative(far["coefficients"], alone["coefficients"]) <= 1e-12
    assert far["summary"]["error"] == pytest.approx(alone["summary"]["error"], rel=1e-12)


def test_a_local_cluster_of_two_workers_equals_the_single_process_fit(capsys, tmp_path):
    """--workers 2 starts a scheduler and two worker processes on 127.0.0.1: the same
    coefficients. (The command runs as its own process, as a user runs it: Python's
    multiprocessing keeps a helper process until the interpreter that used it exits.)"""
    alone = _fit(capsys, tmp_path, "alone")
    out = tmp_path / "local.json"
    done = subprocess.run([sys.executable, "-m", "extjac", "fit", *PANDA, "--degree", "2", "--workers", "2",
                           "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    local = np.array(json.loads(out.read_text())["coefficients"])
    assert _relative(local, alone["coefficients"]) <= 1e-12


def _marked(mark: str) -> list[psutil.Process]:
    """The live processes whose environment carries ``mark`` (a command and its children)."""
    found = []
    for p in psutil.process_iter():
        with contextlib.suppress(psutil.Error):
            if p.environ().get("EXTJAC_TEST_MARK") == mark and p.status() != psutil.STATUS_ZOMBIE:
                found.append(p)
    return found


@pytest.mark.parametrize("ending", ["finishes", "SIGTERM"])
def test_a_local_cluster_never_outlives_its_command(tmp_path, ending):
    """``extjac fit --workers 2`` as its own process: once it ends, finished or killed by
    SIGTERM mid-fit, none of its scheduler's or workers' processes is left, and the
    workers listened on 127.0.0.1 only."""
    mark = f"{os.getpid()}-{ending}"
    env = dict(os.environ, EXTJAC_TEST_MARK=mark)
    degree = "2" if ending == "finishes" else "4"
    command = [sys.executable, "-m", "extjac", "fit", *PANDA, "--degree", degree, "--workers", "2",
               "--out", str(tmp_path / "f.json")]
    proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while ending == "SIGTERM" and len(_marked(mark)) < 4 and time.monotonic() < deadline:
        time.sleep(0.2)  # the command, its workers' nannies and workers are up
    if ending == "SIGTERM":
        addresses = {c.laddr.ip for p in _marked(mark) for c in _connections(p) if c.status == psutil.CONN_LISTEN}
        assert addresses and addresses <= {"127.0.0.1"}, addresses
        proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == (0 if ending == "finishes" else 143), err.decode()
    if ending == "SIGTERM":
        assert not (tmp_path / "f.json").exists()
    deadline = time.monotonic() + 30
    while _marked(mark) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not _marked(mark), [p.cmdline() for p in _marked(mark)]


def _connections(p: psutil.Process) -> list:
    with contextlib.suppress(psutil.Error):
        return p.net_connections(kind="tcp")
    return []


def _panda_task() -> FrameTaskMap:
    robot = load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    return FrameTaskMap(robot, "panda_hand", "log")


def _region(task: FrameTaskMap) -> Region:
    return Region.around(task.reference, 0.3, task.robot.lower_limits, task.robot.upper_limits)


def test_a_worker_killed_mid_fit_has_its_chunks_computed_again(tmp_path):
    """SIGKILL one of two workers (no nanny: it stays dead) after the first chunk: the
    other computes the rest and the coefficients are those of the fit in this process."""
    task, basis, rule = _panda_task(), MonomialBasis.full(7, 2), GaussRule(3)
    region = _region(task)
    alone = fit_variational(task, region, basis, rule, options=FitOptions(chunk_size=16), runner=InProcess())
    with cluster(tmp_path, 2, nanny=False) as c, open_runner(scheduler=c.address) as runner:
        assert isinstance(runner, DaskRunner)
        pids = list(runner.client.run(os.getpid).values())
        killed: list[int] = []

        def progress(done: int, total: int) -> None:
            if not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        far = fit_variational(task, region, basis, rule, options=FitOptions(chunk_size=16), runner=runner,
                              progress=progress)
        assert killed and far.system.n_points == alone.system.n_points
    assert _relative(far.augmenter.coefficients, alone.augmenter.coefficients) <= 1e-12


def test_a_cluster_that_loses_every_worker_fails_the_fit_with_a_message(tmp_path):
    task = _panda_task()
    region = _region(task)
    with cluster(tmp_path, 1, nanny=False) as c, open_runner(scheduler=c.address) as runner:
        pid = next(iter(runner.client.run(os.getpid).values()))
        short = DaskRunner(runner.client, c.address, no_worker_timeout=2.0)

        def progress(done: int, total: int) -> None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)

        # the scheduler sees the worker go (its job is lost with it) or waits for one in vain
        lost = r"(lost every worker holding the fit's job|has had no worker for 2 s) with \d+ of \d+ chunks left"
        with pytest.raises(ClusterError, match=lost + "; the fit was abandoned and nothing was saved"):
            fit_variational(task, region, MonomialBasis.full(7, 2), GaussRule(3), options=FitOptions(chunk_size=16),
                            runner=short, progress=progress)


def test_an_unreachable_scheduler_is_one_line_exit_2_and_no_file(capsys, tmp_path):
    out = tmp_path / "never.json"
    code = main(["fit", *PANDA, "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and not out.exists()
    assert len(err) == 1 and "could not reach the Dask scheduler at 'tcp://127.0.0.1:9'" in err[0]
    assert "--workers N" in err[0] and "Traceback" not in err[0]


def test_a_garbled_scheduler_address_is_one_line_exit_2(capsys, tmp_path):
    out = tmp_path / "never.json"
    assert main(["fit", *PANDA, "--out", str(out), "--scheduler", "garbage"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == ("extjac: error: --scheduler must be a Dask scheduler's address such as tcp://127.0.0.1:8786, "
                       "got 'garbage'") and not out.exists()


def test_a_scheduler_without_workers_is_refused_before_the_fit(tmp_path):
    with cluster(tmp_path, 0) as c, pytest.raises(ClusterError, match=r"has no worker \(none joined within 2 s\)"), \
            open_runner(scheduler=c.address, no_worker_timeout=2.0):
        pass


def test_workers_and_scheduler_exclude_each_other(capsys, tmp_path):
    code = main(["fit", *PANDA, "--out", str(tmp_path / "x.json"), "--workers", "2", "--scheduler", "tcp://x:1"])
    assert code == 2 and "not allowed with argument" in capsys.readouterr().err


def test_the_job_travels_without_the_meshes():
    """A worker gets the kinematic model only: Panda's job pickles to well under a
    megabyte (its meshes alone are hundreds), and computes the same chunk."""
    import pickle

    from extjac.augmenters.ritz import plan_ritz

    task = _panda_task()
    assert task.robot.visual_model.ngeoms > 0
    from extjac.augmenters.region_check import regular_codistribution

    chosen = regular_codistribution(task, _region(task), None)
    plan = plan_ritz(chosen, _region(task), MonomialBasis.full(7, 2), GaussRule(3),
                     FitOptions(chunk_size=64, polynomials="monomial"))
    payload = dumps_kinematic(plan.job)
    assert len(payload) < 1 << 20
    back = pickle.loads(payload)
    assert back.codistribution.task_map.robot.visual_model.ngeoms == 0
    a, b = plan.job.chunk(2), back.chunk(2)
    assert np.array_equal(a.moments, b.moments) and a.omega_norm_sq == b.omega_norm_sq


def test_a_local_cluster_leaves_this_process_environment_as_it_was():
    """distributed sets OMP_NUM_THREADS and the like for the workers it spawns; the
    process that started the cluster (and its later subprocesses) keeps its own. (In a
    process of its own: multiprocessing's helper process lives as long as its interpreter.)"""
    child = """
import os
from extjac.cluster import open_runner
before = dict(os.environ)
with open_runner(workers=1) as runner:
    inside = dict(os.environ) == before and runner.workers == 1
print(inside, dict(os.environ) == before)
"""
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS")}
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "True"]
