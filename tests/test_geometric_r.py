"""The geometric design for redundancy r > 1 (Python reference): position-only UR5 (r = 3) and
Panda (r = 4); Dh against differences of h, the extended Jacobian, repeatability; r = 1 unchanged."""

from __future__ import annotations

import numpy as np
import pytest

import extjac
from extjac import MonomialBasis, PseudoInverse, Region, backend, circle, fit_variational, make_inverse, repeat
from extjac import polycrank as pc
from extjac.augmenters.geometric import GeometricAugmenter
from extjac.errors import AugmenterError
from extjac.inverses import ExtendedJacobian
from extjac.quadrature import SobolRule
from extjac.task_maps import FrameTaskMap
from helpers import PANDA_FINGERS, differences_of_h

#: The robots' position-only tasks: (robot, frame, locked joints, r).
ROBOTS = {"ur5": ("ur5", "tool0", (), 3), "panda": ("panda", "panda_hand", PANDA_FINGERS, 4)}


@pytest.fixture(autouse=True)
def python_backend():
    """Every test on the Python reference (the core integrates r = 1 designs only)."""
    with backend.use("python"):
        yield


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def case(request):
    """(task, the design with its zero-leaf at the robot's x_reference and default leaf coordinates)."""
    name, frame, lock, _ = ROBOTS[request.param]
    with backend.use("python"):
        robot = extjac.load_robot(name, lock_joints=lock) if lock else extjac.load_robot(name)
        task = FrameTaskMap(robot, frame, "position")
        return task, GeometricAugmenter(task, robot.x_reference)


def near_reference(task, count: int = 10, seed: int = 7) -> np.ndarray:
    """Seeded random configurations within ±0.2 rad of the reference."""
    return task.reference + np.random.default_rng(seed).uniform(-0.2, 0.2, size=(count, task.n))



# ------------------------------------------------------------------- r > 1


def test_shapes_and_leaf(case):
    task, aug = case
    r = ROBOTS[task.identity.robot][3]
    assert aug.r == r == task.redundancy and len(aug.leaf) == r and aug.info.r == r
    x = task.reference + 0.05
    assert aug.value(x).shape == (r,) and aug.value(x[None]).shape == (1, r)
    assert aug.differential(x).shape == (r, task.n)
    # on the zero-leaf h is the leaf coordinates themselves (z(0) = z(1) when y = c)
    c = aug.zero_leaf.copy()
    c[list(aug.leaf)] = [0.1 * (i + 1) for i in range(r)]
    assert np.allclose(aug.value(c), c[list(aug.leaf)], atol=1e-14)
    with pytest.raises(AugmenterError, match="use leaf"):
        _ = aug.k


@pytest.mark.parametrize("dh", ["fd", "sensitivity"])
def test_dh_agrees_with_differences_of_h(case, dh):
    task, aug = case
    X = near_reference(task)
    design = aug.with_dh(dh)
    assert np.max(np.abs(design.differential(X) - differences_of_h(aug, X))) <= 1e-7


def test_sensitivity_agrees_with_the_designs_differences(case):
    """The variational equation against the design's own central differences (step 1e-5)."""
    task, aug = case
    X = near_reference(task, seed=8)
    assert np.max(np.abs(aug.with_dh("sensitivity").differential(X) - aug.with_dh("fd").differential(X))) <= 1e-8


@pytest.mark.parametrize("dh", ["fd", "sensitivity"])
def test_extended_jacobian_inverse(case, dh):
    task, aug = case
    design = aug.with_dh(dh)
    inv = ExtendedJacobian(design)
    for x in near_reference(task, seed=9):
        J = task.jacobian(x)
        JE = inv.matrix(x, J)
        assert np.max(np.abs(J @ JE - np.eye(task.m))) <= 1e-9
        assert np.max(np.abs(design.differential(x) @ JE)) <= 1e-9


def test_repeatability_against_pinv_and_a_variational_fit(case, record_property):
    task, aug = case
    x0 = task.reference
    path = circle(task, x0, 0.02)
    geo = repeat(task, ExtendedJacobian(aug), x0, path, 3)
    assert geo.status.name == "COMPLETED" and geo.drift.shape == (3,)
    assert np.max(geo.drift) <= 1e-9
    robot = task.robot
    fit = fit_variational(task, Region.around(x0, 0.3, robot.lower_limits, robot.upper_limits),
                          MonomialBasis.full(task.n, 2), SobolRule(1 << 12))
    norms = {
        "geometric": geo.velocity_norm,
        "pinv": repeat(task, PseudoInverse(), x0, path, 3).velocity_norm,
        "variational": repeat(task, ExtendedJacobian(fit.augmenter), x0, path, 3).velocity_norm,
    }
    record_property("velocity_norms", norms)
    assert all(np.isfinite(v) and v > 0 for v in norms.values())


