"""Null-space forms ω: closed form vs Pinocchio, normalisation, dependence, errors."""

from __future__ import annotations

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.codistribution import FunctionCodistribution, TaskCodistribution
from extjac.errors import CodistributionError


@pytest.fixture(scope="module")
def pin_omega(polycrank_task):
    return TaskCodistribution(polycrank_task, leaf=(3,))


@pytest.fixture(scope="module")
def points_in_d():
    D = pc.region_d()
    return D.lower + D.widths * np.random.default_rng(2012).uniform(size=(1000, 7))


def test_closed_form_and_pinocchio_omega_agree(pin_omega, points_in_d):
    """Near the faces of D, |omega| reaches ~10^3 (1/sin of 1e-3): there the agreement
    is relative to |omega|; where |omega| <= 10 it is absolute."""
    w_pin = pin_omega.value(points_in_d)
    assert w_pin.shape == (1000, 1, 7)
    w = pc.omega(points_in_d)
    scale = np.maximum(1.0, np.linalg.norm(w, axis=1))
    diff = np.max(np.abs(w_pin[:, 0] - w), axis=1)
    assert np.max(diff / scale) <= 1e-10
    moderate = scale <= 10
    assert moderate.sum() > 500 and np.max(diff[moderate]) <= 1e-10
    assert np.max(np.abs(pc.codistribution().value(points_in_d)[:, 0] - pc.omega(points_in_d))) == 0


def test_default_leaf_for_polycrank_is_x4(polycrank_task):
    assert TaskCodistribution(polycrank_task).leaf == (3,)


def test_omega_annihilates_j_and_is_chart_independent(polycrank_robot, points_in_d):
    for chart in ("zxz", "zyx", "xyz"):
        task = extjac.FrameTaskMap(polycrank_robot, "tool", chart)
        w = TaskCodistribution(task, leaf=(3,)).value(points_in_d[:50])
        assert np.allclose(w[:, 0], pc.omega(points_in_d[:50]), rtol=1e-10, atol=1e-10)


def test_redundancy_four_on_panda(panda_robot):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    codist = TaskCodistribution(task)
    assert codist.r == 4 and len(codist.leaf) == 4
    X = np.random.default_rng(0).uniform(panda_robot.lower_limits, panda_robot.upper_limits, size=(30, 7))
    W = codist.value(X)
    J = task.jacobian(X)
    assert np.max(np.abs(np.einsum("nij,nrj->nri", J, W))) <= 1e-10 * np.max(np.abs(W))
    assert np.allclose(W[:, :, list(codist.leaf)], np.eye(4))


def test_leaf_determinant(pin_omega):
    x = np.array(pc.PROBLEM_1.x0)
    w = pc.omega(x)
    assert np.isclose(pin_omega.leaf_determinant(x)[0], 1 / np.linalg.norm(w))
    near = x.copy()
    near[4] = np.pi - 1e-7
    assert pin_omega.leaf_determinant(near)[0] < 1e-6


def test_dependence_detection(pin_omega):
    D = pc.region_d()
    assert pin_omega.depends_on(D.lower, D.upper).tolist() == [True] * 5 + [False] * 2
    assert pc.codistribution().depends_on(D.lower, D.upper).tolist() == [True] * 5 + [False] * 2


def test_bad_leaf_coordinates(polycrank_task, panda_robot):
    with pytest.raises(CodistributionError, match="need 1 distinct leaf coordinate"):
        TaskCodistribution(polycrank_task, leaf=(3, 4))
    with pytest.raises(CodistributionError, match=r"in 0..6 \(0-based\), got \[7\]"):
        TaskCodistribution(polycrank_task, leaf=(7,))
    with pytest.raises(CodistributionError, match="no redundancy"):
        TaskCodistribution(extjac.FrameTaskMap(extjac.load_robot("ur5"), "tool0"))
    with pytest.raises(CodistributionError, match="distinct"):
        FunctionCodistribution(pc.omega, 7, 2, (3, 3))


