"""The fixed-rate controller on a real Panda: repeatability at 1 kHz, tracking, the posture
baseline, save and restore, bad input, velocity limits and time scaling."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from extjac.bench.run import fitted_panda_map
from extjac.controller import Controller, ControllerOptions, ControllerState, Posture
from extjac.controller.loop import run_loop
from extjac.errors import InvalidValueError, TrackingError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.paths import CirclePath
from extjac.status import Status
from extjac.task_maps import FrameTaskMap

RATE = 1000.0


@pytest.fixture(scope="module")
def task(panda_robot):
    return FrameTaskMap(panda_robot, "panda_hand", "zxz")


@pytest.fixture(scope="module")
def fitted(panda_robot):
    return ExtendedJacobian(fitted_panda_map(panda_robot, points=1 << 12)[0])


def _circle(task, radius, period=1.0):
    return CirclePath(task.value(task.reference), radius, period, (0.0, 0.0, 1.0))


def _tool_position(robot, q, frame="panda_hand"):
    """The frame's position by Pinocchio directly, independently of the task map."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.model.getFrameId(frame)].translation.copy()


@pytest.mark.parametrize("options", [dict(rate=0.0), dict(rate=-5.0), dict(rate=float("nan")), dict(rate=2e6),
                                     dict(tolerance=0.0), dict(max_iterations=0), dict(limits="clamp"),
                                     dict(tracking_tolerance=1e-13)])
def test_options_refuse_bad_settings(options):
    with pytest.raises(InvalidValueError):
        ControllerOptions(**options)


def test_fitted_design_comes_back_after_every_loop_and_tracks(task, fitted):
    """10 loops of a 5 cm circle at 1 kHz: the fitted design returns to the start to 1e-9 rad
    after each loop, and the tool stays on the circle (checked by Pinocchio directly)."""
    ctl = Controller(task, fitted, ControllerOptions(rate=RATE), task.reference)
    result = run_loop(ctl, _circle(task, 0.05), 10)
    assert result.status is Status.COMPLETED and result.drift.shape == (10,)
    assert np.max(result.drift) <= 1e-9
    assert result.max_position_error <= 1e-6 and result.max_orientation_error <= 1e-6
    ticks = np.arange(0, 10_001, 125)
    targets = _circle(task, 0.05).sample(ticks / RATE)[0][:, :3]
    tool = np.array([_tool_position(task.robot, task.robot.q_from_x(x)) for x in result.x[ticks]])
    assert np.max(np.linalg.norm(tool - targets, axis=1)) <= 1e-6
    # and that is a horizontal circle of diameter 0.1 m
    assert np.ptp(tool[:, 2]) <= 1e-6
    assert np.max(np.linalg.norm(tool[:, None, :] - tool[None, :, :], axis=2)) == pytest.approx(0.1, abs=1e-6)
    assert result.time[-1] == pytest.approx(10.0) and result.x.shape == (10_001, 7)


def test_pinv_drifts_and_posture_comes_back(task):
    pinv = run_loop(Controller(task, PseudoInverse(), ControllerOptions(rate=RATE), task.reference),
                    _circle(task, 0.05), 3)
    posture = run_loop(Controller(task, Posture(), ControllerOptions(rate=RATE), task.reference),
                       _circle(task, 0.05), 3)
    assert pinv.status is Status.COMPLETED and np.all(np.diff(pinv.drift) > 0) and pinv.drift[0] > 1e-3
    assert posture.status is Status.COMPLETED and np.max(posture.drift) <= 1e-9


def test_velocity_norm_is_the_odes_integral_on_the_same_path(task, fitted):
    """A repeatable design's joints are a function of the target alone, so the controller's
    Σ‖Δx‖²/Δt and the ODE's ∫‖ẋ‖² dt (``repeat``, the integrator) measure the same path:
    they agree to the Riemann sum's O(Δt²)."""
    from extjac.cyclic import RepeatOptions, repeat

    path = _circle(task, 0.05)
    discrete = run_loop(Controller(task, fitted, ControllerOptions(rate=RATE), task.reference), path, 1)
    ode = repeat(task, fitted, task.reference, path, 1, RepeatOptions(samples_per_cycle=50))
    assert discrete.velocity_norm == pytest.approx(ode.velocity_norm, rel=1e-4)


def test_each_tick_solves_its_system_to_the_tolerance(task, fitted):
    ctl = Controller(task, fitted, ControllerOptions(rate=RATE), task.reference)
    h0 = fitted.augmenter.value(task.reference)
    Y, _ = _circle(task, 0.05).sample(np.arange(1, 201) / RATE)
    for y in Y:
        tick = ctl.tick(y)
        assert tick.residual <= 1e-12 and 1 <= tick.iterations <= 5
    assert np.max(np.abs(fitted.augmenter.value(tick.x) - h0)) <= 1e-12
    assert np.max(np.abs(task.error(tick.x, Y[-1]))) <= 1e-12


