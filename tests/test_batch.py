"""Many point-to-point problems in one call (extjac.batch.regulate_many): row for row the
answers of extjac.regulation.regulate, on both backends and any number of threads."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import extjac
from extjac import backend
from extjac.augmenters.polynomial import random_polynomial_augmenter
from extjac.batch import regulate_many
from extjac.errors import InvalidValueError, ShapeError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.regulation import RegulateOptions, regulate
from extjac.status import Status

BACKENDS = ["python"] + (["core"] if backend.available() else [])


@pytest.fixture(scope="module")
def hand(panda_robot):
    return extjac.FrameTaskMap(panda_robot, "panda_hand", "log")


def _problems(robot, task, count, seed=0):
    """Starts within 0.3 rad of configurations whose placements are the targets (Newton's
    basin: every problem converges in a few steps, so the answers compare exactly)."""
    rng = np.random.default_rng(seed)
    goals = robot.x_reference + rng.uniform(-0.5, 0.5, (count, robot.nx))
    return goals + rng.uniform(-0.3, 0.3, goals.shape), task.value(goals), goals


@pytest.mark.parametrize("which", BACKENDS)
@pytest.mark.parametrize("method", ["pinv", "polynomial"])
def test_rows_are_the_answers_of_regulate(panda_robot, hand, which, method):
    polynomial = random_polynomial_augmenter(7, 2, seed=3, scale=0.1)
    inverse = PseudoInverse() if method == "pinv" else ExtendedJacobian(polynomial)
    X0, Y, _ = _problems(panda_robot, hand, 40)
    with backend.use(which):
        batch = regulate_many(hand, inverse, X0, Y, RegulateOptions(tolerance=1e-9))
        rows = [regulate(hand, inverse, X0[i], Y[i], RegulateOptions(tolerance=1e-9)) for i in range(len(X0))]
    assert len(batch) == 40 and batch.x.shape == (40, 7)
    assert list(batch.status) == [r.status for r in rows]
    assert np.array_equal(batch.iterations, [r.iterations for r in rows])
    assert np.allclose(batch.x, [r.x for r in rows], rtol=0, atol=1e-12)
    assert np.allclose(batch.position_error, [r.position_error for r in rows], rtol=0, atol=1e-15)
    one = batch[7]
    assert one.status is rows[7].status and np.array_equal(one.x, batch.x[7])


def test_the_answers_reach_their_targets_checked_by_pinocchio(panda_robot, hand):
    X0, Y, _ = _problems(panda_robot, hand, 30, seed=1)
    batch = regulate_many(hand, PseudoInverse(), X0, Y, RegulateOptions(tolerance=1e-9))
    assert batch.success.all()
    data, fid = panda_robot.model.createData(), hand.frame_id
    for x, y in zip(batch.x, Y, strict=True):
        pin.framesForwardKinematics(panda_robot.model, data, panda_robot.q_from_x(x))
        M = data.oMf[fid]
        assert np.linalg.norm(M.translation - y[:3]) <= 1e-9
        assert np.linalg.norm(pin.log3(pin.exp3(y[3:]).T @ M.rotation)) <= 1e-9


@pytest.mark.skipif(not backend.available(), reason="needs the compiled core")
@pytest.mark.parametrize("threads", [2, 3, 0])
def test_threads_change_nothing(panda_robot, hand, threads):
    X0, Y, _ = _problems(panda_robot, hand, 200, seed=2)
    inverse = ExtendedJacobian(random_polynomial_augmenter(7, 2, seed=5, scale=0.1))
    one = regulate_many(hand, inverse, X0, Y, threads=1)
    many = regulate_many(hand, inverse, X0, Y, threads=threads)
    assert one.status == many.status and np.array_equal(one.x, many.x)


def test_one_start_or_one_target_is_shared(panda_robot, hand):
    X0, Y, _ = _problems(panda_robot, hand, 5, seed=4)
    shared_target = regulate_many(hand, PseudoInverse(), X0, Y[0])
    assert len(shared_target) == 5
    assert np.allclose(shared_target.x[2], regulate(hand, PseudoInverse(), X0[2], Y[0]).x, atol=1e-12)
    shared_start = regulate_many(hand, PseudoInverse(), X0[0], Y)
    assert np.allclose(shared_start.x[3], regulate(hand, PseudoInverse(), X0[0], Y[3]).x, atol=1e-12)


@pytest.mark.parametrize("which", BACKENDS)
def test_limits_are_reported_per_row(panda_robot, hand, which):
    """A target reached only beyond a joint limit: OUTSIDE_LIMITS with the violation, as regulate says."""
    goal = panda_robot.x_reference.copy()
    goal[3] = panda_robot.upper_limits[3] + 0.2  # joint 4 past its upper limit
    X0 = np.array([goal + 0.05, panda_robot.x_reference + 0.01])
    Y = hand.value(np.array([goal, panda_robot.x_reference]))
    with backend.use(which):
        batch = regulate_many(hand, PseudoInverse(), X0, Y)
        expected = regulate(hand, PseudoInverse(), X0[0], Y[0])
    assert batch.status[0] is Status.OUTSIDE_LIMITS is expected.status
    assert batch.limit_violation[0] == expected.limit_violation
    assert batch.status[1] is Status.CONVERGED and batch.limit_violation[1] is None


@pytest.mark.parametrize(
    "change, error, fragment",
    [
        ({"x0": np.zeros((3, 7)), "targets": np.zeros((2, 6))}, ShapeError, "targets"),
        ({"x0": np.zeros((3, 6))}, ShapeError, "x0"),
        ({"threads": -1}, InvalidValueError, r"threads must be an integer in \[0, 256\]"),
        ({"threads": 1.5}, InvalidValueError, "threads"),
        ({"tolerance": 0.0}, InvalidValueError, "tolerance"),
        ({"limits": "soft"}, InvalidValueError, "limits must be"),
        ({"targets": np.full((3, 6), 1e9)}, InvalidValueError, "task values must lie within"),
    ],
)
def test_bad_batches_are_named(panda_robot, hand, change, error, fragment):
    args = {"x0": np.tile(panda_robot.x_reference, (3, 1)), "targets": np.tile(hand.value(panda_robot.x_reference),
                                                                             (3, 1))}
    args.update(change)
    x0, targets, threads = args.pop("x0"), args.pop("targets"), args.pop("threads", 1)
    with pytest.raises(error, match=fragment):
        regulate_many(hand, PseudoInverse(), x0, targets, RegulateOptions(**args), threads=threads)
