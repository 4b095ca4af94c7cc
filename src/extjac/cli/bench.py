"""``extjac bench``: extjac against the IK libraries people use, in one run
(needs the ``bench`` extra)."""

from __future__ import annotations

import argparse
import sys
import warnings

from .._io import to_jsonable, write_json_atomic
from ..bench.peers import EXTJAC_NAMES, PEER_NAMES
from ..bench.run import SCENARIOS, BenchConfig, format_report
from ..bench.run import run as run_benchmarks
from .outputs import Outputs, check_output_files
from .values import MAX_SEED, integer_option

__all__ = ["MAX_PROBLEMS", "register"]

#: The largest ``--problems`` (problems per scenario).
MAX_PROBLEMS = 100_000


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``bench`` subcommand."""
    p = sub.add_parser("bench", help="benchmark against TRAC-IK, the Robotics Toolbox, pink, IKPy, Pinocchio",
                       description="Every measurement in one run: IK scenarios against the peers, per-step, "
                                   "design and reproduce costs.")
    defaults = BenchConfig()
    solvers = EXTJAC_NAMES + PEER_NAMES
    p.add_argument("--problems", type=integer_option("problems", 1, MAX_PROBLEMS), default=defaults.problems,
                   help=f"problems per scenario (1 to {MAX_PROBLEMS}, default {defaults.problems})")
    p.add_argument("--seed", type=integer_option("seed", 0, MAX_SEED), default=defaults.seed,
                   help="seed of the problem sets")
    p.add_argument("--scenarios", nargs="*", default=list(SCENARIOS), choices=SCENARIOS,
                   help="scenarios on the Panda: local and global IK, the fixed-rate controller (default all; "
                        "none: only the costs)")
    p.add_argument("--solvers", nargs="*", default=list(solvers),
                   help=f"solvers to compare (default all: {', '.join(solvers)})")
    p.add_argument("--skip-steps", action="store_true", help="no per-step costs")
    p.add_argument("--skip-design", action="store_true", help="no fit timings and no Table 1 timings")
    p.add_argument("--skip-tracking", action="store_true", help="no repeat timings (compiled core against Python)")
    p.add_argument("--skip-reproduce", action="store_true", help="do not time the whole 'extjac reproduce'")
    p.add_argument("--json", metavar="FILE", default="bench.json", help="where to write the results (bench.json)")
    p.set_defaults(func=run)


def config_of(args: argparse.Namespace) -> BenchConfig:
    """The :class:`~extjac.bench.run.BenchConfig` the options describe."""
    return BenchConfig(problems=args.problems, seed=args.seed, scenarios=tuple(args.scenarios),
                       solvers=tuple(args.solvers), steps=not args.skip_steps, design=not args.skip_design,
                       tracking=not args.skip_tracking,
                       reproduce=not args.skip_reproduce)


def run(args: argparse.Namespace) -> int:
    """Run the benchmarks, print the tables and write the JSON results."""
    check_output_files(json=args.json)
    config = config_of(args)
    outputs = Outputs("extjac bench", args.json)
    with outputs.interruptible():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the peers' deprecation notes are not ours
            results = run_benchmarks(config)
        print(format_report(results))
        write_json_atomic(args.json, to_jsonable(results))
        outputs.wrote(args.json)
    print(f"wrote {args.json}", file=sys.stderr)
    return 0
