"""ExtendedJacobianTask: an extjac augmenting map as a pink task.

Its Jacobian against central differences of its error along pink's tangent directions
(on the Panda, on POLYCRANK whose joint map is not the identity, and on a Kinova whose
unbounded joints are stored as (cos, sin)); then pink's own loop on the Panda, a 5 cm
horizontal circle of the hand a second at 1 kHz with its orientation held, where
FrameTask + ExtendedJacobianTask brings q back to its start after every loop.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

pink = pytest.importorskip("pink")

import pinocchio as pin  # noqa: E402
from pink.exceptions import TargetNotSet  # noqa: E402
from pink.tasks import FrameTask, PostureTask  # noqa: E402

import extjac  # noqa: E402
from extjac.augmenters.monomials import MonomialBasis  # noqa: E402
from extjac.augmenters.polynomial import PolynomialAugmenter  # noqa: E402
from extjac.bench.run import fitted_panda_map  # noqa: E402
from extjac.errors import AugmenterError, ExtjacError, InvalidValueError, ShapeError  # noqa: E402
from extjac.integrations.pink_task import ExtendedJacobianTask, TargetNotSetError  # noqa: E402
from extjac.task_maps import FrameTaskMap  # noqa: E402

RATE = 1000.0  # ticks a second
PERIOD = 1.0  # s a loop
RADIUS = 0.05  # m
LOOPS = 10


@pytest.fixture(scope="module")
def panda():
    return extjac.load_robot("panda", tip="panda_hand")


@pytest.fixture(scope="module")
def fitted(panda):
    return fitted_panda_map(panda, points=1 << 12)[0]


def _configuration(robot, q):
    return pink.Configuration(robot.model, robot.model.createData(), q)


def _central_differences(task, robot, q: np.ndarray, step: float) -> np.ndarray:
    """∂e/∂v column by column: (e(q ⊕ s eᵢ) − e(q ⊕ −s eᵢ)) / 2s, in pink's tangent space."""
    columns = []
    for i in range(robot.model.nv):
        dv = np.zeros(robot.model.nv)
        dv[i] = step
        plus = task.compute_error(_configuration(robot, pin.integrate(robot.model, q, dv)))
        minus = task.compute_error(_configuration(robot, pin.integrate(robot.model, q, -dv)))
        columns.append((plus - minus) / (2 * step))
    return np.stack(columns, axis=1)


def _check_jacobian(task, robot, X: np.ndarray, atol: float) -> None:
    for x in X:
        q = robot.q_from_x(x)
        J = task.compute_jacobian(_configuration(robot, q))
        assert J.shape == (task.augmenter.r, robot.model.nv)
        np.testing.assert_allclose(J, _central_differences(task, robot, q, 1e-6), rtol=0, atol=atol)


def test_jacobian_matches_central_differences_on_the_panda(panda, fitted):
    lower, upper = fitted.fitted_region
    X = np.random.default_rng(7).uniform(lower, upper, size=(8, panda.nx))
    task = ExtendedJacobianTask(fitted, panda)
    task.set_target(np.zeros(1))
    # h is quadratic, so central differences are exact but for round-off ~ eps |h| / step
    _check_jacobian(task, panda, X, atol=1e-8)


def test_jacobian_carries_the_joint_map(polycrank_robot):
    from extjac import polycrank

    eq28 = polycrank.eq28_augmenter()
    task = ExtendedJacobianTask(eq28, polycrank_robot)
    task.set_target(np.zeros(1))
    X = np.random.default_rng(8).uniform(-0.5, 0.5, size=(6, 7)) + polycrank.PROBLEM_1.x0
    # round-off ~ eps × (the size of h's terms, ~10) / step
    _check_jacobian(task, polycrank_robot, X, atol=5e-8)
    x = X[0]
    J = task.compute_jacobian(_configuration(polycrank_robot, polycrank_robot.q_from_x(x)))
    assert not np.allclose(J, eq28.differential(x), atol=1e-3)  # ∂x/∂v = T ≠ I here


def test_jacobian_through_cos_sin_joints():
    kinova = extjac.load_robot("kinova")
    basis = MonomialBasis.full(kinova.nx, 2)
    F = np.random.default_rng(9).normal(size=(2, len(basis)))
    task = ExtendedJacobianTask(PolynomialAugmenter(basis, F), kinova, cost=[1.0, 0.5])
    task.set_target(np.zeros(2))
    X = np.random.default_rng(10).uniform(-2.5, 2.5, size=(6, kinova.nx))
    X = np.clip(X, kinova.lower_limits + 0.1, kinova.upper_limits - 0.1)
    _check_jacobian(task, kinova, X, atol=5e-8)  # |h| ≲ 25: round-off ≲ 1e-8


def _loop(robot, second, solves: int, loops: int) -> tuple[np.ndarray, float]:
    """pink's loop: FrameTask (costs 1) on the hand's circle, ``second`` beside it, ``solves``
    solve_ik a tick; (‖q(kT) − q(0)‖ for k = 1..loops, the largest pose error after a tick)."""
    q0 = robot.q_from_x(FrameTaskMap(robot, "panda_hand", "zxz").reference)
    configuration = _configuration(robot, q0)
    frame = FrameTask("panda_hand", position_cost=1.0, orientation_cost=1.0)
    frame.set_target_from_configuration(configuration)
    start = frame.transform_target_to_world.copy()
    second.set_target_from_configuration(configuration)
    dt, ticks = 1.0 / RATE, round(PERIOD * RATE)
    drift, pose_error = [], 0.0
    for k in range(1, loops * ticks + 1):
        phi = 2 * np.pi * k * dt / PERIOD
        offset = RADIUS * np.array([np.cos(phi) - 1, np.sin(phi), 0.0])
        frame.set_target(pin.SE3(start.rotation, start.translation + offset))
        for _ in range(solves):
            velocity = pink.solve_ik(configuration, [frame, second], dt, solver="daqp")
            configuration.integrate_inplace(velocity, dt)
        pose_error = max(pose_error, float(np.linalg.norm(frame.compute_error(configuration))))
        if k % ticks == 0:
            drift.append(float(np.linalg.norm(configuration.q - q0)))
    return np.array(drift), pose_error


