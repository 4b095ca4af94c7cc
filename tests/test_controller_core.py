r"""The compiled controller (``extjac._core.Controller``) against its numpy reference
(:func:`extjac.controller.tick.reference_tick`, under ``backend.use("python")``).

The same ticks on both paths: x after every tick within 1e-12 rad and the same number of
Newton iterations, for the pseudo-inverse, the posture baseline, the fitted Panda design,
POLYCRANK with the paper's Eq. 28 and a geometric design; its state, its batched run and
its errors as the reference has them.

Why 1e-12: both paths run Pinocchio's C++ kinematics and closed-form charts in double, and
their solves are backward stable with forward errors of a few ε κ (κ ≈ 10 here) per
update; a tick ends where F(x) = 0 to 1e-12, and the extended and posture ticks pull x back
to that solution tick after tick, so round-off does not accumulate beyond ~1e-14. The
pseudo-inverse leaves the null-space component of x uncontrolled: its round-off adds up as
a random walk, still far below 1e-12 over the few hundred ticks compared.

Why the Panda task uses XYZ angles and not the ZXZ of the examples: at the Panda's
reference pose the hand points down, 1e-4 rad from ZXZ's gimbal lock (β = π), where the
angles' round-off (ε times a rate matrix of norm 1e4) is the size of the tolerance 1e-12;
the last iteration of a tick then depends on round-off, and the two paths may stop one
iteration apart. XYZ angles are regular there (β ≈ 0).

Iterations: the two paths take the same number, except possibly where a tick's residual
sits at the tolerance, so that round-off decides whether one more update is taken: then
they differ by one, and the path that stopped first did so within a factor
:data:`AT_TOLERANCE` below the tolerance (checked).

Errors are the reference's, type and message: a NaN target raises InvalidValueError, a
target of the wrong shape the ShapeError of the same check (``as_point``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import extjac
from extjac import backend
from extjac import polycrank as pc
from extjac.bench.run import fitted_panda_map
from extjac.controller import Controller, ControllerOptions, ControllerState, Posture
from extjac.errors import InvalidValueError, ShapeError, SingularityError, TrackingError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.methods import MethodOptions, make_inverse
from extjac.paths import CirclePath
from helpers import require_core_or_skip_module

require_core_or_skip_module()

#: x of the two paths after each tick (rad).
X_TOL = 1e-12
#: Where the iteration counts differ, the path that stopped first stopped within this
#: factor below the tolerance (round-off decided).
AT_TOLERANCE = 100.0
OPTIONS = ControllerOptions(rate=1000.0)


@pytest.fixture(scope="module")
def panda_task(panda_robot):
    return extjac.FrameTaskMap(panda_robot, "panda_hand", "xyz")


@pytest.fixture(scope="module")
def fitted(panda_robot):
    return fitted_panda_map(panda_robot, points=1 << 12)[0]


def circle_targets(task: extjac.FrameTaskMap, x0: np.ndarray, ticks: int, radius: float = 0.05,
                   rate: float = 1000.0) -> np.ndarray:
    """The first ``ticks`` targets of a circle of the tool position through k(x0), one loop
    a second at ``rate`` (θ = time)."""
    path = CirclePath(task.value(x0), radius, 1.0, (0, 0, 1))
    return path.sample(np.arange(1, ticks + 1) / rate)[0]


def core_controller(task: extjac.FrameTaskMap, design: Any, x0: np.ndarray,
                    options: ControllerOptions = OPTIONS) -> Controller:
    with backend.use("core"):
        ctl = Controller(task, design, options, x0)
    assert ctl._twin is not None, "the compiled controller is not in use: nothing would be compared"
    return ctl


def reference_run(task: extjac.FrameTaskMap, design: Any, x0: np.ndarray, Y: np.ndarray,
                  options: ControllerOptions = OPTIONS) -> Any:
    with backend.use("python"):
        ctl = Controller(task, design, options, x0)
        assert ctl._twin is None
        return ctl.run(Y)


def assert_same_ticks(core: Any, ref: Any, n: int) -> None:
    """Two runs agree tick by tick (see the module docstring)."""
    assert core.error is None and ref.error is None, (core.error, ref.error)
    assert core.ticks == ref.ticks
    dx = np.max(np.abs(core.x - ref.x), axis=1)
    assert dx.max() <= X_TOL, f"x differs by {dx.max():.2e} rad at tick {int(dx.argmax()) + 1}"
    di = core.iterations - ref.iterations
    assert np.all(np.abs(di) <= 1), di
    for a in np.flatnonzero(di):
        first = core.residual[a] if di[a] < 0 else ref.residual[a]
        assert OPTIONS.tolerance / AT_TOLERANCE < first <= OPTIONS.tolerance, (a, first)
    # κ₁ of the core against κ₂ of the reference: κ₂ / n ≤ κ₁ ≤ n κ₂ for n × n matrices
    ratio = core.condition / ref.condition
    assert np.all((ratio >= 1 / n * (1 - 1e-9)) & (ratio <= n * (1 + 1e-9))), ratio
    for name in ("residual", "position_error", "orientation_error"):
        assert np.all(getattr(core, name) <= OPTIONS.tracking_tolerance)


@pytest.mark.parametrize("kind", ["pinv", "posture", "fitted"])
def test_panda_ticks_agree_with_the_reference(panda_task, fitted, kind):
    design = {"pinv": PseudoInverse(), "posture": Posture(), "fitted": ExtendedJacobian(fitted)}[kind]
    x0 = panda_task.reference
    Y = circle_targets(panda_task, x0, 150)
    core = core_controller(panda_task, design, x0).run(Y)
    assert_same_ticks(core, reference_run(panda_task, design, x0, Y), panda_task.n)
    assert np.all(core.iterations >= 1)  # every tick moved: the comparison is not of standing still


@pytest.mark.parametrize("kind", ["pinv", "fitted"])
def test_log_chart_ticks_at_100_hz_agree_with_the_reference(panda_robot, fitted, kind):
    """The bench's log chart at a tenth of the rate: a tick's motion is ten times larger,
    the iterate after the first exact update has not converged (it is measured without
    the Jacobian first, then differentiated after all) and every tick takes three updates
    on both paths, the first with the last tick's rows."""
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "log")
    design = {"pinv": PseudoInverse(), "fitted": ExtendedJacobian(fitted)}[kind]
    options = ControllerOptions(rate=100.0)
    x0 = task.reference
    Y = circle_targets(task, x0, 60, rate=100.0)
    core = core_controller(task, design, x0, options).run(Y)
    assert_same_ticks(core, reference_run(task, design, x0, Y, options), task.n)
    assert np.all(core.iterations == 3), np.bincount(core.iterations)


