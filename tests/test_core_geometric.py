"""The geometric design in the compiled core against the Python reference.

h agrees to 1e-12 (the same RK4 arithmetic; only ω's 6 × 6 solve and the order of
a few sums differ, at the rounding level). The finite-difference Dh divides those
roundings of h by 2 fd_step, so it agrees to 1e-12 / fd_step (1e-7 for the default
step 1e-5). The core's sensitivity uses the analytic ∂ω, the reference's finite
differences of ω: they agree to the ~1e-8 of those differences.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import extjac
from extjac import backend
from extjac import polycrank as pc
from extjac._deadline import deadline
from extjac.augmenters.geometric import GeometricAugmenter
from extjac.augmenters.geometric_settings import GeometricSettings
from extjac.errors import CodistributionError, OutOfTime
from extjac.inverses import ExtendedJacobian
from helpers import PANDA_FINGERS

pytestmark = pytest.mark.skipif(not backend.available(), reason="the compiled core is not built")

#: The UR5's wrist joints 2 and 3, locked for a position task with r = 1 (n = 4).
UR5_WRIST = ("wrist_2_joint", "wrist_3_joint")


def polycrank_case() -> tuple[extjac.FrameTaskMap, np.ndarray, int, np.ndarray]:
    """POLYCRANK: the paper's zero-leaf moved to x6 = 0.5, where the chart-free Jacobian is
    regular (see test_geometric), leaf x4, 24 points in the middle half of D."""
    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    c = pc.zero_leaf_point()
    c[5] = 0.5
    D = pc.region_d()
    X = D.lower + D.widths * np.random.default_rng(11).uniform(0.25, 0.75, size=(24, 7))
    return task, c, 3, X


def robot_case(robot: extjac.robot.Robot, frame: str, chart: str, seed: int) -> tuple:
    """A robot task, its reference as the zero-leaf, the default leaf, 24 points near it."""
    task = extjac.FrameTaskMap(robot, frame, chart)
    X = robot.x_reference + np.random.default_rng(seed).uniform(-0.3, 0.3, size=(24, robot.nx))
    return task, robot.x_reference, None, X


@pytest.fixture(scope="module", params=["polycrank", "panda", "ur5"])
def case(request, panda_robot):
    if request.param == "polycrank":
        return polycrank_case()
    if request.param == "panda":
        return robot_case(panda_robot, "panda_hand", "log", 3)
    return robot_case(extjac.load_robot("ur5", lock_joints=UR5_WRIST), "tool0", "position", 4)


def design(case, dh: str = "fd") -> GeometricAugmenter:
    task, c, leaf, _ = case
    return GeometricAugmenter(task, zero_leaf=c, leaf=leaf, settings=GeometricSettings(dh=dh))


# ------------------------------------------------------------ ∂J of the core task


@pytest.mark.parametrize(
    "robot, lock, frame, chart",
    [
        ("panda", PANDA_FINGERS, "panda_hand", "log"),
        ("panda", PANDA_FINGERS, "panda_hand", "position"),
        ("ur5", (), "tool0", "position"),
        ("polycrank", (), "tool", "zxz"),  # x the absolute angles: J_x = J_v T⁻¹
    ],
)
def test_jacobian_derivative_against_differences_of_the_spatial_jacobian(robot, lock, frame, chart):
    """Σ_j ∂J_{:,j}/∂x_l u_j = ∂(J u)/∂x_l, J the reference's chart-free Jacobian."""
    task = extjac.FrameTaskMap(extjac.load_robot(robot, lock_joints=lock), frame, chart)
    core = task.core_task()
    rng = np.random.default_rng(7)
    step = 1e-6
    for _ in range(5):
        x = task.robot.x_reference + rng.uniform(-0.5, 0.5, size=task.n)
        u = rng.normal(size=task.n)
        J, dJu = core.jacobian_derivative(x, u)
        with backend.use("python"):
            J_ref = task.spatial_jacobian(x)
            fd = np.stack([(task.spatial_jacobian(x + step * e) - task.spatial_jacobian(x - step * e)) @ u / (2 * step)
                           for e in np.eye(task.n)], axis=1)
        assert np.max(np.abs(J - J_ref)) < 1e-12
        assert np.max(np.abs(dJu - fd)) < 1e-8


# ----------------------------------------------------------------- h and Dh


def test_core_serves_the_design(case):
    geo = design(case)
    assert isinstance(geo.core_augmenter(), extjac._core.Geometric)
    assert geo.core_augmenter() is geo.core_augmenter()  # built once
    with backend.use("python"):
        assert geo.core_augmenter() is None


def test_core_declines_closed_forms_and_collocation(case):
    assert GeometricAugmenter(pc.codistribution(), pc.zero_leaf_point()).core_augmenter() is None
    assert design(case).with_integrator("collocation").core_augmenter() is None
    assert design(case).with_integrator("rk4").core_augmenter() is not None


def test_value_matches_the_reference(case):
    geo, X = design(case), case[3]
    h = geo.value(X)
    with backend.use("python"):
        ref = geo.value(X)
    assert h.shape == ref.shape == (X.shape[0], 1)
    assert np.max(np.abs(h - ref)) <= 1e-12
    assert geo.value(X[0]).shape == (1,)


def test_fd_differential_matches_the_reference(case):
    geo, X = design(case), case[3]
    D = geo.differential(X)
    with backend.use("python"):
        ref = geo.differential(X)
    assert D.shape == ref.shape == (X.shape[0], 1, X.shape[1])
    assert np.max(np.abs(D - ref)) <= 1e-12 / geo.settings.fd_step  # h's rounding / (2 fd_step), twice
    for x, d in zip(X[:4], D[:4], strict=True):
        assert np.max(np.abs(geo.differential_one(x) - d)) <= 1e-12 / geo.settings.fd_step


