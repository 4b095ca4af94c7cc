"""Run every solver on the same problem set: times, verified successes, statistics."""

from __future__ import annotations

import contextlib
import gc
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .peers import Solver, check_forward_kinematics
from .problems import ProblemSet, verify

__all__ = ["SolverRun", "run_scenario"]


@dataclass(frozen=True, eq=False)
class SolverRun:
    """One solver on one problem set.

    Attributes:
        name: The solver's name.
        library: Library and version.
        times: Wall time of every solve call (s), shape (N,), failures included.
        success: Whether each answer passed the Pinocchio check, shape (N,).
        position_error: Verified position error of each answer (m; inf if none).
        orientation_error: Verified orientation error (rad; inf if none).
        reasons: Why each failure failed ("" for successes).
        fk_difference: Largest difference of its forward kinematics from Pinocchio's.
        answers: The configurations returned, shape (N, nq) (NaN rows: none returned).
    """

    name: str
    library: str
    times: np.ndarray
    success: np.ndarray
    position_error: np.ndarray
    orientation_error: np.ndarray
    reasons: list[str] = field(default_factory=list)
    fk_difference: float = 0.0
    answers: np.ndarray | None = None

    @property
    def median(self) -> float:
        """Median solve time (s) over all problems."""
        return float(np.median(self.times))

    @property
    def p90(self) -> float:
        """90th percentile of the solve time (s)."""
        return float(np.percentile(self.times, 90))

    @property
    def success_rate(self) -> float:
        """Fraction of verified successes."""
        return float(np.mean(self.success))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready statistics."""
        failures: dict[str, int] = {}
        for r in self.reasons:
            if r:
                failures[r] = failures.get(r, 0) + 1
        return {
            "solver": self.name,
            "library": self.library,
            "problems": int(self.times.size),
            "median_us": 1e6 * self.median,
            "p90_us": 1e6 * self.p90,
            "success_rate": self.success_rate,
            "failures": failures,
            "fk_difference": self.fk_difference,
        }


def run_scenario(
    problems: ProblemSet,
    solvers: list[Solver],
    progress: Callable[[str], None] | None = None,
    block: int = 25,
) -> list[SolverRun]:
    """Time each solver on every problem and verify every answer with Pinocchio.

    Each solver first passes :func:`check_forward_kinematics` and solves one problem
    untimed (warm-up: imports, caches, JIT); then the problems are solved in blocks of
    ``block``, each block by every solver in turn. Only the solve call is timed; the
    target's conversion to the library's input is not.
    """
    robot, fid = problems.robot, problems.robot.frame_id(problems.frame)
    data = robot.model.createData()
    N, S = len(problems), len(solvers)
    fk_diffs: list[float] = []
    prepared: list[list[Any]] = []
    for solver in solvers:
        fk_diffs.append(check_forward_kinematics(solver, robot, problems.frame))
        prepared.append([solver.prepare(t) for t in problems.targets])
        # warm-up (imports, caches); a failure here shows again in the timed runs
        with contextlib.suppress(Exception):
            solver.solve(prepared[-1][0], problems.seeds[0].copy())
    times = np.empty((S, N))
    answers: list[list[np.ndarray | None]] = [[None] * N for _ in range(S)]
    errors: list[list[str]] = [[""] * N for _ in range(S)]
    # In blocks of problems, every solver in turn on each block (the order rotating
    # from block to block): a burst of load on this shared machine hits all solvers
    # alike, while each solver still runs warm (one problem each, in turn, would time
    # every solver with its caches evicted by the others, which is slower). As
    # timeit does, no garbage collection inside the timed calls.
    gc.collect()
    gc.disable()
    try:
        for b, start in enumerate(range(0, N, block)):
            for j in range(S):
                s = (b + j) % S
                for i in range(start, min(N, start + block)):
                    times[s, i], answers[s][i], errors[s][i] = _timed(solvers[s], prepared[s][i],
                                                                      problems.seeds[i])
    finally:
        gc.enable()
    runs = []
    for s, solver in enumerate(solvers):
        verdicts = [verify(robot, fid, q, problems.targets[i], problems.tolerance, data)
                    for i, q in enumerate(answers[s])]
        for v, raised in zip(verdicts, errors[s], strict=True):
            if raised:
                v.reason = raised
        run = SolverRun(
            solver.name, solver.library, times[s],
            np.array([v.success for v in verdicts]),
            np.array([v.position_error for v in verdicts]),
            np.array([v.orientation_error for v in verdicts]),
            [v.reason for v in verdicts], fk_diffs[s],
            np.array([np.full(robot.nq, np.nan) if q is None or q.shape != (robot.nq,) else q
                      for q in answers[s]]),
        )
        runs.append(run)
        if progress:
            progress(f"{problems.name}: {solver.name:<17s} median {1e6 * run.median:9.1f} us  "
                     f"success {100 * run.success_rate:5.1f} %")
    return runs


def _timed(solver: Solver, prepared: Any, seed: np.ndarray) -> tuple[float, np.ndarray | None, str]:
    """(seconds, answer or None, "" or why it raised) of one timed solve."""
    seed = seed.copy()
    raised = ""
    t0 = time.perf_counter()
    try:
        q = solver.solve(prepared, seed)
    except Exception as exc:  # a peer's own failure is a failed solve, not a crash
        q, raised = None, f"raised {type(exc).__name__}"
    elapsed = time.perf_counter() - t0
    return elapsed, (None if q is None else np.array(q, dtype=float)), raised
