"""The differential-geometric design: zero-leaf, characteristics, Eqs. 13-15, 27, Dh, Table 1."""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.augmenters.geometric import GeometricAugmenter
from extjac.augmenters.geometric_settings import GeometricSettings
from extjac.codistribution import TaskCodistribution
from extjac.errors import AugmenterError, CodistributionError, ShapeError
from extjac.inverses import ExtendedJacobian
from extjac.solver import solve

A, B, C = pc.ZERO_LEAF_A, pc.ZERO_LEAF_B, pc.ZERO_LEAF_C


@pytest.fixture(scope="module")
def geo():
    return pc.geometric_augmenter()


@pytest.fixture(scope="module")
def points():
    """Random points in the middle half of D. Nearer its faces the homotopy path runs
    close to the singularities of ω and RK4 needs many more steps (1e-3 with 16)."""
    D = pc.region_d()
    return D.lower + D.widths * np.random.default_rng(5).uniform(0.25, 0.75, size=(40, 7))


def eq27(t, y, z):
    """The printed characteristic equation (27), y = (x1, x2, x3, x5, x6, x7)."""
    l1, l2, l4, l5 = pc.L1, pc.L2, pc.L4, pc.L5
    y1, y2, y3, y4 = y[:, 0], y[:, 1], y[:, 2], y[:, 3]
    s5 = np.sin(t * (y4 - C) + C)
    s21 = np.sin(t * (y2 - B) + B - t * (y1 - A) - A)
    return (l4 * (y1 - A) * np.sin(t * (y4 - C) + C - z) * np.sin(t * y3 - t * (y2 - B) - B) / (l1 * s5 * s21)
            + l4 * (y4 - C) * np.sin(z) / (l5 * s5)
            - l4 * (y2 - B) * np.sin(t * (y4 - C) + C - z) * np.sin(t * y3 - t * (y1 - A) - A) / (l2 * s5 * s21))


def homotopy_point(geo, t, x, z):
    """Φ_t(y, z): the transverse coordinates t·y + (1 − t)·c, the leaf coordinate z."""
    p = t * x + (1.0 - t) * geo.zero_leaf
    p[:, geo.k] = z
    return p


def characteristic_rhs(geo, t, x, z):
    """dz/dt = −ω(Φ_t(y, z))·X̃(y), X̃ = y − c with its leaf entry 0 (Eqs. 13–15)."""
    X = x - geo.zero_leaf
    X[:, geo.k] = 0.0
    return -np.sum(pc.omega(homotopy_point(geo, t, x, z)) * X, axis=1)


def test_right_hand_side_is_eq27(geo, points):
    y = np.delete(points, 3, axis=1)
    for t in (0.0, 0.3, 0.77, 1.0):
        z = points[:, 3] + 0.1 * t
        assert np.allclose(characteristic_rhs(geo, t, points, z), eq27(t, y, z), rtol=1e-12, atol=1e-12)


def test_h_is_z_on_the_zero_leaf(geo):
    z = np.linspace(0.1, 1.5, 9)
    x = np.repeat(pc.zero_leaf_point()[None], 9, axis=0)
    x[:, 3] = z
    x[:, 5:] = 0.0
    assert np.allclose(geo.value(x)[:, 0], z, atol=1e-14)


def test_h_is_constant_along_the_characteristics(geo, points):
    """h(Φ_t(y, z(t))) = z(0): integrate from t = 1 to t_k, then h there."""
    x = points[:8]
    fine = geo.with_steps(64)
    h0 = fine.value(x)[:, 0]
    for k in (16, 32, 48):  # t = 0.75, 0.5, 0.25 on the 64-step grid
        z = x[:, 3].copy()
        t = 1.0
        dt = -1.0 / 64
        for _ in range(k):
            k1 = characteristic_rhs(fine, t, x, z)
            k2 = characteristic_rhs(fine, t + dt / 2, x, z + dt / 2 * k1)
            k3 = characteristic_rhs(fine, t + dt / 2, x, z + dt / 2 * k2)
            k4 = characteristic_rhs(fine, t + dt, x, z + dt * k3)
            z, t = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + dt
        p = homotopy_point(fine, t, x, z)
        assert np.allclose(fine.value(p)[:, 0], h0, atol=1e-9)


def test_dh_agrees_with_omega_on_the_leaf_and_the_homotopy_field(geo, points):
    """Eqs. 13-15: ω·v = b Dh·v for v = e4 (leaf) and v = X (homotopy), b = 1/(∂h/∂z)."""
    x = points
    Dh = geo.with_steps(64).differential(x)[:, 0]  # "to integration accuracy": 5e-6 with 16 steps
    w = pc.omega(x)
    b = 1.0 / Dh[:, 3]
    X = x - pc.zero_leaf_point()
    X[:, 3] = 0.0
    assert np.allclose(w[:, 3], b * Dh[:, 3])  # ω4 = 1 = b ∂h/∂z, the definition of b
    assert np.allclose(np.sum(w * X, axis=1), b * np.sum(Dh * X, axis=1), rtol=1e-7, atol=1e-8)


