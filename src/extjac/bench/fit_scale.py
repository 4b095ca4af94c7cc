r"""How a variational fit scales: chunk-sum throughput against degree and dof, and 1 → 2 workers.

Two measurements of the map-reduce of :mod:`~extjac.augmenters.ritz_moments` (the
moments G and S of ω over a Sobol rule), each timing ``runner.run(job)`` alone — the
region's inspection, M and its solve are not in it:

* **Throughput** (this process, :class:`~extjac.cluster.InProcess`): for each
  (robot, degree) the points per second P / t of the chunk sums, t the median of
  ``repeats`` runs, with the sizes K, A, n, r, d of the fit and its achieved flop
  rate

  .. math::  \text{flop rate} = \frac{\text{flops of the chunks}}{t},\qquad
             \text{flops of the chunks} = P\,\bigl(\tfrac23 m^3 + 2 m^2 n + A d + 2 A r n\bigr),

  the cost model's count (:mod:`~extjac.augmenters.fit_cost`) without M's assembly
  and solve (2K²n + K³/3, done on the client, not by the chunks). It is a model's
  count: the work the chunks must do, not what the hardware executed.
* **Speed-up**: one fixed job run through a local Dask cluster of 1 and of 2 worker
  processes (:func:`~extjac.cluster.open_runner`): t₁ and t₂ are medians of
  ``repeats`` runs of ``runner.run(job)`` after the workers have imported extjac
  (the cluster's start-up with that import is reported separately), speed-up t₁ / t₂,
  and the largest relative difference of each cluster's sums from this process's,
  max |a − b| / max |b| over the moments (and over S), which should be ≤ 1e-12 (the
  chunks are added in index order, so in practice 0). The workers' CPU utilisation
  (their CPU seconds over workers × wall seconds) tells a machine whose cores are
  taken by other processes (utilisation well below 1) from a runner that does not
  scale (utilisation near 1, speed-up near 1).
"""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import backend
from ..augmenters import MonomialBasis
from ..augmenters.fit_cost import MAX_CHUNK
from ..augmenters.fit_options import FitOptions
from ..augmenters.region_check import regular_codistribution
from ..augmenters.ritz import RitzPlan, plan_ritz
from ..augmenters.ritz_moments import ChunkSums
from ..cluster import InProcess, open_runner
from ..errors import ClusterError, InvalidValueError
from ..quadrature import Region, SobolRule
from ..robot import load_robot
from ..task_maps import FrameTaskMap, MultiFrameTaskMap, TaskMap
from .problems import PANDA_LOCKED

__all__ = ["BAXTER_FRAMES", "HALF_WIDTH", "ROBOTS", "FitScaleConfig", "fit_scale", "flops_of_chunks"]

#: Half-width (rad) of the box around the task's reference configuration (the CLI's default box).
HALF_WIDTH = 0.5
#: Baxter's two grippers: 14 joints, m = 12, r = 2.
BAXTER_FRAMES = ("left_gripper", "right_gripper")
#: The robots measured.
ROBOTS = ("panda", "baxter")


@dataclass(frozen=True)
class FitScaleConfig:
    """The sizes of the fit-scale section (the defaults take about a minute here).

    Attributes:
        panda_degrees: Basis degrees on the Panda (7 dof, r = 1).
        baxter_degrees: Basis degrees on Baxter's two arms (14 dof, r = 2).
        panda_points: Sobol points of the Panda's throughput runs.
        baxter_points: Sobol points of Baxter's throughput runs.
        repeats: Runs per throughput median.
        speedup_robot: Robot of the speed-up job (one of :data:`ROBOTS`).
        speedup_degree: Its basis degree.
        speedup_points: Its Sobol points (2^18: some 2 s in one process on a 2-core machine, long
            enough that the scheduling of its chunks is a small part).
        speedup_chunk: Points a chunk of it (several chunks, so that two workers share them).
        speedup_repeats: Runs per worker-count median.
        workers: The local clusters' worker counts (the first is the speed-up's base).
    """

    panda_degrees: tuple[int, ...] = (2, 3, 4, 5)
    baxter_degrees: tuple[int, ...] = (2, 3, 4)
    panda_points: int = 1 << 14
    baxter_points: int = 1 << 13
    repeats: int = 3
    speedup_robot: str = "baxter"
    speedup_degree: int = 4
    speedup_points: int = 1 << 18
    speedup_chunk: int = 1 << 14
    speedup_repeats: int = 3
    workers: tuple[int, ...] = (1, 2)

    def sizes(self, robot: str) -> tuple[tuple[int, ...], int]:
        """The degrees and the Sobol points of ``robot``'s throughput runs."""
        return {"panda": (self.panda_degrees, self.panda_points),
                "baxter": (self.baxter_degrees, self.baxter_points)}[robot]

    def __post_init__(self) -> None:
        if self.speedup_robot not in ROBOTS:
            raise InvalidValueError(f"speedup_robot must be one of {', '.join(ROBOTS)}, got {self.speedup_robot!r}")
        if min((*self.panda_degrees, *self.baxter_degrees, self.speedup_degree), default=1) < 1:
            raise InvalidValueError("degrees must be at least 1")
        if min(self.repeats, self.speedup_repeats, *self.workers) < 1 or not self.workers:
            raise InvalidValueError("repeats and worker counts must be at least 1")


