"""Random solves on POLYCRANK and the Panda: whatever the start and the target, a solve
ends with a documented status and finite numbers, never an exception.

For each robot, 1,000 seeded solves are split over the pseudo-inverse and a fitted map
(a degree-2 variational augmenter on a box around the reference) × the continuous and
the discrete algorithm: starts drawn inside the joint limits (inside the fitted box for
the fitted map), targets k(x) of other configurations inside the limits (reachable) or
moved away from them by up to half a metre and a radian (mostly unreachable). Each run
is short (small θmax, step and sample counts) so that the whole file stays quick.

The checks use the task map's forward kinematics and the joint limits directly, not the
solver's own account: a run is ``completed`` only if its final task error is within the
tolerance and every sample is inside the limits.
"""

from __future__ import annotations

import warnings
from typing import NamedTuple

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.augmenters import MonomialBasis, fit_variational
from extjac.errors import ExtjacWarning, SingularityError
from extjac.inverses import ExtendedJacobian, PseudoInverse, RightInverse
from extjac.quadrature import GaussRule, Region
from extjac.solver import SolveOptions, solve
from extjac.status import Status
from extjac.task_maps import FrameTaskMap
from helpers import PANDA_FINGERS

#: Solves per robot, and how they are run.
SOLVES = 1000
TOLERANCE = 1e-3
THETA_MAX = 8.0
RUN = SolveOptions(theta_max=THETA_MAX, tolerance=TOLERANCE, max_steps=60, n_samples=11, rtol=1e-5, atol=1e-6)
DISCRETE = SolveOptions(theta_max=THETA_MAX, tolerance=TOLERANCE, max_steps=80, discrete=True, step=1.0)
#: The condition number counted as singular: lower than the default (1e8), so that a
#: run heading into a singularity stops after fewer (ever shorter) steps. Two solves in
#: a hundred keep the default, where a run can end with a failed integration instead.
COND_MAX = 1e3
#: What a solve may end with (``converged`` belongs to regulate).
SOLVE_STATUSES = {s for s in Status if s is not Status.CONVERGED}
#: How far past a limit (rad) a sample may be and still count as inside.
SLACK = 1e-9


class Setup(NamedTuple):
    """A robot's task, its two inverses and the box the fitted one was made for."""

    task: FrameTaskMap
    inverses: dict[str, RightInverse]
    box: Region


def _setup(robot: extjac.Robot, frame: str, chart: str, center: np.ndarray) -> Setup:
    task = extjac.FrameTaskMap(robot, frame, chart)
    box = Region.around(center, 0.4, robot.lower_limits, robot.upper_limits)
    fitted = fit_variational(task, box, MonomialBasis.full(7, 2), GaussRule(3)).augmenter
    inverses: dict[str, RightInverse] = {
        "pinv": PseudoInverse(COND_MAX), "fitted": ExtendedJacobian(fitted, COND_MAX),
        "pinv default": PseudoInverse(), "fitted default": ExtendedJacobian(fitted),
    }
    return Setup(task, inverses, box)


@pytest.fixture(scope="module")
def polycrank() -> Setup:
    # POLYCRANK's reference (all zero) is singular: the box is around Problem 1's start
    return _setup(extjac.load_robot("polycrank"), "tool", "zxz", np.array(pc.PROBLEM_1.x0))


@pytest.fixture(scope="module")
def panda() -> Setup:
    robot = extjac.load_robot("panda", lock_joints=PANDA_FINGERS)
    return _setup(robot, "panda_hand", "zyx", robot.x_reference)


def _inside(setup: Setup, rng: np.random.Generator, box: bool) -> np.ndarray:
    """A configuration drawn uniformly in the joint limits (v), or in the fitted box (x)."""
    if box:
        return setup.box.lower + setup.box.widths * rng.random(setup.task.n)
    limits = setup.task.joint_limits
    v = limits.v_lower + (limits.v_upper - limits.v_lower) * rng.random(setup.task.n)
    return setup.task.robot.joint_map.to_x(v)


def _target(setup: Setup, rng: np.random.Generator) -> np.ndarray:
    """k(x) of a configuration inside the limits; two times in three moved away from it."""
    y = setup.task.value(_inside(setup, rng, box=False))
    if rng.random() < 2 / 3:
        y = y + np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.uniform(-1.0, 1.0, 3)])
    return y


