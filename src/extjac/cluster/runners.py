"""Who computes a fit's chunks: this process, or the workers of a Dask cluster.

A :class:`~extjac.augmenters.ritz_moments.ChunkRunner` takes a
:class:`~extjac.augmenters.ritz_moments.MomentJob` and returns the sums of all its
chunks, added in the order of the chunks' indices: the same numbers whoever computed
which chunk. :class:`~extjac.augmenters.ritz_moments.InProcess` (defined beside the
job, re-exported here) computes them one after the other; :class:`DaskRunner` sends
the job once to every worker (the robot without its meshes: the kinematics is all a
chunk needs) and the chunk indices as tasks, so the points are made on the workers.
"""

from __future__ import annotations

import dataclasses
import functools
import io
import pickle
import time
from typing import Any

from ..augmenters.ritz_moments import ChunkRunner, ChunkSums, InProcess, MomentJob, Progress
from ..errors import ClusterError
from ..robot import Robot

__all__ = ["ChunkRunner", "DaskRunner", "InProcess", "dumps_kinematic"]

#: Seconds a fit waits while the scheduler has no worker before it gives up.
NO_WORKER_TIMEOUT = 60.0
#: How many times a chunk whose result was lost with its worker is submitted again.
MAX_RESUBMITS = 3
#: Seconds between looks at the scheduler while no chunk finishes.
_POLL = 1.0

class DaskRunner(ChunkRunner):
    """The chunks as tasks of a Dask cluster (``dask.distributed``).

    A worker that dies has its chunks computed again by the others (the scheduler's
    own retries); a chunk that kills workers repeatedly, a scheduler that goes away
    or no worker for :data:`NO_WORKER_TIMEOUT` seconds ends the fit with a
    :class:`~extjac.errors.ClusterError`. An error raised by a chunk (e.g. a
    singular ω) reaches the caller as it is.

    Args:
        client: A connected ``distributed.Client``.
        address: The scheduler's address, for messages.
        no_worker_timeout: See :data:`NO_WORKER_TIMEOUT` (s).
    """

    def __init__(self, client: Any, address: str, no_worker_timeout: float = NO_WORKER_TIMEOUT):
        self.client, self.address, self.no_worker_timeout = client, address, float(no_worker_timeout)

    @property
    def workers(self) -> int:
        return max(1, len(self.client.scheduler_info()["workers"]))

    def run(self, job: MomentJob, progress: Progress | None = None) -> ChunkSums:
        count = job.chunks
        data = self.client.scatter(dumps_kinematic(job), broadcast=True, hash=False)
        futures = self.client.map(_run_chunk, [data] * count, range(count), pure=False)
        chunks = _Chunks(self.client, data, {f.key: i for i, f in enumerate(futures)})
        try:
            with self.client.as_current():  # distributed.wait looks for the current client
                return self._gather(job, chunks, set(futures), progress)
        finally:
            self.client.cancel(futures + chunks.resubmitted)

    def _gather(self, job: MomentJob, chunks: _Chunks, pending: set[Any], progress: Progress | None) -> ChunkSums:
        """Add the chunks' sums in index order as they arrive (holding only those
        that arrive ahead of a slower one)."""
        from distributed import wait
        from distributed.client import FuturesCancelledError

        count, early = job.chunks, {}
        total, following, idle_since = job.empty(), 0, None
        while pending:
            try:
                finished, pending = wait(pending, timeout=_POLL, return_when="FIRST_COMPLETED")
            except TimeoutError:
                idle_since = self._check_workers(idle_since, len(pending), count)
                continue
            except FuturesCancelledError:
                # the job itself is lost: every worker holding it died
                raise ClusterError(
                    f"the Dask cluster at {self.address} lost every worker holding the fit's job with "
                    f"{len(pending)} of {count} chunks left; the fit was abandoned and nothing was saved"
                ) from None
            idle_since = None
            for future in finished:
                i = chunks.index[future.key]
                sums = self._result(future, i, count)
                if sums is None:
                    pending.add(chunks.again(i, count))
                else:
                    early[i] = sums
            while following in early:
                total = total.plus(early.pop(following))
                following += 1
            if progress is not None:
                progress(total.points, job.points)
        return total

    def _result(self, future: Any, i: int, count: int) -> ChunkSums | None:
        """The chunk's sums, or None when its result was lost with a worker after it
        was computed (the chunk is then computed again)."""
        from distributed import KilledWorker
        from distributed.client import FutureCancelledError

        try:
            sums: ChunkSums = future.result()
        except KilledWorker as exc:
            raise ClusterError(
                f"chunk {i + 1} of {count} killed every worker that computed it ({exc}); the fit was abandoned "
                "and nothing was saved"
            ) from None
        except FutureCancelledError:
            return None
        except (OSError, ConnectionError) as exc:
            raise ClusterError(f"lost the Dask scheduler at {self.address} during the fit ({exc}); nothing was "
                               "saved") from None
        future.release()
        return sums

    def _check_workers(self, idle_since: float | None, pending: int, count: int) -> float | None:
        """When no chunk finished for a while: give up after :attr:`no_worker_timeout`
        seconds without a worker."""
        try:
            workers = len(self.client.scheduler_info()["workers"])
        except (OSError, ConnectionError) as exc:
            raise ClusterError(f"lost the Dask scheduler at {self.address} during the fit ({exc}); nothing was "
                               "saved") from None
        if workers:
            return None
        now = time.monotonic()
        if idle_since is None:
            return now
        if now - idle_since > self.no_worker_timeout:
            raise ClusterError(
                f"the Dask scheduler at {self.address} has had no worker for {self.no_worker_timeout:g} s with "
                f"{pending} of {count} chunks left; the fit was abandoned and nothing was saved"
            )
        return idle_since


