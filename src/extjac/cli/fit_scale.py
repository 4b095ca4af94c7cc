"""``extjac fit``'s scale options: the memory budget, the cost plan, and the workers.

``--plan`` prints what the fit would cost (points, basis size, chunks, memory,
flops, and the time on 1 and N workers, estimated from a sample chunk timed here)
and writes nothing; ``--memory`` bounds the working set (a fit over it is refused
before any work, exit 2); ``--workers N`` starts a local Dask cluster on 127.0.0.1,
``--scheduler ADDRESS`` uses a running one.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from typing import Any

from .._io import to_jsonable
from ..augmenters.fit_cost import DEFAULT_FIT_MEMORY, FitCost, matrix_flop_rate
from ..augmenters.fit_options import POLYNOMIALS
from ..augmenters.ritz import RitzPlan
from ..cluster import MAX_WORKERS
from ..errors import InvalidValueError
from .values import integer_option, memory_size

__all__ = ["SAMPLE_POINTS", "add_scale_options", "check_scale_options", "print_plan", "workers_of"]

#: Points of the chunk ``--plan`` times to estimate the seconds a point takes.
SAMPLE_POINTS = 512


def add_scale_options(p: argparse.ArgumentParser) -> None:
    """--memory, --plan, --polynomials, and --workers | --scheduler."""
    p.add_argument("--memory", type=memory_size, default=DEFAULT_FIT_MEMORY, metavar="SIZE",
                   help=f"memory budget of the fit's working set, e.g. 512M or 2G (default "
                        f"{DEFAULT_FIT_MEMORY >> 20}M); "
                        "the chunks of points are sized to it and a fit over it is refused")
    p.add_argument("--plan", action="store_true",
                   help="print the fit's cost (points, basis size, memory, flops, estimated time) and stop")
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


def print_plan(args: argparse.Namespace, plan: RitzPlan, summary: dict[str, Any]) -> int:
    """Time a sample chunk, then print the cost (text, or one JSON object with --json)."""
    cost = _measured(plan)
    workers = tuple(sorted({1, workers_of(args)}))
    if args.json:
        out = dict(summary)
        out.update({"plan": cost.to_dict(workers), "polynomials": plan.polynomials})
        print(json.dumps(to_jsonable(out)))
        return 0
    for line in _plan_lines(cost, workers, plan.polynomials):
        print(line)
    return 0


def _measured(plan: RitzPlan) -> FitCost:
    """The cost with the seconds a point takes (one sample chunk, timed) and the matrix rate."""
    sample = dataclasses.replace(plan.job, chunk_size=min(plan.cost.chunk_size, SAMPLE_POINTS))
    sample.chunk(0)  # the first call pays for the core's set-up: not part of the rate
    started = time.perf_counter()
    sums = sample.chunk(min(1, sample.chunks - 1))
    per_point = (time.perf_counter() - started) / max(1, sums.points)
    return plan.cost.measured(per_point, matrix_flop_rate())


def _plan_lines(cost: FitCost, workers: tuple[int, ...], polynomials: str) -> list[str]:
    def size(nbytes: float) -> str:
        return f"{nbytes / 2**30:.3g} GiB" if nbytes >= 2**30 else f"{nbytes / 2**20:.3g} MiB"

    lines = [
        f"points     {cost.points} over {cost.dependent} coordinate(s) omega depends on",
        f"basis      K = {cost.basis_size} {polynomials} polynomials, A = {cost.factors} dependent factors, "
        f"r = {cost.forms}, n = {cost.coordinates}",
        f"chunks     {cost.chunks} of up to {cost.chunk_size} points",
        f"memory     {size(cost.total_bytes)} of the {size(cost.memory)} budget (M and moments "
        f"{size(cost.fixed_bytes)}, a chunk {size(cost.chunk_bytes)})",
        f"flops      {cost.flops:.3g}",
        f"per point  {1e6 * (cost.seconds_per_point or 0.0):.3g} us (a sample chunk timed here)",
    ]
    for w in workers:
        lines.append(f"estimate   {cost.seconds(w):.3g} s on {w} worker(s)")
    return lines
