"""Where a fit's chunks run: this process, a local Dask cluster, or an existing scheduler.

:func:`open_runner` is a context manager: a local cluster it starts (scheduler and
worker processes listening on 127.0.0.1 only) is closed when the ``with`` block ends,
however it ends; the worker processes also stop on their own within
:data:`DEATH_TIMEOUT` seconds of losing their scheduler (the process that started
them killed by a signal it cannot catch).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from typing import Any

from .._validation import integer
from ..errors import ClusterError, InvalidValueError
from .runners import NO_WORKER_TIMEOUT, ChunkRunner, DaskRunner, InProcess

__all__ = ["CONNECT_TIMEOUT", "DEATH_TIMEOUT", "MAX_WORKERS", "open_runner"]

#: Seconds to wait for a scheduler to answer.
CONNECT_TIMEOUT = 10.0
#: Seconds a worker of a local cluster outlives its scheduler.
DEATH_TIMEOUT = 10.0
#: The most worker processes a local cluster starts.
MAX_WORKERS = 256
#: The loggers of Dask's distributed scheduler: quiet below errors during a fit
#: (a worker's restart is reported by the fit, not by a page of log lines).
_LOGGERS = ("distributed", "distributed.nanny", "distributed.worker", "distributed.scheduler", "distributed.core")


@contextlib.contextmanager
def open_runner(
    workers: int | None = None, scheduler: str | None = None, *, timeout: float = CONNECT_TIMEOUT,
    no_worker_timeout: float = NO_WORKER_TIMEOUT,
) -> Iterator[ChunkRunner]:
    """The runner of a fit's chunks.

    Args:
        workers: Start a local cluster of this many single-threaded worker processes.
        scheduler: The address of a running Dask scheduler (``tcp://host:port``).
        timeout: Seconds to wait for the scheduler (or the local cluster) to answer.
        no_worker_timeout: Seconds a scheduler may be without a worker, before the fit
            and during it.

    Yields:
        :class:`~extjac.cluster.runners.InProcess` without ``workers`` and
        ``scheduler``, else a :class:`~extjac.cluster.runners.DaskRunner`.

    Raises:
        InvalidValueError: Both given, or ``workers`` outside 1..:data:`MAX_WORKERS`.
        ClusterError: Dask is not installed, the scheduler cannot be reached, or no
            worker joins it within ``no_worker_timeout`` seconds.
    """
    if workers is not None and scheduler is not None:
        raise InvalidValueError("give either workers (a local cluster) or scheduler (an existing one), not both")
    if workers is None and scheduler is None:
        yield InProcess()
        return
    _distributed()
    with _quiet():
        if scheduler is not None:
            client = _connect(scheduler, timeout)
            try:
                _wait_for_a_worker(client, scheduler, no_worker_timeout)
                yield DaskRunner(client, scheduler, no_worker_timeout)
            finally:
                client.close()
            return
        count = integer(workers, "workers", minimum=1, maximum=MAX_WORKERS)
        cluster, client = _local_cluster(count, timeout)
        try:
            yield DaskRunner(client, cluster.scheduler_address, no_worker_timeout)
        finally:
            client.close()
            cluster.close()


def _distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise ClusterError("fitting on workers needs Dask's distributed scheduler: install extjac[dask]") from None
    return distributed


def _connect(address: str, timeout: float) -> Any:
    from distributed import Client
    from distributed.comm import get_address_host_port

    try:
        get_address_host_port(address)  # before any connection: a Client that fails half-built lingers
    except (TypeError, ValueError):
        raise InvalidValueError(
            f"--scheduler must be a Dask scheduler's address such as tcp://127.0.0.1:8786, got {address!r}"
        ) from None
    try:
        return Client(address, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ClusterError(
            f"could not reach the Dask scheduler at {address!r} within {timeout:g} s ({reason}); start one "
            "(dask scheduler) or use --workers N for a local cluster"
        ) from None


def _wait_for_a_worker(client: Any, address: str, timeout: float) -> None:
    """Return once the scheduler has a worker.

    Raises:
        ClusterError: None joined within ``timeout`` seconds.
    """
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:
        raise ClusterError(
            f"the Dask scheduler at {address!r} has no worker (none joined within {timeout:g} s); start some "
            f"(dask worker {address}) or use --workers N for a local cluster; nothing was saved"
        ) from None


def _local_cluster(workers: int, timeout: float) -> tuple[Any, Any]:
    """A scheduler and ``workers`` single-threaded worker processes on 127.0.0.1."""
    from distributed import Client, LocalCluster

    # distributed sets OMP_NUM_THREADS and the like in this process's environment for the
    # workers it spawns and leaves them there: every later subprocess of ours would run
    # single-threaded; the workers get theirs through ``env``
    saved = dict(os.environ)
    try:
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
            dashboard_address=None, scheduler_kwargs={"dashboard": False},  # no web page, no fixed port
            silence_logs=logging.ERROR, death_timeout=DEATH_TIMEOUT,
            # one thread each: the workers share the cores, not the core's batches
            env={"EXTJAC_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"},
        )
    finally:
        os.environ.clear()
        os.environ.update(saved)
    try:
        client = Client(cluster, timeout=timeout, set_as_default=False)
        client.wait_for_workers(workers, timeout=max(timeout, 60.0))
    except BaseException:
        cluster.close()
        raise
    return cluster, client


@contextlib.contextmanager
def _quiet() -> Iterator[None]:
    loggers = [logging.getLogger(name) for name in _LOGGERS]
    levels = [logger.level for logger in loggers]
    for logger in loggers:
        logger.setLevel(logging.ERROR)
    try:
        yield
    finally:
        for logger, level in zip(loggers, levels, strict=True):
            logger.setLevel(level)
