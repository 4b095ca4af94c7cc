"""The paper's closed forms (Eq. 24, its Jacobian, Eq. 26) against Pinocchio and each other."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from extjac import polycrank as pc
from helpers import central_difference, regular_polycrank_configurations, wrap_angle

N_CONFIGS = 250


@pytest.fixture(scope="module")
def configs():
    return regular_polycrank_configurations(N_CONFIGS, seed=20120518)


def test_pinocchio_task_map_matches_eq24(polycrank_task, configs):
    closed = pc.kinematics(configs)
    # Reference: Eq. 24's angles shifted by random multiples of 2π; the angles must
    # agree with Eq. 24 modulo 2π.
    shift = 2 * np.pi * np.random.default_rng(7).integers(-2, 3, size=(len(configs), 3))
    reference = closed.copy()
    reference[:, 3:] += shift
    pin_k = polycrank_task.value(configs, reference=reference)
    assert np.max(np.abs(pin_k[:, :3] - closed[:, :3])) <= 1e-12
    assert np.max(np.abs(wrap_angle(pin_k[:, 3:] - closed[:, 3:]))) <= 1e-12
    assert np.max(np.abs(pin_k[:, 3:] - reference[:, 3:])) <= 1e-12


def test_principal_angles_describe_the_same_rotation(polycrank_task, configs):
    from scipy.spatial.transform import Rotation

    closed = pc.kinematics(configs)
    principal = polycrank_task.value(configs)  # no reference: scipy's principal values
    R_pin = Rotation.from_euler("ZXZ", principal[:, 3:]).as_matrix()
    R_eq24 = Rotation.from_euler("ZXZ", closed[:, 3:]).as_matrix()
    assert np.max(np.abs(R_pin - R_eq24)) <= 1e-12


def test_angles_follow_the_reference_branch(polycrank_task, configs):
    # With the closed form as reference the angles are the closed form's own (x3, x6, x7).
    closed = pc.kinematics(configs)
    pin_k = polycrank_task.value(configs, reference=closed)
    assert np.max(np.abs(pin_k - closed)) <= 1e-12


def test_pinocchio_jacobian_matches_closed_form(polycrank_task, configs):
    J_pin = polycrank_task.jacobian(configs, reference=pc.kinematics(configs))
    assert J_pin.shape == (N_CONFIGS, 6, 7)
    assert np.max(np.abs(J_pin - pc.jacobian(configs))) <= 1e-10


@pytest.mark.parametrize("i", range(0, N_CONFIGS, 25))
def test_jacobians_match_central_differences(polycrank_task, configs, i):
    x = configs[i]
    ref = pc.kinematics(x)
    fd_closed = central_difference(pc.kinematics, x)
    fd_pin = central_difference(lambda y: polycrank_task.value(y, reference=ref), x)
    assert np.max(np.abs(pc.jacobian(x) - fd_closed)) <= 1e-8
    assert np.max(np.abs(polycrank_task.jacobian(x, reference=ref) - fd_pin)) <= 1e-8


def test_omega_annihilates_the_jacobian(configs):
    residual = np.einsum("nij,nj->ni", pc.jacobian(configs), pc.omega(configs))
    assert np.max(np.linalg.norm(residual, axis=1)) <= 1e-12


def test_omega_is_the_normalised_null_vector_of_the_pinocchio_jacobian(polycrank_task, configs):
    J = polycrank_task.jacobian(configs, reference=pc.kinematics(configs))
    w = pc.omega(configs)
    for i in range(0, N_CONFIGS, 5):
        null = scipy.linalg.null_space(J[i])
        assert null.shape == (7, 1)
        v = null[:, 0] / null[3, 0]  # normalised to ω4 = 1
        assert np.allclose(v, w[i], rtol=1e-9, atol=1e-9)


def test_omega_does_not_depend_on_the_chart(polycrank_task, configs):
    # The chart-free (world angular velocity) Jacobian has the same null space.
    Js = polycrank_task.spatial_jacobian(configs)
    residual = np.einsum("nij,nj->ni", Js, pc.omega(configs))
    assert np.max(np.abs(residual)) <= 1e-12


def test_closed_forms_accept_single_points_and_batches(configs):
    x = configs[0]
    assert pc.kinematics(x).shape == (6,)
    assert pc.jacobian(x).shape == (6, 7)
    assert pc.omega(x).shape == (7,)
    assert np.array_equal(pc.kinematics(configs[:3])[1], pc.kinematics(configs[1]))


@pytest.mark.parametrize("joint, value", [(4, np.pi), (4, 0.0), (1, 0.8), (1, 0.8 + np.pi)])
def test_paper_singular_configurations(joint, value):
    """At x5 = jπ or x2 − x1 = lπ the null vector of J loses its x4 component."""
    x = np.array(pc.PROBLEM_1.x0)  # x1 = 0.8
    assert not pc.omega_singular(x)
    x[joint] = value
    assert pc.omega_singular(x)
    null = scipy.linalg.null_space(pc.jacobian(x))
    assert null.shape == (7, 1) and abs(null[3, 0]) <= 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        assert not np.all(np.isfinite(pc.omega(x))) or np.max(np.abs(pc.omega(x))) > 1e10


def test_joint_map_is_the_absolute_angle_map():
    q = np.arange(1.0, 8.0)
    x = pc.T @ q
    assert np.allclose(x, [1, 3, 6, 4, 9, 15, 7])


def test_paper_data():
    assert pc.PROBLEM_1.x0.shape == (7,) and pc.PROBLEM_1.target.shape == (6,)
    assert pc.PROBLEM_2.x0[2] == np.pi and pc.PROBLEM_2.target[3] == np.pi
    assert np.all(pc.REGION_D_LOWER < pc.REGION_D_UPPER)
    assert len(pc.EQ28_COEFFICIENTS) == 16
    for name in pc.EQ28_COEFFICIENTS:  # monomials of degree 1 and 2 in x1..x5
        factors = name.replace("^2", "*" + name.split("^")[0]).split("*")
        assert 1 <= len(factors) <= 2 and all(f in {f"x{i}" for i in range(1, 6)} for f in factors)
    # The zero-leaf keeps away from the singularities: sin c != 0 and sin(b - a) != 0.
    c = pc.zero_leaf_point()
    assert abs(np.sin(c[4])) > 0.5 and abs(np.sin(c[1] - c[0])) > 0.5
    # Both problems start at regular configurations inside the joint limits.
    for problem in pc.PROBLEMS.values():
        assert not pc.omega_singular(problem.x0)


def test_committed_urdf_is_what_the_generator_writes():
    script = Path(__file__).resolve().parents[1] / "scripts" / "make_polycrank_urdf.py"
    spec = importlib.util.spec_from_file_location("make_polycrank_urdf", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--check"]) == 0


def test_the_description_declares_the_papers_joint_map(polycrank_robot):
    """load_robot('polycrank') takes x = T q from the description package, and it is
    the paper's absolute-angle map: x2 = q1 + q2, x6 = q4 + q5 + q6, ..."""
    assert np.array_equal(polycrank_robot.joint_map.matrix, pc.T) and not np.any(polycrank_robot.joint_map.offset)
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    x = polycrank_robot.x_from_q(q)
    assert np.allclose(x, [0.1, 0.3, 0.6, 0.4, 0.9, 1.5, 0.7], atol=1e-15)