def test_polycrank_eq28_ticks_agree_with_the_reference(polycrank_task):
    design = make_inverse("eq28", polycrank_task)
    x0 = np.array(pc.PROBLEM_1.x0)
    Y = circle_targets(polycrank_task, x0, 150)
    core = core_controller(polycrank_task, design, x0).run(Y)
    assert_same_ticks(core, reference_run(polycrank_task, design, x0, Y), polycrank_task.n)


def test_geometric_panda_ticks_agree_with_the_reference(panda_task):
    # Dh by the sensitivity on both paths ("auto" picks differences in Python)
    design = make_inverse("geometric", panda_task, MethodOptions(dh="sensitivity"))
    assert isinstance(design, ExtendedJacobian)
    x0 = panda_task.reference
    Y = circle_targets(panda_task, x0, 3)
    core = core_controller(panda_task, design, x0).run(Y)
    assert_same_ticks(core, reference_run(panda_task, design, x0, Y), panda_task.n)


@pytest.mark.parametrize("robot", ["panda", "polycrank"])
def test_step_returns_the_configuration_of_x(panda_task, polycrank_task, robot):
    task = panda_task if robot == "panda" else polycrank_task
    x0 = task.reference if robot == "panda" else np.array(pc.PROBLEM_1.x0)
    ctl = core_controller(task, PseudoInverse(), x0)
    for y in circle_targets(task, x0, 5):
        q = ctl.step(y)
        with backend.use("python"):
            expected = task.robot.q_from_x(ctl.state.x)
        assert q.shape == (task.robot.model.nq,)
        assert np.max(np.abs(q - expected)) <= 1e-12


