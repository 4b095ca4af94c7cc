"""The solver: Table 1 regressions, convergence, repeatability, singularities, bad input."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest

import extjac
from extjac import backend
from extjac import polycrank as pc
from extjac.augmenters import DesignInfo, MonomialBasis, PolynomialAugmenter, random_polynomial_augmenter
from extjac.augmenters.geometric_settings import GeometricSettings
from extjac.augmenters.polynomial import NONOPTIMAL_SEED
from extjac.errors import InvalidValueError, ShapeError, SingularityError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.paths import CirclePath
from extjac.solver import SolveOptions, solve


def nonoptimal(seed=NONOPTIMAL_SEED):
    aug = random_polynomial_augmenter(7, 2, seed=seed, info=DesignInfo("polycrank", "tool"))
    return ExtendedJacobian(aug, name="nonoptimal")


@pytest.fixture(scope="module")
def runs(polycrank_task):
    out = {}
    for p in pc.PROBLEMS.values():
        for inv in (PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter()), nonoptimal()):
            out[p.name, inv.name] = solve(polycrank_task, inv, p.x0, p.target, SolveOptions(gamma=1.0, theta_max=10.0))
    return out


@pytest.mark.parametrize("problem, method, column, tol", [
    ("1", "pinv", "pinv", 1e-5),
    ("2", "pinv", "pinv", 1e-2),
    ("1", "eq28", "variational", 1e-4),
    ("2", "eq28", "variational", 1e-2),
])
def test_table1(runs, problem, method, column, tol):
    traj = runs[problem, method]
    assert traj.status == "completed"
    paper = pc.TABLE1[problem][column]
    assert abs(traj.velocity_norm / paper - 1) <= tol


@pytest.mark.parametrize("problem", ["1", "2"])
def test_nonoptimal_is_clearly_worse_than_pinv(runs, problem):
    traj = runs[problem, "nonoptimal"]
    assert traj.status == "completed"
    assert traj.velocity_norm > 1.25 * runs[problem, "pinv"].velocity_norm


@pytest.mark.parametrize("key", [(p, m) for p in "12" for m in ("pinv", "eq28", "nonoptimal")])
def test_error_decays_as_exp_minus_gamma_theta(runs, key):
    traj = runs[key]
    ratio = traj.final_task_error / traj.initial_task_error
    assert abs(ratio / np.exp(-10.0) - 1) <= 1e-4
    # ... at every sample, not only at the end (the rate is algorithm-independent)
    assert np.allclose(traj.error_norm, traj.initial_task_error * np.exp(-traj.theta), rtol=1e-4)


def test_velocity_norm_agrees_with_the_samples(runs):
    """The integrated norm and a trapezoid rule over the dense samples agree."""
    traj = runs["1", "pinv"]
    trapezoid = np.trapezoid(traj.speed_squared, traj.theta)
    assert abs(trapezoid / traj.velocity_norm - 1) < 1e-4


def test_trajectories_are_finite_and_end_at_the_target(runs, polycrank_task):
    for (problem, _), traj in runs.items():
        assert np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.dx))
        target = pc.PROBLEMS[problem].target
        assert np.linalg.norm(polycrank_task.error(traj.x_final, target)) < 1e-4
        assert traj.theta[0] == 0 and traj.theta[-1] == 10.0


def test_extended_jacobian_keeps_h_constant(runs):
    aug = pc.eq28_augmenter()
    for problem in "12":
        h = aug.value(runs[problem, "eq28"].x)[:, 0]
        assert np.max(np.abs(h - h[0])) < 1e-8


def test_discrete_algorithm(polycrank_task):
    p = pc.PROBLEM_1
    traj = solve(polycrank_task, PseudoInverse(), p.x0, p.target, SolveOptions(discrete=True))
    assert traj.status == "completed" and traj.discrete
    assert traj.x.shape == (11, 7) and traj.theta[-1] == 10
    assert traj.final_task_error < 1e-12  # γ = 1, Δθ = 1: Newton's method
    small = solve(polycrank_task, PseudoInverse(), p.x0, p.target, SolveOptions(discrete=True, step=0.01))
    # with a small step the discrete algorithm approaches the continuous one
    assert abs(small.velocity_norm / pc.TABLE1["1"]["pinv"] - 1) < 2e-2


# ------------------------------------------------------------------------ repeatability


@pytest.fixture(scope="module")
def loops(polycrank_task):
    x0 = pc.PROBLEM_1.x0
    path = CirclePath(polycrank_task.value(x0), radius=0.05, period=10.0)
    out = {}
    for inv in (PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter())):
        out[inv.name] = solve(polycrank_task, inv, x0, path, SolveOptions(theta_max=50.0, n_samples=501))
    return out


def _returns(traj, x0):
    return [np.linalg.norm(traj.x[np.argmin(np.abs(traj.theta - 10 * k))] - x0) for k in range(1, 6)]


def test_extended_jacobian_is_repeatable(loops):
    traj = loops["eq28"]
    assert traj.status == "completed"
    assert max(_returns(traj, pc.PROBLEM_1.x0)) <= 1e-6
    assert traj.error_norm.max() < 1e-8  # the circle is tracked


def test_pseudo_inverse_drifts(loops):
    traj = loops["pinv"]
    assert traj.status == "completed" and traj.error_norm.max() < 1e-8
    drift = _returns(traj, pc.PROBLEM_1.x0)
    assert drift[0] > 1e-2 and all(b > a for a, b in itertools.pairwise(drift))


# ------------------------------------------------------------------------ singularities


def test_running_into_an_algorithmic_singularity_stops_cleanly(polycrank_task):
    p = pc.PROBLEM_1
    inv = nonoptimal(seed=2)  # this random map's extended Jacobian turns singular on the way
    traj = solve(polycrank_task, inv, p.x0, p.target)
    assert traj.status == "algorithmic_singularity"
    s = traj.singularity
    assert s.kind == "algorithmic" and 0 < s.theta < 10 and s.condition >= inv.cond_max * 0.99
    assert np.all(np.isfinite(traj.x)) and np.all(np.isfinite(traj.dx)) and np.isfinite(traj.velocity_norm)
    assert traj.theta[-1] == pytest.approx(s.theta)
    assert "algorithmic singularity" in traj.message and "theta = " in traj.message
    disc = solve(polycrank_task, inv, p.x0, p.target, SolveOptions(discrete=True, step=0.01))
    assert disc.status == "algorithmic_singularity" and disc.singularity.kind == "algorithmic"
    assert "changed sign" in disc.message and abs(disc.singularity.theta - s.theta) < 0.05
    assert np.all(np.isfinite(disc.x))


def test_start_at_a_kinematic_singularity_is_refused(polycrank_task):
    x0 = np.array(pc.PROBLEM_1.x0)
    x0[3] = x0[4] = 0.0
    with pytest.raises(SingularityError, match="kinematic singularity at x") as err:
        solve(polycrank_task, PseudoInverse(), x0, pc.PROBLEM_1.target)
    assert err.value.theta == 0.0


def test_start_at_an_algorithmic_singularity_is_refused(polycrank_task):
    aug = PolynomialAugmenter(MonomialBasis.from_names(["x3"], 7), [1.0], DesignInfo("polycrank", "tool"))
    with pytest.raises(SingularityError, match="algorithmic singularity"):
        solve(polycrank_task, ExtendedJacobian(aug), pc.PROBLEM_1.x0, pc.PROBLEM_1.target)


# ----------------------------------------------------------------------------- bad input
#: What test_bad_input gives solve itself; the rest goes into its SolveOptions.
CALL_ARGUMENTS = ("x0", "target", "progress", "started")


@pytest.mark.parametrize("kwargs, error, fragment", [
    ({"x0": np.zeros(6)}, ShapeError, "x0: expected 7 values, got 6"),
    ({"target": np.zeros(5)}, ShapeError, "target: expected 6 values, got 5"),
    ({"x0": np.r_[np.nan, np.zeros(6)]}, InvalidValueError, "x0: all values must be finite"),
    ({"target": np.r_[np.inf, np.zeros(5)]}, InvalidValueError, "target: all values must be finite"),
    ({"gamma": -1.0}, InvalidValueError, "gamma must be positive and finite, got -1.0"),
    ({"gamma": 0.0}, InvalidValueError, "gamma must be positive"),
    ({"theta_max": -10.0}, InvalidValueError, "theta_max must be positive"),
    ({"theta_max": np.nan}, InvalidValueError, "theta_max must be positive and finite"),
    ({"x0": np.zeros((2, 7))}, ShapeError, r"x0: expected 7 values, got \(2, 7\)"),
    ({"x0": np.array(pc.PROBLEM_1.x0) + 1e-3j}, InvalidValueError, "x0: expected real numbers, got complex"),
    ({"x0": [10**400] * 7}, InvalidValueError, "x0: expected numbers"),
    ({"target": "abc"}, InvalidValueError, "target: expected numbers, got 'abc'"),
    ({"target": np.zeros((2, 3))}, ShapeError, r"target: expected 6 values, got \(2, 3\)"),
    ({"target": np.r_[0.3, 0.5, -2e3, 0, 0, 0]}, InvalidValueError, "target: task values must lie within ±1000"),
    ({"gamma": "1"}, InvalidValueError, "gamma must be a number, got '1'"),
    ({"gamma": 1e308}, InvalidValueError, r"gamma must be in \(0, 1e\+06\], got 1e\+308"),
    ({"gamma": 10**400}, InvalidValueError, "gamma must be positive and finite"),
    ({"theta_max": 2e6}, InvalidValueError, r"theta_max must be in \[1e-06, 1e\+06\], got 2e\+06"),
    ({"rtol": np.nan}, InvalidValueError, r"rtol must be a finite number in \[2.22e-14, 1\), got nan"),
    ({"rtol": 1.0}, InvalidValueError, r"rtol must be a finite number in \[2.22e-14, 1\), got 1"),
    ({"rtol": 1e-20}, InvalidValueError, r"rtol must be a finite number in \[2.22e-14, 1\), got 1e-20"),
    ({"atol": -1}, InvalidValueError, r"atol must be a finite number in \[0.0, 1.0\], got -1"),
    ({"atol": np.inf}, InvalidValueError, "atol must be a finite number"),
    ({"n_samples": 1}, InvalidValueError, r"n_samples must be an integer in \[2, 1000001\], got 1"),
    ({"n_samples": 2.5}, InvalidValueError, "n_samples must be an integer"),
    ({"max_steps": 0}, InvalidValueError, r"max_steps must be an integer in \[1, 100000000\], got 0"),
    ({"max_steps": "many"}, InvalidValueError, "max_steps must be an integer"),
    ({"time_budget": np.nan}, InvalidValueError, "time_budget must be positive and finite, got nan"),
    ({"tolerance": -1e-3}, InvalidValueError, "tolerance must be positive and finite"),
    ({"step": 0.0}, InvalidValueError, "step must be positive and finite, got 0.0"),
    ({"discrete": "yes"}, InvalidValueError, "discrete must be True or False, got 'yes'"),
    ({"discrete": True, "step": 1e-320}, InvalidValueError, "takes inf steps, more than max_steps = 100000"),
    ({"discrete": True, "step": 0.5, "gamma": 4.0}, InvalidValueError, "gamma [*] step must be below 2"),
    ({"discrete": True, "step": 20.0, "gamma": 0.05}, InvalidValueError, "step must be at most theta_max = 10"),
    ({"limits": "soft"}, InvalidValueError, "limits must be 'report', 'clamp' or 'ignore', got 'soft'"),
    ({"progress": 3}, InvalidValueError, "progress must be a callable"),
    ({"started": 1e300}, InvalidValueError, r"started \(a time.monotonic\(\) instant\) must be a finite number"),
    ({"started": "now"}, InvalidValueError, "started"),
])
def test_bad_input(polycrank_task, kwargs, error, fragment):
    """Each bad value refused with its message, by solve or by the SolveOptions it is given in."""
    call = {"x0": pc.PROBLEM_1.x0, "target": pc.PROBLEM_1.target}
    call.update({k: v for k, v in kwargs.items() if k in CALL_ARGUMENTS})
    settings = {k: v for k, v in kwargs.items() if k not in CALL_ARGUMENTS}
    with pytest.raises(error, match=fragment):
        solve(polycrank_task, PseudoInverse(), options=SolveOptions(**settings), **call)



def test_the_options_are_checked_once_and_stay_checked(polycrank_task):
    """SolveOptions are frozen, converted when made (an integral float is an int), and
    checked again when replaced; solve takes nothing else as its options."""
    import dataclasses

    options = SolveOptions(gamma=2, n_samples=11.0)
    assert options.gamma == 2.0 and type(options.gamma) is float and type(options.n_samples) is int
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.gamma = 3.0  # type: ignore[misc]
    with pytest.raises(InvalidValueError, match="theta_max must be positive"):
        dataclasses.replace(options, theta_max=-1.0)
    assert SolveOptions() == SolveOptions(gamma=1.0, theta_max=10.0, n_samples=1001, limits="report")
    p = pc.PROBLEM_1
    with pytest.raises(InvalidValueError, match=r"options must be SolveOptions\(...\) or None, got \{'gamma': 2\}"):
        solve(polycrank_task, PseudoInverse(), p.x0, p.target, {"gamma": 2})  # type: ignore[arg-type]


def test_operands_that_are_not_a_task_or_an_inverse(polycrank_task):
    p = pc.PROBLEM_1
    with pytest.raises(InvalidValueError, match="inverse must be a RightInverse .* got str"):
        solve(polycrank_task, "pinv", p.x0, p.target)
    with pytest.raises(InvalidValueError, match="task_map must be a TaskMap .* got Robot"):
        solve(polycrank_task.robot, PseudoInverse(), p.x0, p.target)


@pytest.mark.parametrize("which, samples, budget", [("python", 300_001, 0.5), ("core", 1_000_001, 0.15)])
def test_the_budget_counts_the_sampling_too(polycrank_task, which, samples, budget):
    """Evaluating dx/dθ at this many samples takes far longer than the budget (the core
    is faster: more samples, less time): the run reaches θmax first, samples until time
    is up, interpolates the rest between the integrator's steps and says so: ``timeout``,
    soon after the budget. "Soon" is measured against the same run without a budget, on
    the same machine, so that a loaded machine, slower at both, passes as well."""
    if which == "core" and not backend.available():
        pytest.skip("needs the compiled core")
    p = pc.PROBLEM_1
    with backend.use(which):
        started = time.monotonic()
        solve(polycrank_task, PseudoInverse(), p.x0, p.target, SolveOptions(n_samples=samples, time_budget=600.0))
        unbudgeted = time.monotonic() - started
        started = time.monotonic()
        traj = solve(polycrank_task, PseudoInverse(), p.x0, p.target,
                     SolveOptions(n_samples=samples, time_budget=budget))
    elapsed = time.monotonic() - started
    assert traj.status == "timeout" and "ran out while the trajectory was sampled" in traj.message
    # stopped well before the whole sampling (a small overshoot, not the many seconds)
    assert elapsed < budget + 0.5 * (unbudgeted - budget) and traj.wall_time <= elapsed, (elapsed, unbudgeted)
    assert traj.theta.size == samples and traj.theta[-1] == 10.0
    assert np.all(np.isfinite(traj.dx)) and np.all(np.isfinite(traj.task_error))
    reference = solve(polycrank_task, PseudoInverse(), p.x0, p.target, SolveOptions(n_samples=11))
    coarse = slice(None, None, (samples - 1) // 10)
    # the trajectory itself is exact; dx/dθ and the error are interpolated where time ran out
    assert np.allclose(traj.x[coarse], reference.x, atol=1e-9)
    assert np.allclose(traj.dx[coarse], reference.dx, atol=0.05 * np.abs(reference.dx).max())
    assert np.allclose(traj.task_error[coarse], reference.task_error, atol=1e-2)
    error = np.linalg.norm(polycrank_task.value(traj.x_final, reference=p.target) - p.target)
    assert traj.final_task_error == pytest.approx(error, rel=1e-9)


def test_the_budget_counts_from_started(polycrank_task):
    """A budget already spent before the call (the caller's set-up): the run stops at
    once with its start, status ``timeout``."""
    p = pc.PROBLEM_1
    traj = solve(polycrank_task, PseudoInverse(), p.x0, p.target, SolveOptions(time_budget=1.0),
                 started=time.monotonic() - 2.0)
    assert traj.status == "timeout" and traj.theta.tolist() == [0.0] and np.array_equal(traj.x[0], p.x0)
    assert np.all(np.isfinite(traj.dx)) and traj.wall_time >= 2.0
    disc = solve(polycrank_task, PseudoInverse(), p.x0, p.target, SolveOptions(discrete=True, time_budget=1.0),
                 started=time.monotonic() - 2.0)
    assert disc.status == "timeout" and disc.theta.tolist() == [0.0]
    fresh = solve(polycrank_task, PseudoInverse(), p.x0, p.target, started=time.monotonic())
    assert fresh.status == "completed"


def test_a_path_that_turns_non_finite_is_refused_not_passed_on(polycrank_task):
    """A user's TaskPath whose value becomes NaN at θ = 5: one line naming θ, no NaN
    reaches the task map."""
    from extjac.paths import TaskPath

    y0 = polycrank_task.value(np.asarray(pc.PROBLEM_1.x0))

    class Broken(TaskPath):
        m = 6

        def __call__(self, theta):
            return (y0 if theta < 5 else np.full(6, np.nan)), np.zeros(6)

    for discrete in (False, True):
        with pytest.raises(InvalidValueError, match="the target path gives non-finite values at theta = 5"):
            solve(polycrank_task, PseudoInverse(), pc.PROBLEM_1.x0, Broken(), SolveOptions(discrete=discrete))


def test_a_discrete_run_at_the_largest_gain_stays_finite(polycrank_task):
    """A target 1.5 km away (out of reach) with γΔθ = 1.99, just below the bound, for a
    thousand steps: the joints wander far, the numbers stay finite, the run is not
    converged."""
    p = pc.PROBLEM_1
    target = np.r_[900.0, -900.0, 900.0, p.target[3:]]
    traj = solve(polycrank_task, PseudoInverse(), p.x0, target,
                 SolveOptions(discrete=True, gamma=1.99, theta_max=1e3, limits="ignore"))
    assert traj.status == "not_converged" and traj.final_task_error > 1e3 and np.abs(traj.x).max() > 1e5
    for values in (traj.x, traj.dx, traj.task_error, [traj.velocity_norm]):
        assert np.all(np.isfinite(values))


def test_runs_that_stop_early_are_statuses_on_the_command_line(capsys):
    """A failed integration, a discrete step onto a gimbal
    lock and a discrete run far from its target are statuses, exit 3, results printed."""
    import json

    from extjac.cli import main

    failing = ["--x0", "1.624", "1.801", "1.762", "-3.173", "-9.308", "-13.173", "2.413",
               "--target", "-0.107", "0.6166", "1.6233", "-2.2132", "3.1151", "1.6378"]
    for argv, status in [
        (failing, "failed"),
        (["--problem", "1", "--target", "0.3", "0.51", "1.6", "1.5708", "0", "1.5708", "--discrete"],
         "chart_singularity"),
        (["--target", "100", "100", "100", "1", "1", "1", "--discrete", "--limits", "ignore"], "not_converged"),
    ]:
        assert main(["solve", *argv, "--json"]) == 3
        captured = capsys.readouterr()
        out = json.loads(captured.out)
        assert out["status"] == status and "Traceback" not in captured.err
        assert all(np.isfinite(out["x_final"])) and np.isfinite(out["final_task_error"])


def test_summary_is_json_ready(runs):
    import json

    s = runs["2", "eq28"].to_dict()
    assert json.loads(json.dumps(s))["status"] == "completed"
    assert set(s) >= {"method", "velocity_norm", "final_task_error", "x_final", "theta_max", "gamma", "status"}


def test_paper_singular_set_is_not_a_kinematic_singularity(polycrank_task):
    """x5 = π is 'singular' in the paper because ω of Eq. 26 blows up there; J keeps
    full rank, so the pseudo-inverse starts there without complaint."""
    x0 = np.array(pc.PROBLEM_1.x0)
    x0[4] = np.pi
    assert pc.omega_singular(x0)
    traj = solve(polycrank_task, PseudoInverse(), x0, pc.PROBLEM_1.target)
    assert traj.status == "completed" and traj.final_task_error < 1e-4


# ----------------------------------------------------------- honest statuses


@pytest.fixture(scope="module")
def xarm7_task():
    return extjac.FrameTaskMap(extjac.load_robot("xarm7"), "link_eef", "log")


XARM_X0 = np.array([0.3, 0.2, 0.1, 1.2, 0.2, -0.6, 0.3])
XARM_TARGET = np.array([0.2, -0.4, 0.3, 0.0, 1.5, 0.0])


def test_a_motion_through_the_joint_limits_is_outside_limits(xarm7_task):
    """Newton's steps reach the target, but joint 7 passes 2π on the way: not a solution."""
    traj = solve(xarm7_task, PseudoInverse(), XARM_X0, XARM_TARGET, SolveOptions(discrete=True))
    assert traj.final_task_error < 1e-12  # the task is met ...
    v = traj.limit_violation  # ... by a motion the arm cannot make
    assert traj.status == "outside_limits" and not traj.status.success
    assert v.joint == "joint7" and v.coordinate == 6 and v.value > v.bound == pytest.approx(2 * np.pi)
    assert v.by == pytest.approx(v.value - 2 * np.pi) and v.theta == 2.0
    assert "joint 'joint7' leaves its limits at theta = 2" in traj.message
    assert traj.to_dict()["limit_violation"]["joint"] == "joint7"


def test_ignoring_the_limits_leaves_the_task_error(xarm7_task):
    traj = solve(xarm7_task, PseudoInverse(), XARM_X0, XARM_TARGET, SolveOptions(limits="ignore", tolerance=1e-4))
    # the continuous run ends at 1.2e-4 > 1e-4: not converged, whatever the limits
    assert traj.limit_violation is None and traj.status == "not_converged"
    assert "above the tolerance 0.0001" in traj.message and traj.final_task_error > 1e-4
    assert solve(xarm7_task, PseudoInverse(), XARM_X0, XARM_TARGET, SolveOptions(limits="ignore")).status == "completed"


@pytest.mark.parametrize("discrete", [False, True])
def test_clamped_motions_stay_inside_the_limits(xarm7_task, discrete):
    from extjac.solver.limit_checks import first_violation

    traj = solve(xarm7_task, PseudoInverse(), XARM_X0, XARM_TARGET, SolveOptions(limits="clamp", discrete=discrete))
    box = xarm7_task.joint_limits
    assert first_violation(box, traj.x, traj.theta, tol=1e-6 if not discrete else 1e-12) is None
    # inside the limits the target is out of reach: honest, not "completed"
    assert traj.status == "not_converged" and traj.final_task_error > 1e-3


def test_the_paper_runs_end_within_the_default_tolerance(polycrank_task):
    from extjac.solver import DEFAULT_TOLERANCE

    traj = solve(polycrank_task, PseudoInverse(), pc.PROBLEM_1.x0, pc.PROBLEM_1.target)
    assert traj.status == "completed" and traj.final_task_error < DEFAULT_TOLERANCE == traj.tolerance
    # Eq. 2 divides the error by e^{γ θmax}: a tighter tolerance needs a longer run
    assert solve(polycrank_task, PseudoInverse(), pc.PROBLEM_1.x0, pc.PROBLEM_1.target,
                 SolveOptions(tolerance=1e-6)).status == "not_converged"


def test_bad_limit_mode(polycrank_task):
    with pytest.raises(InvalidValueError, match="limits must be 'report', 'clamp' or 'ignore', got 'cut'"):
        solve(polycrank_task, PseudoInverse(), pc.PROBLEM_1.x0, pc.PROBLEM_1.target, SolveOptions(limits="cut"))


def test_an_excursion_between_two_samples_is_caught():
    """A joint that passes its limit and comes back between two output samples: the
    limits are checked at every integration step, not only at the samples."""
    robot = extjac.load_robot("polycrank")
    task = extjac.FrameTaskMap(robot, "tool", "zxz")
    p = pc.PROBLEM_1
    free = solve(task, PseudoInverse(), p.x0, p.target, SolveOptions(limits="ignore"))
    V = robot.joint_map.to_v(free.x)
    peak = V.max(axis=0) - np.maximum(V[0], V[-1])
    j = int(np.argmax(peak))  # the joint whose motion rises most above both its ends
    assert peak[j] > 1e-2
    model = robot.model.copy()  # the limits are read when a robot is made: a model of its own
    model.upperPositionLimit[j] = max(V[0, j], V[-1, j]) + 0.5 * peak[j]
    limited = extjac.load_robot(model, joint_map=robot.joint_map, name=robot.name)
    limited_task = extjac.FrameTaskMap(limited, "tool", "zxz")
    coarse = solve(limited_task, PseudoInverse(), p.x0, p.target, SolveOptions(n_samples=3))
    fine = solve(limited_task, PseudoInverse(), p.x0, p.target)
    assert coarse.status == fine.status == "outside_limits"
    assert coarse.limit_violation.coordinate == fine.limit_violation.coordinate == j
    assert abs(coarse.limit_violation.theta - fine.limit_violation.theta) < 0.05


@pytest.mark.parametrize("dh", ["fd", "sensitivity"])
def test_the_budget_holds_when_one_batch_of_the_inverse_is_expensive(polycrank_task, dh):
    # 100,000 RK4 steps: one batch of samples of this design takes far longer than the budget
    geo = ExtendedJacobian(pc.geometric_augmenter(steps=100_000, dh=dh))
    began = time.monotonic()
    traj = solve(polycrank_task, geo, pc.PROBLEM_1.x0, pc.PROBLEM_1.target, SolveOptions(time_budget=1.5))
    assert time.monotonic() - began < 1.5 + 2.0
    assert traj.status == "timeout" and "wall-clock budget" in traj.message
    assert np.all(np.isfinite(traj.dx)) and np.all(np.isfinite(traj.x))


def test_the_budget_holds_when_even_the_start_check_is_expensive(panda_robot):
    # a Pinocchio ω is integrated by RK4 even at one point: 100,000 steps take minutes
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "log")
    x0 = panda_robot.x_reference
    geo = ExtendedJacobian(extjac.GeometricAugmenter(task, x0, settings=GeometricSettings(steps=100_000)))
    target = task.value(x0) + np.array([0.03, 0.02, -0.02, 0.0, 0.0, 0.0])
    for discrete in (False, True):
        began = time.monotonic()
        traj = solve(task, geo, x0, target, SolveOptions(time_budget=1.0, discrete=discrete))
        assert time.monotonic() - began < 1.0 + 2.0
        assert traj.status == "timeout"
        assert np.all(np.isfinite(traj.dx))