def test_make_inverse_serves_r_above_one(case):
    task, _ = case
    inv = make_inverse("geometric", task)
    assert isinstance(inv, ExtendedJacobian) and inv.augmenter.r == task.redundancy


def test_collocation_and_the_core_serve_r_one_only(case, monkeypatch):
    _, aug = case
    with pytest.raises(AugmenterError, match="collocation integrates r = 1 along a coordinate only"):
        aug.with_integrator("collocation")

    class FakeCore:
        def Geometric(self, *args):  # the core's class name
            raise AssertionError("the core was asked for an r > 1 design")

    # a core that would serve the task: the design must still not hand it an r > 1 design
    monkeypatch.setattr(backend, "core", lambda: FakeCore())
    monkeypatch.setattr(FrameTaskMap, "core_task", lambda self: object())
    fresh = aug.with_dh("sensitivity")
    assert fresh.core_augmenter() is None and fresh.dh_method == "sensitivity"


def test_leaf_coordinates_must_match_the_codistribution(case):
    task, aug = case
    other = tuple(reversed(aug.leaf))
    with pytest.raises(AugmenterError, match="differ from the codistribution's"):
        GeometricAugmenter(aug.codistribution, aug.zero_leaf, leaf=other)
    assert GeometricAugmenter(task, aug.zero_leaf, leaf=aug.leaf).leaf == aug.leaf


# ------------------------------------------------------------------- r = 1 unchanged

#: h and Dh of the r = 1 designs before r > 1 was added (Python backend; 17 digits, which
#: give back the float), at the first of three points in the middle half of D evaluated as
#: one batch: the closed form (Eq. 26, collocation) and ω from the task map (RK4) with the
#: zero-leaf at x6 = 0.5.
R1_BEFORE = {
    "x": [1.0252943980760492, 2.5983966504916785, 1.594869661785964, 0.6177740600263626,
          2.0062985523925265, 0.6943546121310128, 1.4270263740653193],
    "closed h": [1.0500584830610917],
    "closed fd": [0.5339775523305335, -0.10618197738843092, 0.1283762933068644, 1.2938556753328,
                  -0.8509412103063773, 0.0, 0.0],
    "closed sensitivity": [0.5339775523226822, -0.10618197739063398, 0.12837629331282838,
                           1.2938556753364783, -0.8509412103132474, 0.0, 0.0],
    "task h": [1.0500584824469301],
    "task fd": [0.5339775569712657, -0.10618200255718689, 0.1283762952497547, 1.2938556776198595,
                -0.8509412139146021, 0.0, 0.0],
    "task sensitivity": [0.533977556943203, -0.10618200254920762, 0.12837629524748134,
                         1.2938556776058665, -0.8509412138658462, 0.0, 0.0],
}


#: How close a rerun must come, by what each value is. x, h and the sensitivity Dh are a few hundred
#: floating-point operations of order-1 numbers (collocation or RK4): another CPU's SIMD kernels
#: (numpy picks them per CPU) or a reordered sum move them by a few ulps, far below 1e-12 relative.
#: Central differences divide such a change in h (~1e-15) by 2 fd_step = 2e-5: up to ~1e-10 in Dh.
R1_TOLERANCE = {"x": 1e-12, "h": 1e-12, "sensitivity": 1e-12, "fd": 1e-9}


def test_polycrank_r1_unchanged(polycrank_task):
    D = pc.region_d()
    X = D.lower + D.widths * np.random.default_rng(5).uniform(0.25, 0.75, size=(3, 7))
    c = pc.zero_leaf_point()
    c[5] = 0.5  # where the chart-free Jacobian is regular on the zero-leaf
    closed, task = pc.geometric_augmenter(), GeometricAugmenter(polycrank_task, c, leaf=3)
    got = {"x": X[0], "closed h": closed.value(X)[0], "task h": task.value(X)[0]}
    for label, aug in (("closed", closed), ("task", task)):
        for dh in ("fd", "sensitivity"):
            got[f"{label} {dh}"] = aug.with_dh(dh).differential(X)[0]
    for key, expected in R1_BEFORE.items():
        tol = R1_TOLERANCE[key.split()[-1]]
        np.testing.assert_allclose(np.ravel(got[key]), expected, rtol=tol, atol=tol, err_msg=key)