def test_posture_tick_ends_where_the_pull_is_normal_to_the_fibre(task):
    """With gain 1 the tick's answer minimises ‖x − x0‖ on the target's fibre to first order:
    x − x0 lies in the row space of J(x)."""
    ctl = Controller(task, Posture(), ControllerOptions(rate=RATE), task.reference)
    Y, _ = _circle(task, 0.05).sample(np.arange(1, 101) / RATE)
    for y in Y:
        x = ctl.tick(y).x
    J = task.jacobian(x)
    coeffs, *_ = np.linalg.lstsq(J.T, x - task.reference, rcond=None)
    assert np.linalg.norm(J.T @ coeffs - (x - task.reference)) <= 1e-10


def test_state_saved_and_restored_carries_on_the_same_loop(task, fitted):
    Y, _ = _circle(task, 0.05).sample(np.arange(1, 1001) / RATE)
    whole = Controller(task, fitted, ControllerOptions(rate=RATE), task.reference).run(Y)
    first = Controller(task, fitted, ControllerOptions(rate=RATE), task.reference)
    first.run(Y[:400])
    saved = first.state.dumps()
    again = Controller(task, fitted, ControllerOptions(rate=RATE))  # a new process: another start
    again.restore(ControllerState.loads(saved))
    assert again.state.tick == 400
    rest = again.run(Y[400:])
    assert rest.error is None and np.max(np.abs(rest.x - whole.x[400:])) <= 1e-12
    assert ControllerState.loads(saved).owner == "panda/panda_hand/extended"
    with pytest.raises(InvalidValueError, match="belongs to panda/panda_hand/extended"):
        Controller(task, PseudoInverse()).restore(ControllerState.loads(saved))
    anonymous = ControllerState.loads(saved)._replace(owner="")  # a state of unknown owner: its sizes are checked
    with pytest.raises(InvalidValueError, match="anchor"):
        Controller(task, PseudoInverse()).restore(anonymous)


@pytest.mark.parametrize("bad", [np.full(6, np.nan), np.zeros(5), "far"])
def test_bad_or_unreachable_targets_are_refused_and_the_state_kept(task, fitted, bad):
    ctl = Controller(task, fitted, ControllerOptions(rate=RATE), task.reference)
    y0 = task.value(task.reference)
    ctl.step(y0)
    before = ctl.state
    target = y0 + np.array([1.5, 0, 0, 0, 0, 0]) if isinstance(bad, str) else bad
    with pytest.raises(TrackingError if isinstance(bad, str) else ValueError):  # InvalidValueError, ShapeError
        ctl.step(target)
    after = ctl.state
    assert after.tick == before.tick == 1 and np.array_equal(after.x, before.x) and np.all(np.isfinite(after.x))


def test_a_run_ends_at_the_first_target_beyond_reach(task, fitted):
    y0 = task.value(task.reference)
    Y = np.vstack([y0, y0, y0 + np.array([1.5, 0, 0, 0, 0, 0]), y0])
    run = Controller(task, fitted, ControllerOptions(rate=RATE), task.reference).run(Y)
    assert run.ticks == 2 and isinstance(run.error, TrackingError) and run.error.tick == 3


def test_too_fast_a_loop_is_a_limits_status_naming_the_joint(task, fitted):
    """A 15 cm circle in 1 s asks the Panda's joint 2 for more than its 2.175 rad/s."""
    result = run_loop(Controller(task, fitted, ControllerOptions(rate=RATE), task.reference),
                      _circle(task, 0.15), 1)
    assert result.status is Status.OUTSIDE_LIMITS and result.speed is not None
    # the measurement that motivated the limits: the 15 cm loop at 1 s asks 1.45x the limits
    assert result.speed.joint == "panda_joint2" and result.speed.limit == 2.175  # the URDF's
    assert result.speed.factor == pytest.approx(1.45, abs=0.02) and result.speed.joint in str(result.message)
    assert result.to_dict()["velocity_violation"]["factor"] == pytest.approx(result.speed.factor)


def test_time_scaling_keeps_the_path_and_the_speeds_within_limits(task, fitted):
    opts = ControllerOptions(rate=RATE, limits="scale")
    result = run_loop(Controller(task, fitted, opts, task.reference), _circle(task, 0.15), 2)
    assert result.status is Status.COMPLETED and result.speed is None
    speeds = np.abs(np.diff(result.x, axis=0)) * RATE
    assert np.all(speeds <= task.robot.velocity_limits * (1 + 1e-9))
    assert all(d > 1.05 for d in result.loop_durations) and np.max(result.drift) <= 1e-9
    assert result.max_position_error <= 1e-6 and "slowed down" in result.message


def test_a_loop_needs_a_closed_path(task):
    from extjac.paths import ConstantTarget

    ctl = Controller(task, PseudoInverse(), ControllerOptions(rate=RATE), task.reference)
    with pytest.raises(InvalidValueError, match="closed path"):
        run_loop(ctl, ConstantTarget(task.value(task.reference)), 1)