class _Chunks:
    """The chunks' futures by key, and the chunks submitted again."""

    def __init__(self, client: Any, data: Any, index: dict[str, int]):
        self.client, self.data, self.index = client, data, index
        self.resubmitted: list[Any] = []
        self.attempts: dict[int, int] = {}

    def again(self, i: int, count: int) -> Any:
        """Submit chunk ``i`` again (its result was lost with a worker).

        Raises:
            ClusterError: It was lost :data:`MAX_RESUBMITS` times.
        """
        self.attempts[i] = self.attempts.get(i, 0) + 1
        if self.attempts[i] > MAX_RESUBMITS:
            raise ClusterError(f"the result of chunk {i + 1} of {count} was lost with its worker {MAX_RESUBMITS} "
                               "times; the fit was abandoned and nothing was saved")
        future = self.client.submit(_run_chunk, self.data, i, pure=False)
        self.index[future.key] = i
        self.resubmitted.append(future)
        return future


def dumps_kinematic(job: MomentJob) -> bytes:
    """``job`` pickled with every robot in it stripped of its meshes (a worker needs
    the kinematic model only; Panda's meshes alone pickle to some 250 MB)."""
    buffer = io.BytesIO()
    _KinematicPickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(job)
    return buffer.getvalue()


class _KinematicPickler(pickle.Pickler):
    def reducer_override(self, obj: Any) -> Any:
        if isinstance(obj, Robot) and (obj.visual_model.ngeoms or obj.collision_model.ngeoms):
            return _without_meshes(obj).__reduce_ex__(pickle.HIGHEST_PROTOCOL)
        return NotImplemented


def _without_meshes(robot: Robot) -> Robot:
    import pinocchio as pin

    return dataclasses.replace(robot, visual_model=pin.GeometryModel(), collision_model=pin.GeometryModel())


@functools.lru_cache(maxsize=4)
def _job(payload: bytes) -> MomentJob:
    """The job of a payload, unpickled once per worker (every chunk task carries the same bytes)."""
    job = pickle.loads(payload)
    if not isinstance(job, MomentJob):
        raise ClusterError(f"a worker received a {type(job).__name__}, not a fit's chunks")
    return job


def _run_chunk(payload: bytes, index: int) -> ChunkSums:
    """One chunk, on a worker."""
    return _job(payload).chunk(index)