def test_sensitivity_matches_the_reference_and_differences_of_h(case):
    geo, X = design(case, "sensitivity"), case[3]
    D = geo.differential(X)
    with backend.use("python"):
        ref_fd = geo.with_dh("fd").differential(X)
        ref_sens = geo.differential(X)
    assert np.max(np.abs(D - ref_fd)) < 1e-8
    assert np.max(np.abs(D - ref_sens)) < 1e-8
    h = 1e-5
    x = X[5]
    fd = np.array([(geo.value(x + h * e) - geo.value(x - h * e))[0] / (2 * h) for e in np.eye(x.size)])
    assert np.max(np.abs(geo.differential_one(x)[0] - fd)) < 1e-8


@pytest.mark.parametrize("dh", ["fd", "sensitivity"])
def test_extended_step_inverts_the_extended_jacobian(case, dh):
    geo, X = design(case, dh), case[3]
    task = case[0]
    inverse = ExtendedJacobian(geo)
    assert inverse.core_inverse() is not None
    for x in X[:3]:
        J = task.jacobian(x)
        Dh = geo.differential(x)
        # columns of J^{E#}: the steps for the unit task velocities
        JE = np.stack([inverse.apply_one(x, J, e).dx for e in np.eye(task.m)], axis=1)
        assert np.max(np.abs(J @ JE - np.eye(task.m))) < 1e-10
        assert np.max(np.abs(Dh @ JE)) < 1e-10
        with backend.use("python"):
            ref = inverse.apply_one(x, J, np.ones(task.m))
        step = inverse.apply_one(x, J, np.ones(task.m))
        assert np.max(np.abs(step.dx - ref.dx)) < 1e-9 and step.sign == ref.sign


# --------------------------------------------------------------------- errors


def singular_design(dh: str) -> GeometricAugmenter:
    """POLYCRANK with leaf x3, along which the null space has no component."""
    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    return GeometricAugmenter(task, pc.zero_leaf_point(), leaf=2, settings=GeometricSettings(dh=dh))


@pytest.mark.parametrize("dh", ["fd", "sensitivity"])
def test_singular_omega_raises_the_reference_error(dh):
    geo = singular_design(dh)
    x = pc.PROBLEM_1.x0
    with backend.use("python"), pytest.raises(CodistributionError) as ref:
        geo.differential(x)
    with pytest.raises(CodistributionError) as got:
        geo.differential(x)
    assert str(got.value) == str(ref.value)
    assert "leaf coordinate(s) ['x3']" in str(got.value)
    with backend.use("python"), pytest.raises(CodistributionError) as ref_h:
        geo.value(x)
    with pytest.raises(CodistributionError) as got_h:
        geo.value(x)
    assert str(got_h.value) == str(ref_h.value)


def test_singular_omega_raises_from_the_core_step():
    geo = singular_design("sensitivity")
    x = pc.PROBLEM_1.x0
    J = geo.codistribution.task_map.jacobian(x)
    with pytest.raises(CodistributionError, match=r"leaf coordinate\(s\) \['x3'\]"):
        ExtendedJacobian(geo).apply_one(x, J, np.ones(6))


def test_a_passed_deadline_stops_both_backends():
    task, c, leaf, X = polycrank_case()
    geo = GeometricAugmenter(task, c, leaf=leaf)
    for name in ("core", "python"):
        with backend.use(name), deadline(time.monotonic() - 1.0), pytest.raises(OutOfTime, match="characteristic"):
            geo.value(X)


def test_sensitivity_where_the_zero_leaf_makes_the_other_columns_singular():
    """TIAGo's torso and first three arm joints, position task: at the zero-leaf (every
    joint at 0) J_O is singular while ω is finite (0/0 resolved), and the analytic
    derivative −λᵀ(∂J/∂x)ω would multiply a huge λ by a vanishing factor; the core
    differentiates ω by differences there, as the reference does everywhere."""
    robot = extjac.load_robot("tiago", tip="arm_tool_link",
                              lock_joints=["arm_4_joint", "arm_5_joint", "arm_6_joint", "arm_7_joint"])
    task = extjac.FrameTaskMap(robot, chart="position")
    rng = np.random.default_rng(1)
    X = robot.x_reference + rng.uniform(-0.3, 0.3, size=(3, task.n))
    sens = GeometricAugmenter(task, robot.x_reference, settings=GeometricSettings(dh="sensitivity", steps=16))
    fd = GeometricAugmenter(task, robot.x_reference, settings=GeometricSettings(dh="fd", steps=16, fd_step=1e-6))
    core = sens.differential(X)
    with backend.use("python"):
        reference = sens.differential(X)
    assert np.allclose(core, reference, rtol=0, atol=1e-9)
    assert np.allclose(core, fd.differential(X), rtol=0, atol=1e-8)  # differences of the core's own h


def test_a_pickled_design_makes_its_compiled_twin_again(case):
    """Pickled (as for a Dask worker), a design is rebuilt from what it was made of; the
    copy has its own compiled twin and the same numbers; a setting cannot be assigned."""
    import dataclasses
    import pickle

    geo = design(case, "sensitivity")
    back = pickle.loads(pickle.dumps(geo))
    assert isinstance(back.core_augmenter(), extjac._core.Geometric)
    assert back.core_augmenter() is not geo.core_augmenter()
    assert back.settings == geo.settings and back.leaf == geo.leaf
    X = case[3]
    assert np.array_equal(back.differential(X), geo.differential(X))
    with pytest.raises(dataclasses.FrozenInstanceError):
        geo.zero_leaf = back.zero_leaf