@pytest.mark.parametrize("integrator, tol", [("rk4", 1e-6), ("collocation", 1e-9)])
def test_two_dh_methods_agree(geo, points, integrator, tol):
    g = geo.with_integrator(integrator)
    fd = g.with_dh("fd").differential(points)
    sens = g.with_dh("sensitivity").differential(points)
    assert np.max(np.abs(fd - sens)) <= tol


def test_chebyshev_integration_matrix_is_exact_on_polynomials():
    from extjac.augmenters.collocation import chebyshev_integration

    t, S = chebyshev_integration(12)
    assert t[0] == 0.0 and np.isclose(t[-1], 1.0) and np.all(np.diff(t) > 0)
    for degree in range(12):
        p = np.polynomial.Polynomial(np.random.default_rng(degree).normal(size=degree + 1))
        exact = p.integ()(1.0) - p.integ()(t)  # ∫_t^1 p
        assert np.allclose(S @ p(t), exact, rtol=0, atol=1e-12)


@pytest.mark.parametrize("dh", ["fd", "sensitivity"])
def test_collocation_against_a_fine_rk4_reference(geo, points, dh):
    """The one-batch collocation (the default for small batches) against RK4 with
    1024 steps: h to 1e-11, Dh to 1e-9 on the middle of D (RK4 with 16 steps: 1.6e-6)."""
    ref = geo.with_dh("sensitivity").with_steps(1024)
    col = geo.with_dh(dh).with_integrator("collocation")
    assert np.max(np.abs(col.value(points) - ref.value(points))) <= 1e-11
    assert np.max(np.abs(col.differential(points) - ref.differential(points))) <= 1e-9


def test_points_that_do_not_converge_fall_back_to_rk4(geo, points):
    one_sweep = geo.with_settings(integrator="collocation", max_sweeps=1)
    rk4 = geo.with_steps(geo.settings.steps)
    assert np.array_equal(one_sweep.value(points[:5]), rk4.value(points[:5]))


def test_auto_uses_collocation_for_small_batches_and_rk4_for_large(geo, points):
    x = points[0]
    assert np.array_equal(geo.value(x), geo.with_integrator("collocation").value(x))
    big = np.repeat(points, 2, axis=0)  # 80 points > AUTO_COLLOCATION_MAX
    assert np.array_equal(geo.value(big), geo.with_steps(geo.settings.steps).value(big))


def test_sensitivity_with_finite_difference_domega_from_pinocchio(polycrank_task, geo, points):
    """The same design from the Pinocchio Jacobian (∂ω by differences): same h and Dh.

    The paper's zero-leaf has x6 = 0, where joint 7's axis lines up with joints 1-3:
    the physical (chart-free) Jacobian loses rank there, though Eq. 24's ZXZ chart
    hides it. Eq. 26 does not depend on x6 and ω6 = 0, so moving the zero-leaf to
    x6 = 0.5 leaves h unchanged and keeps the Pinocchio path regular."""
    c = pc.zero_leaf_point()
    c[5] = 0.5
    pin = GeometricAugmenter(TaskCodistribution(polycrank_task, leaf=(3,)), c, 3, GeometricSettings(dh="sensitivity"))
    x = points[:5]
    assert np.allclose(pin.value(x), geo.value(x), atol=1e-10)
    assert np.allclose(pin.differential(x), geo.differential(x), atol=1e-6)


def test_rk4_converges_at_fourth_order(geo, points):
    x = points[:10]
    exact = geo.with_steps(512).value(x)[:, 0]
    errs = [np.max(np.abs(geo.with_steps(s).value(x)[:, 0] - exact)) for s in (4, 8, 16)]
    assert errs[2] < 1e-6
    for coarse, fine in pairwise(errs):
        assert 10 < coarse / fine < 24  # halving the step divides the error by ~16


def test_differential_against_finite_differences_of_value(geo, points):
    x = points[3]
    h = 1e-5
    fd = np.array([(geo.value(x + h * e) - geo.value(x - h * e))[0] / (2 * h) for e in np.eye(7)])
    assert np.allclose(geo.with_dh("sensitivity").differential(x)[0], fd, atol=1e-7)