def test_state_round_trips_and_carries_on(panda_task, fitted):
    design = ExtendedJacobian(fitted)
    x0 = panda_task.reference
    Y = circle_targets(panda_task, x0, 20)
    ctl = core_controller(panda_task, design, x0)
    start = ctl.state
    assert start.tick == 0 and np.array_equal(start.x, x0)
    with backend.use("python"):
        h0 = fitted.value(x0)
    assert np.max(np.abs(start.anchor - h0)) <= 1e-12
    for y in Y[:10]:
        ctl.step(y)
    saved = ControllerState.loads(ctl.state.dumps())
    assert saved.tick == 10 and np.array_equal(saved.x, ctl.last_tick().x)  # a copy, through JSON exactly
    other = core_controller(panda_task, design, panda_task.reference + 0.01)
    other.restore(saved)
    assert other.state.tick == 10
    with pytest.raises(InvalidValueError, match="no tick"):
        other.last_tick()
    for y in Y[10:]:
        a, b = ctl.step(y), other.step(y)
        assert np.max(np.abs(a - b)) <= 1e-14
    assert ctl.state.tick == other.state.tick == 20
    ctl.reset(x0)
    assert ctl.state.tick == 0 and np.array_equal(ctl.state.x, x0)


def test_run_is_step_by_step(panda_task):
    x0 = panda_task.reference
    Y = circle_targets(panda_task, x0, 30)
    batch = core_controller(panda_task, Posture(), x0).run(Y)
    ctl = core_controller(panda_task, Posture(), x0)
    ticks = [ctl.tick(y) for y in Y]
    assert batch.error is None and batch.ticks == len(Y)
    assert np.max(np.abs(batch.x - np.array([t.x for t in ticks]))) <= 1e-14
    assert np.array_equal(batch.iterations, [t.iterations for t in ticks])
    for column, name in enumerate(("residual", "position_error", "orientation_error", "condition"), start=2):
        values = np.array([t[column] for t in ticks])
        assert np.allclose(getattr(batch, name), values, rtol=1e-12, atol=1e-15), name
    assert np.all(batch.seconds > 0) and np.all(batch.seconds < 1.0)


def reference_error(task: extjac.FrameTaskMap, design: Any, state: ControllerState, target: Any) -> Exception:
    """What the reference's step from ``state`` to ``target`` raises."""
    with backend.use("python"):
        ctl = Controller(task, design, OPTIONS)
        ctl.restore(state)
        with pytest.raises(Exception) as info:
            ctl.step(target)
    return info.value


def assert_unchanged(ctl: Controller, state: ControllerState, last: Any) -> None:
    now, tick = ctl.state, ctl.last_tick()
    assert now.tick == state.tick and np.array_equal(now.x, state.x) and np.array_equal(now.anchor, state.anchor)
    assert np.array_equal(tick.x, last.x) and tick[1:] == last[1:]


@pytest.mark.parametrize("bad", ["nan", "short", "long", "batch"])
def test_a_bad_target_raises_the_references_error_and_leaves_the_state(panda_task, fitted, bad):
    design = ExtendedJacobian(fitted)
    x0 = panda_task.reference
    ctl = core_controller(panda_task, design, x0)
    y = circle_targets(panda_task, x0, 1)[0]
    ctl.step(y)
    state, last = ctl.state, ctl.last_tick()
    target = {"nan": np.where(np.arange(6) == 2, np.nan, y), "short": y[:5], "long": np.append(y, 0.0),
              "batch": y[None]}[bad]
    expected = ShapeError if bad != "nan" else InvalidValueError
    with pytest.raises(expected) as info:
        ctl.step(target)
    ref = reference_error(panda_task, design, state, target)
    assert type(ref) is type(info.value) and str(ref) == str(info.value)
    assert_unchanged(ctl, state, last)


def test_a_target_beyond_reach_raises_tracking_error_and_leaves_the_state(panda_task, fitted):
    design = ExtendedJacobian(fitted)
    x0 = panda_task.reference
    ctl = core_controller(panda_task, design, x0)
    Y = circle_targets(panda_task, x0, 3)
    for y in Y:
        ctl.step(y)
    state, last = ctl.state, ctl.last_tick()
    far = Y[-1] + np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    with pytest.raises(TrackingError) as info:
        ctl.step(far)
    assert info.value.tick == 4 and info.value.tolerance == OPTIONS.tracking_tolerance
    assert_unchanged(ctl, state, last)
    ref = reference_error(panda_task, design, state, far)
    assert isinstance(ref, TrackingError) and ref.tick == 4