def _check(setup: Setup, traj: extjac.Trajectory, target: np.ndarray) -> None:
    """The documented statuses, finite numbers, and ``completed`` only when the run did its job."""
    assert traj.status in SOLVE_STATUSES, traj.status
    for values in (traj.theta, traj.x, traj.dx, traj.task_error, [traj.velocity_norm]):
        assert np.all(np.isfinite(values)), traj.message
    assert traj.message and "\n" not in traj.message
    assert traj.theta[0] == 0 and traj.theta[-1] <= THETA_MAX + 1e-9
    limits = setup.task.joint_limits
    V = limits.displacements(traj.x)
    inside = bool(np.all(limits.v_lower - SLACK <= V) and np.all(limits.v_upper + SLACK >= V))
    error = np.linalg.norm(setup.task.value(traj.x_final, reference=target) - target)
    if traj.status is Status.COMPLETED:
        assert error <= TOLERANCE and inside, traj.message
        assert traj.theta[-1] == pytest.approx(THETA_MAX)
    if not inside:
        assert traj.status is not Status.COMPLETED and traj.limit_violation is not None, traj.message
    if traj.status is not Status.CHART_SINGULARITY:
        assert abs(traj.final_task_error - error) <= 1e-6 * max(1.0, error), traj.message


def _random_solves(setup: Setup, seed: int) -> dict[str, int]:
    """SOLVES seeded solves, checked; returns how often each status came up."""
    rng = np.random.default_rng(seed)
    counts: dict[str, int] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExtjacWarning)  # motions leaving the fitted box: expected here
        for i in range(SOLVES):
            method = "pinv" if i % 2 == 0 else "fitted"
            options = RUN if (i // 2) % 2 == 0 else DISCRETE
            x0 = _inside(setup, rng, box=method == "fitted")
            target = _target(setup, rng)
            inverse = setup.inverses[method + (" default" if i % 100 < 2 else "")]
            try:
                traj = solve(setup.task, inverse, x0, target, options)
            except SingularityError as err:  # documented: a start that is itself singular
                assert err.singularity.condition > inverse.cond_max and np.array_equal(err.singularity.x, x0)
                counts["singular start"] = counts.get("singular start", 0) + 1
                continue
            _check(setup, traj, target)
            counts[traj.status.value] = counts.get(traj.status.value, 0) + 1
    return counts


def test_random_solves_on_polycrank(polycrank):
    counts = _random_solves(polycrank, seed=20240611)
    assert sum(counts.values()) == SOLVES
    assert counts.get("completed", 0) >= 50  # the reachable targets do get solved
    assert counts.get("kinematic_singularity", 0) and counts.get("outside_limits", 0)


def test_random_solves_on_the_panda(panda):
    counts = _random_solves(panda, seed=20240612)
    assert sum(counts.values()) == SOLVES
    assert counts.get("completed", 0) >= 50
    assert counts.get("algorithmic_singularity", 0) and counts.get("outside_limits", 0)


def test_an_integration_that_fails_near_a_singularity(polycrank):
    """A start near x1 = x2 (a kinematic singularity of POLYCRANK): the integrator's step
    shrinks to nothing. Status ``failed``, what happened, and the motion up to there."""
    x0 = [1.624, 1.801, 1.762, -3.173, -9.308, -13.173, 2.413]
    target = [-0.107, 0.6166, 1.6233, -2.2132, 3.1151, 1.6378]
    traj = solve(polycrank.task, PseudoInverse(), x0, target)
    assert traj.status is Status.FAILED
    assert "integration failed at theta = " in traj.message and "step size" in traj.message
    assert 0 < traj.theta[-1] < 10 and traj.theta.size == 1001
    assert np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.dx)) and np.all(np.isfinite(traj.task_error))
    assert np.array_equal(traj.x[0], x0)


def test_a_discrete_step_onto_a_gimbal_lock(polycrank):
    """Problem 1 with a target at the ZXZ chart's gimbal lock (middle angle 0): Newton's
    first step lands on it. Status ``chart_singularity``, the iterates kept."""
    target = [0.3, 0.51, 1.6, 1.5708, 0.0, 1.5708]
    traj = solve(polycrank.task, PseudoInverse(), pc.PROBLEM_1.x0, target, SolveOptions(discrete=True))
    assert traj.status is Status.CHART_SINGULARITY and traj.singularity.kind == "chart"
    assert traj.theta.tolist() == [0.0, 1.0] and np.all(np.isfinite(traj.task_error))
    assert np.allclose(traj.x[0], pc.PROBLEM_1.x0)


def test_a_discrete_run_far_from_its_target_is_not_completed(polycrank):
    """172 m from the target at θmax: judged against the tolerance, as a continuous run is."""
    target = [100.0, 100.0, 100.0, 1.0, 1.0, 1.0]
    free = solve(polycrank.task, PseudoInverse(), pc.PROBLEM_1.x0, target, SolveOptions(discrete=True, limits="ignore"))
    assert free.status is Status.NOT_CONVERGED and free.final_task_error > 100
    reported = solve(polycrank.task, PseudoInverse(), pc.PROBLEM_1.x0, target, SolveOptions(discrete=True))
    assert reported.status is Status.OUTSIDE_LIMITS and "above the tolerance" in reported.message