def test_leaf_where_omega_vanishes_is_an_error(polycrank_task):
    """x3 is not a valid leaf coordinate: the null space has no x3 component."""
    codist = TaskCodistribution(polycrank_task, leaf=(2,))
    message = r"cannot be normalised on leaf coordinate\(s\) \['x3'\] at x = \[0.8"
    with pytest.raises(CodistributionError, match=message):
        codist.value(pc.PROBLEM_1.x0)
    assert codist.leaf_determinant(pc.PROBLEM_1.x0)[0] < 1e-9


def test_unchecked_evaluation_is_not_finite_where_the_check_refuses():
    cod = pc.codistribution()
    x = np.array([pc.PROBLEM_1.x0, pc.PROBLEM_1.x0])
    x[1, 4] = 0.0  # the closed form divides by sin(x5)
    w = cod.evaluate_unchecked(x)
    assert w.shape == (2, 1, 7)
    assert np.all(np.isfinite(w[0])) and not np.all(np.isfinite(w[1]))
    assert np.array_equal(cod.check(x[:1], w[:1]), w[:1])
    with pytest.raises(CodistributionError, match="x4"):
        cod.check(x, w)


def test_unchecked_jacobian_is_the_public_one_on_validated_points(pin_omega, points_in_d):
    X = points_in_d[:4]
    assert np.array_equal(pin_omega.jacobian_unchecked(X), pin_omega.jacobian(X))
    assert np.array_equal(pc.codistribution().jacobian_unchecked(X), pc.codistribution().jacobian(X))


def test_closed_form_at_a_singular_configuration_is_an_error():
    x = np.array(pc.PROBLEM_1.x0)
    x[4] = 0.0
    with pytest.raises(CodistributionError, match="x4"):
        pc.codistribution().value(x)


def test_leaf_sweep_of_eq26_equals_omega_with_the_leaf_coordinate_set():
    """The closed form's sweep precomputes the sines that do not involve x4."""
    cod = pc.codistribution()
    rng = np.random.default_rng(12)
    points = rng.uniform(-3, 3, size=(30, 7))
    sweep = cod.leaf_sweep(points, pc.LEAF_COORDINATE)
    for _ in range(3):
        z = rng.uniform(-3, 3, size=30)
        moved = points.copy()
        moved[:, pc.LEAF_COORDINATE] = z
        assert np.allclose(sweep(z), pc.omega(moved), rtol=1e-13, atol=1e-13)
    other = cod.leaf_sweep(points, 2)  # any other coordinate: the generic sweep
    moved = points.copy()
    moved[:, 2] = 0.5
    assert np.allclose(other(np.full(30, 0.5)), pc.omega(moved), rtol=1e-13, atol=1e-13)


def test_default_leaf_sweep_through_pinocchio(polycrank_task):
    cod = TaskCodistribution(polycrank_task, leaf=(3,))
    points = pc.PROBLEM_1.x0 + np.random.default_rng(2).uniform(-0.2, 0.2, size=(5, 7))
    z = points[:, 3] + 0.1
    moved = points.copy()
    moved[:, 3] = z
    assert np.allclose(cod.leaf_sweep(points, 3)(z), cod.value(moved)[:, 0], atol=1e-12)


# ------------------------------------------------------------------ leaf choice over a region


def test_leaf_determinants_of_all_choices_square_sum_to_one(panda_robot):
    """d_L = |det J_O| / sqrt(det J Jᵀ) is the leaf |det| of an orthonormal null basis,
    and by Cauchy–Binet the squares over all choices of L sum to 1."""
    import itertools

    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")  # r = 4
    x = np.random.default_rng(5).uniform(panda_robot.lower_limits + 0.2, panda_robot.upper_limits - 0.2)
    J = task.spatial_jacobian(x)
    total = 0.0
    for leaf in itertools.combinations(range(7), 4):
        others = [j for j in range(7) if j not in leaf]
        formula = abs(np.linalg.det(J[:, others])) / np.sqrt(np.linalg.det(J @ J.T))
        assert np.isclose(TaskCodistribution(task, leaf=leaf).leaf_determinant(x)[0], formula, rtol=1e-9, atol=1e-14)
        total += formula**2
    assert np.isclose(total, 1.0, rtol=1e-12)