def _task(robot: str) -> TaskMap:
    """The Panda hand (fingers locked) or Baxter's two grippers, in the log chart."""
    if robot == "panda":
        return FrameTaskMap(load_robot("panda", lock_joints=list(PANDA_LOCKED)), "panda_hand", "log")
    return MultiFrameTaskMap(load_robot("baxter", tip=list(BAXTER_FRAMES)), list(BAXTER_FRAMES), "log")


class _Setup:
    """A task, its box and its regular ω (leaf chosen and region inspected once)."""

    def __init__(self, robot: str):
        self.robot = robot
        self.task = _task(robot)
        robot_model = self.task.robot  # type: ignore[attr-defined]  # both task maps have their robot
        self.region = Region.around(self.task.reference, HALF_WIDTH, robot_model.lower_limits,
                                    robot_model.upper_limits)
        self.chosen = regular_codistribution(self.task, self.region)
        self.codistribution, self.report = self.chosen.codistribution, self.chosen.report

    def plan(self, degree: int, points: int, chunk_size: int | None = None) -> RitzPlan:
        """The fit's plan (default chunks, as ``fit_variational`` makes them, unless ``chunk_size``)."""
        options = FitOptions(chunk_size=MAX_CHUNK if chunk_size is None else chunk_size)  # as fit_variational's
        return plan_ritz(self.chosen, self.region, MonomialBasis.full(self.task.n, degree), SobolRule(points), options)


def flops_of_chunks(plan: RitzPlan) -> float:
    """The cost model's flops of the chunk sums alone: P (⅔m³ + 2m²n + Ad + 2Arn), i.e.
    ``plan.cost.flops`` without M's assembly and solve (2K²n + K³/3)."""
    c = plan.cost
    K, n = c.basis_size, c.coordinates
    return c.flops - (2.0 * K * K * n + K**3 / 3.0)


def _median_seconds(run: Callable[[], ChunkSums], repeats: int) -> tuple[float, ChunkSums]:
    times, sums = [], None
    for _ in range(repeats):
        started = time.perf_counter()
        sums = run()
        times.append(time.perf_counter() - started)
    assert sums is not None  # repeats >= 1 (checked by the config)
    return statistics.median(times), sums


def _throughput(setup: _Setup, degree: int, points: int, repeats: int, warm_up: bool = False) -> dict[str, Any]:
    plan = setup.plan(degree, points)
    runner = InProcess()
    if warm_up:  # the first chunks of a process pay for the core's threads and first allocations
        runner.run(plan.job)
    seconds, sums = _median_seconds(lambda: runner.run(plan.job), repeats)
    c, flops = plan.cost, flops_of_chunks(plan)
    return {"robot": setup.robot, "degree": degree, "points": sums.points, "K": c.basis_size, "A": c.factors,
            "n": c.coordinates, "r": c.forms, "d": c.dependent, "chunk_size": c.chunk_size, "chunks": c.chunks,
            "seconds": seconds, "points_per_second": sums.points / seconds, "flops_of_chunks": flops,
            "flop_rate": flops / seconds}


