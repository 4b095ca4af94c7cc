"""``extjac fit``'s scale options: the memory budget, the cost plan, and the workers.

``--plan`` prints what the fit would cost (points, basis size, chunks, memory,
flops, the time on 1 and N workers and the whole command's time and peak resident
set, estimated from sample chunks timed here: :mod:`~extjac.augmenters.fit_timing`)
and writes nothing; ``--memory`` bounds the working set (a fit over it is refused
before any work, exit 2); ``--workers N`` starts a local Dask cluster on 127.0.0.1,
``--scheduler ADDRESS`` uses a running one.
"""

from __future__ import annotations

import argparse
import json
import os
from collections.abc import Mapping
from typing import Any

from .._io import to_jsonable
from ..augmenters.fit_cost import DEFAULT_FIT_MEMORY, FitCost
from ..augmenters.fit_options import POLYNOMIALS
from ..augmenters.fit_timing import measure_times
from ..augmenters.ritz import RitzPlan
from ..cluster import MAX_WORKERS
from ..errors import InvalidValueError
from .values import integer_option, memory_size

__all__ = ["add_scale_options", "check_scale_options", "load_note", "print_plan", "workers_of"]

#: The variables that give the BLAS its thread count (one thread: no waits for a core).
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def add_scale_options(p: argparse.ArgumentParser) -> None:
    """--memory, --plan, --polynomials, and --workers | --scheduler."""
    p.add_argument("--memory", type=memory_size, default=DEFAULT_FIT_MEMORY, metavar="SIZE",
                   help=f"memory budget of the fit's working set, e.g. 512M or 2G (default "
                        f"{DEFAULT_FIT_MEMORY >> 20}M); "
                        "the chunks of points are sized to it and a fit over it is refused")
    p.add_argument("--plan", action="store_true",
                   help="print the fit's cost (points, basis size, memory, flops, estimated time and peak memory) "
                        "and stop")
    p.add_argument("--polynomials", choices=POLYNOMIALS, default=POLYNOMIALS[0],
                   help="solve the Ritz system over Legendre polynomials scaled to the region (well conditioned at "
                        "any degree) or the monomials themselves; auto: Legendre for a full basis (the map is saved "
                        "in monomials either way)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=integer_option("workers", 1, MAX_WORKERS), default=None, metavar="N",
                       help="compute the chunks on a local Dask cluster of N worker processes (127.0.0.1)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="compute the chunks on the workers of a running Dask scheduler (tcp://host:port)")


def check_scale_options(args: argparse.Namespace) -> None:
    """--out is needed unless --plan; the scale options are the variational design's.

    Raises:
        InvalidValueError: Naming the option and what is valid.
    """
    if args.out is None and not args.plan:
        raise InvalidValueError("--out FILE is required (where to save the augmenter); --plan alone prints the "
                                "fit's cost without fitting")
    if args.design != "variational":
        given = [o for o, v in (("--plan", args.plan), ("--workers", args.workers), ("--scheduler", args.scheduler),
                                ("--polynomials", args.polynomials != POLYNOMIALS[0])) if v]
        if given:
            raise InvalidValueError(f"{', '.join(given)} apply to the variational design, not --design {args.design}")


def workers_of(args: argparse.Namespace) -> int:
    """The worker count the plan estimates for: --workers, else this machine's cores."""
    return int(args.workers) if args.workers is not None else (os.cpu_count() or 1)


def load_note(load: float, cores: int, environ: Mapping[str, str]) -> str | None:
    """A warning where the estimate may be far too low: more runnable processes than
    cores and a BLAS free to use several threads, whose matrix products then wait for a
    core at every block; None otherwise."""
    if load <= cores or any(environ.get(name, "").strip() == "1" for name in BLAS_THREADS):
        return None
    return (f"note       load average {load:.2g} on {cores} core(s): threaded matrix products (the moments', M's "
            "factor and eigenvalues) can take many times the estimate; OPENBLAS_NUM_THREADS=1 avoids it")


def print_plan(args: argparse.Namespace, plan: RitzPlan, summary: dict[str, Any]) -> int:
    """Time sample chunks, then print the cost (text, or one JSON object with --json)."""
    cost = plan.cost.measured(measure_times(plan.job, plan.cost.chunk_size))
    workers = tuple(sorted({1, workers_of(args)}))
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else 0.0
    if args.json:
        out = dict(summary)
        out.update({"plan": cost.to_dict(workers), "polynomials": plan.polynomials, "load_average": load})
        print(json.dumps(to_jsonable(out)))
        return 0
    for line in _plan_lines(cost, workers, plan.polynomials):
        print(line)
    note = load_note(load, os.cpu_count() or 1, os.environ)
    if note is not None:
        print(note)
    return 0


def _size(nbytes: float) -> str:
    return f"{nbytes / 2**30:.3g} GiB" if nbytes >= 2**30 else f"{nbytes / 2**20:.3g} MiB"


def _plan_lines(cost: FitCost, workers: tuple[int, ...], polynomials: str) -> list[str]:
    t = cost.times
    assert t is not None  # measured
    lines = [
        f"points     {cost.points} over {cost.dependent} coordinate(s) omega depends on",
        f"basis      K = {cost.basis_size} {polynomials} polynomials, A = {cost.factors} dependent factors, "
        f"r = {cost.forms}, n = {cost.coordinates}",
        f"chunks     {cost.chunks} of up to {cost.chunk_size} points",
        f"memory     {_size(cost.total_bytes)} of the {_size(cost.memory)} budget (M and moments "
        f"{_size(cost.fixed_bytes)}, a chunk {_size(cost.chunk_bytes)})",
        f"flops      {cost.flops:.3g}",
        f"per point  {1e6 * t.seconds_per_point:.3g} us, {1e3 * t.seconds_per_chunk:.3g} ms a chunk, "
        f"{1e3 * t.setup_seconds:.3g} ms set-up (sample chunks timed here, {t.sample_seconds:.2g} s); "
        f"M's side {cost.k_seconds:.3g} s",
    ]
    for w in workers:
        lines.append(f"estimate   {cost.seconds(w):.3g} s on {w} worker(s)")
    if cost.command_seconds is not None and t.so_far_seconds is not None:
        lines.append(f"command    {cost.command_seconds:.3g} s in all ({t.so_far_seconds:.3g} s before the fit: "
                     "start-up, robot, region, leaf)")
    if cost.peak_bytes is not None:
        lines.append(f"peak RSS   {_size(cost.peak_bytes)} (this process's now, M and a chunk)")
    return lines