@pytest.fixture(scope="module")
def extjac_loops(panda, fitted):
    return _loop(panda, ExtendedJacobianTask(fitted, panda, cost=1.0), solves=2, loops=LOOPS)


def test_two_solves_a_tick_come_back_after_every_loop(extjac_loops):
    drift, pose_error = extjac_loops
    print(f"ExtendedJacobianTask, 2 solves a tick: drift {drift.max():.2e} rad, pose error {pose_error:.1e}")
    assert drift.shape == (LOOPS,)
    assert np.all(drift <= 1e-8)
    # [J_frame; Dh] is square: two Newton iterations a tick reach the pose to round-off
    assert pose_error <= 1e-10


def test_one_solve_a_tick_leaves_a_steady_lag(panda, fitted):
    """One linearisation a tick: the loop's end shows its O(‖Δv‖²) residual, the same
    after every loop (no drift accumulates)."""
    drift, pose_error = _loop(panda, ExtendedJacobianTask(fitted, panda), solves=1, loops=2)
    print(f"ExtendedJacobianTask, 1 solve a tick: drift {drift} rad, pose error {pose_error:.1e}")
    assert np.all((drift > 1e-8) & (drift <= 1e-6))
    assert abs(drift[1] - drift[0]) <= 1e-2 * drift[0]


def test_the_posture_task_trades_the_pose_for_the_posture(panda, extjac_loops):
    """pink's PostureTask in its place: its null-space pull (gain 1) brings q back too, but
    as a cost beside the frame's it moves the hand off its target by O(cost² ‖q − q0‖),
    where the extended Jacobian rows leave the pose exact."""
    drift, pose_error = _loop(panda, PostureTask(cost=1e-3), solves=2, loops=LOOPS)
    print(f"PostureTask(cost=1e-3), 2 solves a tick: drift {drift.max():.2e} rad, pose error {pose_error:.1e}")
    assert pose_error > 1e-8
    assert pose_error > 1e3 * extjac_loops[1]


def test_a_task_without_a_target_says_so(panda, fitted):
    task = ExtendedJacobianTask(fitted, panda)
    configuration = _configuration(panda, panda.x_reference)
    for ask in (task.compute_error, task.compute_jacobian):
        with pytest.raises(TargetNotSetError, match="set_target_from_configuration") as info:
            ask(configuration)
        assert isinstance(info.value, TargetNotSet) and isinstance(info.value, ExtjacError)


def test_the_target_is_h_at_the_configuration(panda, fitted):
    task = ExtendedJacobianTask(fitted, panda)
    configuration = _configuration(panda, panda.x_reference)
    task.set_target_from_configuration(configuration)
    assert np.allclose(task.compute_error(configuration), 0.0, atol=1e-14)
    task.set_target(task.target + 0.25)
    np.testing.assert_allclose(task.compute_error(configuration), [-0.25], atol=1e-14)
    with pytest.raises(ShapeError, match="target"):
        task.set_target([0.0, 1.0])


def test_what_cannot_be_mapped_is_refused(panda, fitted, polycrank_robot):
    from extjac import polycrank

    task = ExtendedJacobianTask(fitted, panda)
    task.set_target(np.zeros(1))
    other = _configuration(polycrank_robot, polycrank_robot.q_reference)  # nq = nv = 7 too
    with pytest.raises(InvalidValueError, match="cannot be mapped to robot 'panda'") as info:
        task.compute_error(other)
    assert "\n" not in str(info.value)
    with pytest.raises(InvalidValueError, match="n = 7 joints cannot serve"):
        ExtendedJacobianTask(fitted, extjac.load_robot("panda"))  # fingers unlocked: n = 9
    with pytest.raises(AugmenterError, match="made for robot 'polycrank'"):
        ExtendedJacobianTask(polycrank.eq28_augmenter(), panda)
    with pytest.raises(InvalidValueError, match="must be an extjac Augmenter"):
        ExtendedJacobianTask(extjac.ExtendedJacobian(fitted), panda)


@pytest.mark.parametrize("settings,error", [
    ({"cost": -1.0}, InvalidValueError), ({"cost": [1.0, 2.0]}, ShapeError), ({"cost": "high"}, InvalidValueError),
    ({"cost": float("nan")}, InvalidValueError), ({"gain": 1.5}, InvalidValueError),
    ({"lm_damping": -1e-3}, InvalidValueError),
])
def test_bad_settings_are_refused(panda, fitted, settings, error):
    with pytest.raises(error):
        ExtendedJacobianTask(fitted, panda, **settings)


def test_an_integer_cost_weighs_like_its_float(panda, fitted):
    """pink tells a scalar cost by ``isinstance(cost, float)``: an int is stored as one."""
    task = ExtendedJacobianTask(fitted, panda, cost=2)
    task.set_target(np.zeros(1))
    configuration = _configuration(panda, panda.x_reference)
    H, _ = task.compute_qp_objective(configuration)
    J = task.compute_jacobian(configuration)
    np.testing.assert_allclose(H, 4.0 * J.T @ J, rtol=1e-14, atol=1e-14)


def test_importing_extjac_does_not_import_pink():
    probe = "import sys, extjac, extjac.integrations; print('pink' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, check=True)
    assert done.stdout.strip() == "False"
