"""Fits on every core or on a cluster: the chunks of a fit computed in this process or
by the workers of a Dask scheduler (``dask.distributed``, the ``extjac[dask]`` extra)."""

from .connect import CONNECT_TIMEOUT, DEATH_TIMEOUT, MAX_WORKERS, open_runner
from .runners import ChunkRunner, DaskRunner, InProcess, dumps_kinematic

__all__ = [
    "CONNECT_TIMEOUT",
    "DEATH_TIMEOUT",
    "MAX_WORKERS",
    "ChunkRunner",
    "DaskRunner",
    "InProcess",
    "dumps_kinematic",
    "open_runner",
]