def test_velocity_qp_keeps_the_speeds_and_the_leaf_and_says_it_fell_behind(panda_robot, fitted):
    """A 12 cm circle in 1 s is 1.13x too fast for the Panda: with limits 'qp' every joint
    stays within its velocity limit, the extended design stays on its leaf h = h(x0) at
    every tick (the rows are equalities), and the run says how far behind it fell."""
    task = FrameTaskMap(panda_robot, "panda_hand", "log")  # zxz is near its gimbal lock on this circle
    x0 = task.reference
    path = CirclePath(task.value(x0), 0.12, 1.0, (0.0, 0.0, 1.0))
    result = run_loop(Controller(task, fitted, ControllerOptions(rate=RATE, limits="qp"), x0), path, 1)
    speeds = np.abs(np.diff(result.x, axis=0)) * RATE
    assert np.all(speeds <= task.robot.velocity_limits * (1 + 1e-9)) and result.speed is None
    h = fitted.augmenter.value(result.x)
    assert np.max(np.abs(h - h[0])) <= 1e-10
    assert result.status is Status.NOT_CONVERGED and "held the arm back" in result.message
    assert result.max_position_error > 1e-3


def test_velocity_qp_changes_nothing_on_a_loop_within_the_limits(task, fitted):
    plain = run_loop(Controller(task, fitted, ControllerOptions(rate=RATE), task.reference), _circle(task, 0.05), 1)
    qp = run_loop(Controller(task, fitted, ControllerOptions(rate=RATE, limits="qp"), task.reference),
                  _circle(task, 0.05), 1)
    assert qp.status is Status.COMPLETED and np.max(np.abs(qp.x - plain.x)) <= 1e-12


def test_velocity_qp_refuses_the_posture_baseline(task):
    with pytest.raises(InvalidValueError, match="posture"):
        Controller(task, Posture(), ControllerOptions(rate=RATE, limits="qp"))


@pytest.mark.parametrize("rate, period, cycles", [(1.0, 1.0, 1), (1000.0, 1e-3, 1), (1e6, 10.0, 1)])
def test_a_loop_of_too_few_or_too_many_ticks_is_refused(task, rate, period, cycles):
    ctl = Controller(task, PseudoInverse(), ControllerOptions(rate=rate), task.reference)
    with pytest.raises(InvalidValueError, match="ticks"):
        run_loop(ctl, _circle(task, 0.05, period), cycles)


def test_a_run_past_its_deadline_ends_with_timeout(task):
    import time

    ctl = Controller(task, PseudoInverse(), ControllerOptions(rate=RATE), task.reference)
    result = run_loop(ctl, _circle(task, 0.05), 2, deadline=time.monotonic())
    assert result.status is Status.TIMEOUT and result.drift.size == 0 and "time budget" in result.message


def test_tick_applies_the_velocity_qp_too(task, fitted):
    """tick() is step(): with limits 'qp' a target too far for the joints' speeds in one tick
    is approached by the QP's share, within the velocity limits, on the leaf."""
    ctl = Controller(task, fitted, ControllerOptions(rate=RATE, limits="qp"), task.reference)
    y = task.value(task.reference) + np.array([0.01, 0, 0, 0, 0, 0])  # 1 cm in 1 ms: 10 m/s
    tick = ctl.tick(y)
    speeds = np.abs(tick.x - task.reference) * RATE
    assert np.all(speeds <= task.robot.velocity_limits * (1 + 1e-9))
    assert 0 < np.linalg.norm(task.value(tick.x)[:3] - task.value(task.reference)[:3]) < 0.01
    h0 = fitted.augmenter.value(task.reference)
    assert np.max(np.abs(fitted.augmenter.value(tick.x) - h0)) <= 1e-10 and ctl.state.tick == 1


def test_restore_refuses_what_is_not_a_state(task):
    ctl = Controller(task, PseudoInverse())
    with pytest.raises(InvalidValueError, match="ControllerState"):
        ctl.restore("garbage")
    with pytest.raises(InvalidValueError, match="tick"):
        ctl.restore(ControllerState(task.reference, np.zeros(0), -5))
    for text in ("[" * 100_000, '{"x": ["1"], "anchor": [], "tick": 0}', "{}", "null"):
        with pytest.raises(InvalidValueError):
            ControllerState.loads(text)


def test_a_loop_that_leaves_the_position_limits_names_the_joint_and_the_time(task):
    """The pseudo-inverse drifts on a 15 cm loop until panda_joint7 passes its upper limit:
    time scaling cannot help a path that leaves the position limits."""
    opts = ControllerOptions(rate=RATE, limits="scale")
    result = run_loop(Controller(task, PseudoInverse(), opts, task.reference), _circle(task, 0.15), 10)
    assert result.status is Status.OUTSIDE_LIMITS and result.position is not None
    upper = task.robot.joint_limits.v_upper[result.position.coordinate]
    assert result.position.value > upper and "position limits at t =" in result.message