@pytest.mark.parametrize("problem, tol", [("1", 1e-3), ("2", 1e-2)])
def test_table1_geometric_column(polycrank_task, geo, problem, tol):
    p = pc.PROBLEMS[problem]
    traj = solve(polycrank_task, ExtendedJacobian(geo), p.x0, p.target)
    assert traj.status == "completed"
    assert abs(traj.velocity_norm / pc.TABLE1[problem]["geometric"] - 1) <= tol
    h = geo.value(traj.x[::100])[:, 0]
    assert np.max(np.abs(h - h[0])) < 1e-8  # the extended Jacobian keeps h constant
    if problem == "1":  # the paper's ‖Δω‖ = 0.490342 (Problem 2 is printed rounded: not compared)
        w = pc.omega(traj.x[[0, -1]])
        assert abs(np.linalg.norm(w[1] - w[0]) - pc.DELTA_OMEGA_NORM["1"]) < 1e-4


def test_panda_geometric_design(panda_robot):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "zxz")
    aug = GeometricAugmenter(task, panda_robot.x_reference, settings=GeometricSettings(steps=8))
    assert aug.info.robot == "panda" and aug.r == 1
    x = panda_robot.x_reference + 0.1
    inv = ExtendedJacobian(aug)
    J = task.jacobian(x)
    JE = inv.matrix(x, J)
    assert np.max(np.abs(J @ JE - np.eye(6))) < 1e-10
    assert np.max(np.abs(aug.differential(x) @ JE)) < 1e-10


# ----------------------------------------------------------------------------- bad input


def test_redundancy_above_one_needs_as_many_leaf_coordinates_and_rk4(panda_robot):
    """r = 4 (position-only Panda): the leaves are 4-planes; one leaf coordinate is refused,
    and so is the collocation, which integrates r = 1 only (tests/test_geometric_r.py has the design)."""
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    assert GeometricAugmenter(task, panda_robot.x_reference).r == 4
    with pytest.raises(CodistributionError, match=r"need 4 distinct leaf coordinate\(s\)"):
        GeometricAugmenter(task, panda_robot.x_reference, leaf=2)
    with pytest.raises(AugmenterError, match="along a coordinate only; this design has r = 4"):
        GeometricAugmenter(task, panda_robot.x_reference, settings=GeometricSettings(integrator="collocation"))


def test_leaf_coordinate_where_omega_vanishes(polycrank_task):
    aug = GeometricAugmenter(polycrank_task, pc.zero_leaf_point(), leaf=2)  # x3: no null-space component
    with pytest.raises(CodistributionError, match=r"leaf coordinate\(s\) \['x3'\]"):
        aug.value(pc.PROBLEM_1.x0)


def test_bad_parameters(geo):
    with pytest.raises(ShapeError, match="zero_leaf: expected 7 values, got 3"):
        GeometricAugmenter(pc.codistribution(), [1.0, 2.0, 3.0])
    with pytest.raises(AugmenterError, match="unknown Dh method 'ad'"):
        GeometricAugmenter(pc.codistribution(), pc.zero_leaf_point(), settings=GeometricSettings(dh="ad"))
    with pytest.raises(AugmenterError, match="differs from the codistribution"):
        GeometricAugmenter(pc.codistribution(), pc.zero_leaf_point(), leaf=2)


def test_start_where_omega_is_singular_is_refused(polycrank_task, geo):
    x0 = np.array(pc.PROBLEM_1.x0)
    x0[4] = np.pi  # the paper's singular set: ω blows up, the geometric design is undefined
    with pytest.raises(CodistributionError, match="cannot be normalised"):
        solve(polycrank_task, ExtendedJacobian(geo), x0, pc.PROBLEM_1.target)



@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"steps": "16"}, "InvalidValueError", "steps must be an integer in [1, 100000], got '16'"),
        ({"steps": 10**7}, "InvalidValueError", "steps must be an integer in [1, 100000], got 10000000"),
        ({"fd_step": float("nan")}, "InvalidValueError", "fd_step must be positive and finite, got nan"),
        ({"nodes": 2}, "InvalidValueError", "nodes must be an integer in [3, 1000], got 2"),
        ({"max_sweeps": 0}, "InvalidValueError", "max_sweeps must be an integer in [1, 10000], got 0"),
        ({"info": "polycrank"}, "InvalidValueError", "info must be a DesignInfo or None, got str"),
        ({"zero_leaf": np.stack([pc.zero_leaf_point()] * 2)}, "ShapeError", "zero_leaf: expected 7 values, got (2, 7)"),
    ],
)
def test_design_parameters_are_checked(kwargs, error, message):
    from extjac import errors

    settings = {key: kwargs.pop(key) for key in ("steps", "fd_step", "nodes", "max_sweeps") if key in kwargs}
    args = {"zero_leaf": pc.zero_leaf_point(), **kwargs}
    with pytest.raises(getattr(errors, error)) as err:
        GeometricAugmenter(pc.codistribution(), settings=GeometricSettings(**settings), **args)
    assert message in str(err.value)
