"""The continuous algorithm's steps in the compiled core against the Python reference.

The expected values come from the Python backend (``backend.use("python")``) or from
scipy's own DOP853 and Dop853DenseOutput. Tolerances: the two backends' right-hand
sides differ by rounding (1e-16 relative), and the step-size control amplifies that
in the step sequence (the error estimate is a difference of nearly equal sums), so
whole runs agree to the integration's own accuracy (rtol 1e-10 over many steps):
1e-9 relative on the velocity norm and 1e-8 on the joints.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import DOP853
from scipy.integrate._ivp.rk import Dop853DenseOutput

import extjac
from extjac import backend
from extjac import polycrank as pc
from extjac.augmenters import DesignInfo, random_polynomial_augmenter
from extjac.cyclic import circle, repeat
from extjac.errors import ChartError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.methods import make_inverse
from extjac.paths import ConstantTarget, FunctionPath
from extjac.solver import SolveOptions, core_tracking, solve
from extjac.solver.step import one_step
from extjac.solver.system import IKSystem

pytestmark = pytest.mark.skipif(not backend.available(), reason="the compiled core is not built")


@pytest.fixture
def core_steps(monkeypatch):
    """The steps each call of the core took, in a list (the calls made by the solver)."""
    taken: list[int] = []
    advance = core_tracking.CoreTracker.advance

    def spy(self, *args):
        count = advance(self, *args)
        taken.append(count)
        return count

    monkeypatch.setattr(core_tracking.CoreTracker, "advance", spy)
    return taken


@pytest.fixture(scope="module")
def panda_fitted(panda_robot):
    from extjac.bench.run import fitted_panda_map

    return fitted_panda_map(panda_robot)[0]


def _repeat_case(name, polycrank_task, panda_robot, panda_fitted):
    if name.startswith("polycrank"):
        x0 = np.array(pc.PROBLEM_1.x0)
        return polycrank_task, make_inverse(name.split("-")[1], polycrank_task), x0
    hand = extjac.FrameTaskMap(panda_robot, "panda_hand", "log")
    inverse = PseudoInverse() if name == "panda-pinv" else ExtendedJacobian(panda_fitted)
    return hand, inverse, np.array(panda_robot.x_reference)


@pytest.mark.parametrize("name", ["polycrank-eq28", "polycrank-pinv", "panda-pinv", "panda-fitted"])
def test_repeat_matches_python(name, polycrank_task, panda_robot, panda_fitted, core_steps):
    task, inverse, x0 = _repeat_case(name, polycrank_task, panda_robot, panda_fitted)
    path = circle(task, x0, 0.05, period=10.0)
    core = repeat(task, inverse, x0, path, cycles=10)
    assert sum(core_steps) > 100  # the core took the steps
    with backend.use("python"):
        ref = repeat(task, inverse, x0, path, cycles=10)
    assert core.status == ref.status == "completed"
    np.testing.assert_allclose(core.drift_per_cycle, ref.drift_per_cycle, rtol=0, atol=1e-8)
    assert core.velocity_norm == pytest.approx(ref.velocity_norm, rel=1e-9)
    np.testing.assert_allclose(core.trajectory.x, ref.trajectory.x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(core.trajectory.dx, ref.trajectory.dx, rtol=0, atol=1e-8)


@pytest.mark.parametrize("problem", ["1", "2"])
@pytest.mark.parametrize("method", ["pinv", "eq28"])
def test_solve_matches_python(problem, method, polycrank_task, core_steps):
    p = pc.PROBLEMS[problem]
    inverse = make_inverse(method, polycrank_task)
    core = solve(polycrank_task, inverse, p.x0, p.target)
    assert sum(core_steps) > 0
    with backend.use("python"):
        ref = solve(polycrank_task, inverse, p.x0, p.target)
    assert core.status == ref.status == "completed"
    assert core.velocity_norm == pytest.approx(ref.velocity_norm, rel=1e-9)
    np.testing.assert_allclose(core.x_final, ref.x_final, rtol=0, atol=1e-9)


def test_a_singularity_is_found_after_the_core_hands_over(polycrank_task, core_steps):
    """The core stops short of the step where the condition number passes its limit;
    the Python loop takes that step and locates the crossing, as on the Python backend."""
    p = pc.PROBLEM_1
    aug = random_polynomial_augmenter(7, 2, seed=2, info=DesignInfo("polycrank", "tool"))
    inverse = ExtendedJacobian(aug, name="nonoptimal")
    core = solve(polycrank_task, inverse, p.x0, p.target)
    assert core_steps and core_steps[0] > 10
    with backend.use("python"):
        ref = solve(polycrank_task, inverse, p.x0, p.target)
    assert core.status == ref.status == "algorithmic_singularity"
    assert core.singularity.kind == ref.singularity.kind == "algorithmic"
    assert core.singularity.theta == pytest.approx(ref.singularity.theta, rel=1e-9)
    np.testing.assert_allclose(core.x_final, ref.x_final, rtol=0, atol=1e-9)


def test_a_failed_integration_has_the_same_status(polycrank_task, core_steps):
    """A run whose step size collapses (scipy's 'step size is less than spacing')."""
    x0 = [1.624, 1.801, 1.762, -3.173, -9.308, -13.173, 2.413]
    target = [-0.107, 0.6166, 1.6233, -2.2132, 3.1151, 1.6378]
    core = solve(polycrank_task, PseudoInverse(), x0, target)
    assert sum(core_steps) > 0
    with backend.use("python"):
        ref = solve(polycrank_task, PseudoInverse(), x0, target)
    assert core.status == ref.status == "failed"
    assert "step size" in core.message and core.theta[-1] == pytest.approx(ref.theta[-1], rel=1e-9)


def test_the_step_budget_is_honoured(polycrank_task, core_steps):
    p = pc.PROBLEM_1
    core = solve(polycrank_task, PseudoInverse(), p.x0, p.target, SolveOptions(max_steps=7))
    assert core_steps == [7]
    with backend.use("python"):
        ref = solve(polycrank_task, PseudoInverse(), p.x0, p.target, SolveOptions(max_steps=7))
    assert core.status == ref.status == "max_steps"
    assert "after the maximum of 7 steps" in core.message


def test_the_core_stops_at_its_deadline(polycrank_task):
    module = backend.core()
    p = pc.PROBLEM_1
    y0 = np.append(p.x0, 0.0)
    out = module.track(polycrank_task.core_task(), PseudoInverse().core_inverse(), False, np.array(p.target), 0.0,
                       1.0, np.zeros(3), np.zeros(3), 1.0, 0.0, y0, np.ones(8), 0.01, 10.0, 1e-10, np.full(8, 1e-12),
                       100, 0.0)
    assert out[0].size == 0 and out[9] == module.TRACK_DEADLINE


def test_one_core_step_is_scipys(polycrank_task):
    """From the same state, one step of the core equals one step of scipy's DOP853 on
    the same right-hand side: the end point, its slope and the dense output's F."""
    module = backend.core()
    p = pc.PROBLEM_2
    inverse = make_inverse("eq28", polycrank_task)
    y = np.array(p.target)

    def rhs(theta, z):
        dx = one_step(polycrank_task, inverse, z[:7], y, np.zeros(6), 1.0)[0].dx
        return np.append(dx, dx @ dx)

    stepper = DOP853(rhs, 0.0, np.append(p.x0, 0.0), 10.0, rtol=1e-10, atol=1e-12, first_step=0.05)
    f0 = stepper.f.copy()
    stepper.step()
    F = stepper.dense_output().F
    t_old, t, y_old, f, flat, t_end, y_end, f_end, _, stop, _ = module.track(
        polycrank_task.core_task(), inverse.core_inverse(), False, y, 0.0, 1.0, np.zeros(3), np.zeros(3), 1.0, 0.0,
        np.append(p.x0, 0.0), f0, 0.05, 10.0, 1e-10, np.full(8, 1e-12), 1, 60.0)
    assert stop == module.TRACK_STEPS and t_old.tolist() == [0.0] and t.tolist() == [stepper.t] == [t_end]
    assert y_old[0].tolist() == np.append(p.x0, 0.0).tolist()
    np.testing.assert_allclose(y_end, stepper.y, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(f_end, stepper.f, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(f[0], stepper.f, rtol=1e-12, atol=1e-14)
    # rows 3-6 of F are h D K, sums of ~16 terms of size |h f| that nearly cancel:
    # the rounding of those sums, relative to the step's change F[0] = Δz
    np.testing.assert_allclose(flat.reshape(7, 8), F, rtol=0, atol=1e-12 * np.abs(F[0]).max())


def test_core_pieces_are_scipys_dense_output():
    rng = np.random.default_rng(3)
    F = rng.normal(size=(4, 7, 5)) * np.logspace(0, -6, 7)[None, :, None]
    y_old = rng.normal(size=(4, 5))
    C = core_tracking.power_coefficients(F)
    theta = np.linspace(2.0, 2.5, 11)
    for k in range(4):
        piece, ref = core_tracking.CorePiece(2.0, 2.5, y_old[k], C[k]), Dop853DenseOutput(2.0, 2.5, y_old[k], F[k])
        np.testing.assert_allclose(piece(theta), ref(theta), rtol=0, atol=1e-14)
        np.testing.assert_allclose(piece(2.3), ref(2.3), rtol=0, atol=1e-14)
        assert piece(2.3).shape == (5,) and piece(theta).shape == (5, 11)


def test_the_python_loop_runs_where_the_core_cannot(polycrank_task, core_steps):
    """A path the core does not hold, the clamped limits, the Python backend."""
    p = pc.PROBLEM_1
    y0 = polycrank_task.value(p.x0)
    target = ConstantTarget(p.target)
    user = FunctionPath(lambda theta: (y0, np.zeros(6)), m=6, period=10.0)
    solve(polycrank_task, PseudoInverse(), p.x0, user, SolveOptions(theta_max=1.0))
    solve(polycrank_task, PseudoInverse(), p.x0, target, SolveOptions(theta_max=1.0, limits="clamp"))
    with backend.use("python"):
        solve(polycrank_task, PseudoInverse(), p.x0, target, SolveOptions(theta_max=1.0))
    assert core_steps == []
    solve(polycrank_task, PseudoInverse(), p.x0, target, SolveOptions(theta_max=1.0))
    assert sum(core_steps) > 0


def test_a_run_split_into_chunks_is_the_same_run(polycrank_task, core_steps, monkeypatch):
    """Calls of the core of at most CHUNK_SECONDS, with a Python step between two: the
    hand-over (scipy's stepper restarted where the core stopped) changes nothing."""
    p = pc.PROBLEM_2
    whole = solve(polycrank_task, PseudoInverse(), p.x0, p.target)
    assert len(core_steps) == 1
    monkeypatch.setattr(core_tracking, "CHUNK_SECONDS", 1e-5)
    core_steps.clear()
    chunked = solve(polycrank_task, PseudoInverse(), p.x0, p.target)
    assert len(core_steps) > 2 and chunked.status == whole.status == "completed"
    assert chunked.velocity_norm == pytest.approx(whole.velocity_norm, rel=1e-9)
    np.testing.assert_allclose(chunked.x, whole.x, rtol=0, atol=1e-9)


@pytest.mark.filterwarnings("ignore:chart 'zxz' is singular")
def test_core_samples_are_the_systems(polycrank_task, panda_robot):
    """dx/dθ and the task errors at many samples, against IKSystem.sample on the Python
    backend (one-point quantities: 1e-12); at a gimbal lock, the same ChartError."""
    x0 = np.array(pc.PROBLEM_1.x0)
    path = circle(polycrank_task, x0, 0.05, period=10.0)
    system = IKSystem(polycrank_task, make_inverse("eq28", polycrank_task), path, 0.7)
    theta = np.linspace(0.0, 10.0, 9)
    X = x0 + 0.05 * np.random.default_rng(4).normal(size=(9, 7))
    dX, E = core_tracking.tracker(system).sample(theta, X)
    with backend.use("python"):
        ref_dX, ref_E = system.sample(theta, X)
    np.testing.assert_allclose(dX, ref_dX, rtol=0, atol=1e-12)
    np.testing.assert_allclose(E, ref_E, rtol=0, atol=1e-12)
    hand = extjac.FrameTaskMap(panda_robot, "panda_hand", "zxz")  # x = 0: the hand points straight down
    x_ok = np.array(panda_robot.x_reference)
    locked = IKSystem(hand, PseudoInverse(), ConstantTarget(hand.value(x_ok)), 1.0)
    with pytest.raises(ChartError) as core_error:
        core_tracking.tracker(locked).sample(np.zeros(2), np.array([x_ok, np.zeros(7)]))
    with backend.use("python"), pytest.raises(ChartError) as ref_error:
        locked.sample(np.zeros(2), np.array([x_ok, np.zeros(7)]))
    assert str(core_error.value) == str(ref_error.value)