def test_run_returns_the_ticks_before_a_target_out_of_reach(panda_task, fitted):
    design = ExtendedJacobian(fitted)
    x0 = panda_task.reference
    Y = circle_targets(panda_task, x0, 12)
    Y[8:] += np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    ctl = core_controller(panda_task, design, x0)
    out = ctl.run(Y)
    assert out.ticks == 8 and isinstance(out.error, TrackingError) and out.error.tick == 9
    assert ctl.state.tick == 8 and np.array_equal(ctl.state.x, out.x[-1])
    ref = reference_run(panda_task, design, x0, Y)
    assert isinstance(ref.error, TrackingError) and ref.ticks == 8
    assert np.max(np.abs(out.x - ref.x)) <= X_TOL


def test_a_singular_start_raises_the_references_singularity(panda_task):
    x0 = np.zeros(panda_task.n)  # the arm stretched straight up: J loses rank
    y = panda_task.value(x0) + np.array([0.0, 0.0, -0.01, 0.0, 0.0, 0.0])
    ctl = core_controller(panda_task, PseudoInverse(), x0)
    with pytest.raises(SingularityError) as info:
        ctl.step(y)
    ref = reference_error(panda_task, PseudoInverse(), ctl.state, y)
    assert isinstance(ref, SingularityError) and ref.kind == info.value.kind == "kinematic"
    assert np.array_equal(info.value.x, x0) and info.value.limit == OPTIONS.cond_max  # x0 itself, not moved
    assert info.value.condition > OPTIONS.cond_max and ctl.state.tick == 0


def test_core_augmenter_value_is_the_python_value(panda_task, fitted):
    geometric = make_inverse("geometric", panda_task).augmenter
    rng = np.random.default_rng(7)
    X = panda_task.reference + rng.uniform(-0.2, 0.2, size=(4, panda_task.n))
    for aug in (fitted, pc.eq28_augmenter(), geometric):
        core = aug.core_augmenter()
        assert core is not None
        for x in X:
            with backend.use("python"):
                expected = aug.value(x)
            got = core.value(x)
            assert got.shape == (aug.r,)
            assert np.max(np.abs(got - expected)) <= 1e-12 * max(1.0, float(np.max(np.abs(expected))))


def test_the_condition_screen_bounds_kappa_one_from_the_factors():
    """The controller's screen (``extended_factor_bounded``): where it returns its O(n²)
    bound from the LU factors, the bound is at least κ₁ (numpy's, from the inverse) and
    proves κ₂ ≤ cond_max (κ₂ ≤ n κ₁ ≤ n · bound ≤ cond_max); elsewhere it returns κ₁ or
    κ₂ exactly, as the unscreened factorisation does. Matrices of 7 × 7 with condition
    numbers from 1 to 1e12 (σ log-spaced, random orthogonal factors)."""
    from extjac import _core

    rng = np.random.default_rng(11)
    cond_max, n, eps = 1e8, 7, float(np.finfo(float).eps)
    kinds = {"bound": 0, "exact": 0}
    for decades in range(0, 13, 2):
        for _ in range(30):
            U, _r = np.linalg.qr(rng.standard_normal((n, n)))
            V, _r = np.linalg.qr(rng.standard_normal((n, n)))
            A = (U * np.logspace(0, -decades, n)) @ V.T
            cond, bounded = _core.extended_factor_bounded(A[:6], A[6:], cond_max)
            kappa1 = np.linalg.norm(A, 1) * np.linalg.norm(np.linalg.inv(A), 1)
            kappa2 = np.linalg.cond(A)
            rel = max(1e-9, 64 * eps * kappa2)  # the inverse's and the SVD's forward errors
            if bounded:
                kinds["bound"] += 1
                assert cond >= kappa1 * (1 - rel) and n * cond <= cond_max, (cond, kappa1)
            else:
                kinds["exact"] += 1
                exact = kappa1 if n * kappa1 <= cond_max else kappa2
                assert cond == pytest.approx(exact, rel=rel), (cond, kappa1, kappa2)
    assert kinds["bound"] > 0 and kinds["exact"] > 0, kinds