def relative_difference(a: ChunkSums, b: ChunkSums) -> float:
    """max |a − b| / max |b| over the moments, and the same for S; the larger of the two."""
    moments = float(np.max(np.abs(a.moments - b.moments)) / max(float(np.max(np.abs(b.moments))), 1e-300))
    norm = abs(a.omega_norm_sq - b.omega_norm_sq) / max(abs(b.omega_norm_sq), 1e-300)
    return max(moments, float(norm))


def _import_on_worker() -> bool:
    """Run on every worker before the timings: the imports a chunk needs (extjac, Pinocchio, the core)."""
    import extjac.augmenters.ritz_moments  # noqa: F401
    from extjac import backend as worker_backend

    worker_backend.core()
    return True


def _cpu_seconds() -> float:
    """This process's CPU time (s), on a worker."""
    return time.process_time()


def _on_cluster(plan: RitzPlan, workers: int, repeats: int, reference: ChunkSums) -> dict[str, Any]:
    """t_w of ``plan``'s job on a fresh local cluster of ``workers`` processes, and how
    busy the workers were: their CPU seconds during the timed runs over workers × wall
    seconds (near 1 when each had a core to itself; well below, when other processes
    held the cores)."""
    started = time.perf_counter()
    with open_runner(workers=workers) as runner:
        client = runner.client  # type: ignore[attr-defined]  # a DaskRunner: workers were given
        client.run(_import_on_worker)
        startup = time.perf_counter() - started
        cpu_before, wall = client.run(_cpu_seconds), time.perf_counter()
        seconds, sums = _median_seconds(lambda: runner.run(plan.job), repeats)
        wall, cpu_after = time.perf_counter() - wall, client.run(_cpu_seconds)
    cpu = sum(cpu_after[w] - cpu_before.get(w, 0.0) for w in cpu_after)
    return {"workers": workers, "startup_seconds": startup, "seconds": seconds,
            "points_per_second": sums.points / seconds, "worker_cpu_utilisation": cpu / (workers * wall),
            "max_relative_difference": relative_difference(sums, reference)}


def _speedup(setup: _Setup, config: FitScaleConfig) -> dict[str, Any]:
    plan = setup.plan(config.speedup_degree, config.speedup_points, config.speedup_chunk)
    in_process, reference = _median_seconds(lambda: InProcess().run(plan.job), 1)
    runs = [_on_cluster(plan, w, config.speedup_repeats, reference) for w in config.workers]
    base = runs[0]["seconds"]
    return {"robot": setup.robot, "degree": config.speedup_degree, "points": reference.points,
            "K": plan.cost.basis_size, "chunk_size": plan.cost.chunk_size, "chunks": plan.cost.chunks,
            "in_process_seconds": in_process, "runs": runs,
            "speedup": {str(r["workers"]): base / r["seconds"] for r in runs},
            "max_relative_difference": max(r["max_relative_difference"] for r in runs)}


def fit_scale(config: FitScaleConfig | None = None, log: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The section's results: ``throughput`` (a row per robot and degree) and ``speedup``
    (``{"skipped": why}`` when no local cluster could be started).

    Args:
        config: The sizes (default :class:`FitScaleConfig`).
        log: Called with a line before each measurement, or None.
    """
    config = config or FitScaleConfig()
    say = log or (lambda _: None)
    started = time.perf_counter()
    setups = {robot: _Setup(robot) for robot in {"panda", "baxter", config.speedup_robot}
              if robot == config.speedup_robot or config.sizes(robot)[0]}
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    rows: list[dict[str, Any]] = []
    for robot in ROBOTS:
        degrees, points = config.sizes(robot)
        for degree in degrees:
            say(f"fit scale: {robot} degree {degree} chunk sums, this process ...")
            rows.append(_throughput(setups[robot], degree, points, config.repeats, warm_up=not rows))
    say(f"fit scale: {config.speedup_robot} degree {config.speedup_degree} on {config.workers} local worker(s) ...")
    try:
        speedup = _speedup(setups[config.speedup_robot], config)
    except ClusterError as exc:  # no Dask here (the extra), or the local cluster failed: the throughput stands
        speedup = {"skipped": str(exc)}
    return {"threads": backend.threads(), "backend": backend.active(), "load_average": load, "throughput": rows,
            "speedup": speedup, "seconds": time.perf_counter() - started}
