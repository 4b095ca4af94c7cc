"""The variational design: Eq. 28 reproduced, Table 1 with the fitted map, convergence, r > 1, bad input.

The region inspection is tested in test_region_check.py, E(h) of any augmenter in
test_approximation.py.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.augmenters.polynomial import MonomialBasis
from extjac.augmenters.variational import assemble_ritz, box_moments, fit_variational
from extjac.errors import FitError, RegionError
from extjac.inverses import ExtendedJacobian
from extjac.quadrature import GradedGaussRule, Region, SobolRule
from extjac.solver import solve

CHEAP = GradedGaussRule(order=3, layers=4, ratio=0.3)  # for tests that compare fits among themselves


@pytest.fixture(scope="module")
def eq28_fit(polycrank_task):
    """The paper's fit: full quadratic basis over D, Eq. 26, default graded rule."""
    return fit_variational(polycrank_task, pc.region_d(), MonomialBasis.full(7, 2), codistribution=pc.codistribution())


def test_fit_reproduces_every_printed_coefficient(eq28_fit):
    fitted = eq28_fit.augmenter.coefficients_by_name()
    assert len(fitted) == 35
    for name, printed in pc.EQ28_COEFFICIENTS.items():
        assert abs(fitted[name] / printed - 1) <= 1e-3, name
    for name, value in fitted.items():
        if name not in pc.EQ28_COEFFICIENTS:
            assert abs(value) <= 1e-3, name


def test_fit_grades_toward_the_near_singular_faces(eq28_fit):
    assert eq28_fit.system.rule["faces"] == {"x1": "both", "x2": "both", "x5": "upper"}
    assert eq28_fit.system.report.dependent == (0, 1, 2, 3, 4)  # x6, x7 integrated exactly
    assert 0 < eq28_fit.relative_error < 1 and eq28_fit.condition < 1e6


@pytest.mark.parametrize("problem, tol", [("1", 1e-3), ("2", 1e-2)])
def test_table1_with_the_fitted_map(polycrank_task, eq28_fit, problem, tol):
    p = pc.PROBLEMS[problem]
    traj = solve(polycrank_task, ExtendedJacobian(eq28_fit.augmenter), p.x0, p.target)
    assert traj.status == "completed"
    assert abs(traj.velocity_norm / pc.TABLE1[problem]["variational"] - 1) <= tol


def test_fit_to_dict_is_json_ready(eq28_fit):
    doc = json.loads(json.dumps(eq28_fit.to_dict()))
    assert doc["coefficients"] == eq28_fit.augmenter.coefficients_by_name()
    assert doc["error"] == eq28_fit.error and doc["inspection"]["dependent"] == ["x1", "x2", "x3", "x4", "x5"]


def test_saved_fit_round_trips(eq28_fit, tmp_path):
    path = eq28_fit.augmenter.save(tmp_path / "fit.json")
    doc = json.loads(path.read_text())
    assert doc["robot"] == "polycrank" and doc["frame"] == "tool" and doc["metadata"]["design"] == "variational"
    back = extjac.augmenters.load_augmenter(path)
    assert np.array_equal(back.coefficients, eq28_fit.augmenter.coefficients)


def test_error_is_the_integral_it_claims():
    """E(h) from the normal equations (exact M, moments over x6, x7) equals a direct
    quadrature of |Dh - omega|^2 over all seven coordinates with the same 1-D rules."""
    D = pc.region_d()
    aug = pc.eq28_augmenter()  # any polynomial: here the printed one
    small = GradedGaussRule(order=3, layers=2, ratio=0.3, smooth_order=3)
    system = assemble_ritz(pc.codistribution(), D, MonomialBasis.full(7, 2), small)
    claimed = system.error(pc.eq28_augmenter_coefficients_on(system.basis))
    rule7 = small.with_faces({0: "both", 1: "both", 4: "upper"})
    total = 0.0
    for pts, w in rule7.chunks(D, range(7), chunk_size=1 << 17):
        diff = aug.differential(pts)[:, 0] - pc.omega(pts)
        total += np.sum(w * np.sum(diff**2, axis=1))
    assert abs(total / claimed - 1) < 1e-9


def test_error_decreases_with_the_degree(polycrank_task):
    D = pc.region_d()
    errors = [
        fit_variational(polycrank_task, D, MonomialBasis.full(7, d), CHEAP, codistribution=pc.codistribution()).error
        for d in (1, 2, 3)
    ]
    assert errors[0] >= errors[1] >= errors[2]


def test_fitted_map_beats_a_random_one(eq28_fit):
    rng = np.random.default_rng(1)
    F = rng.normal(size=(1, 35))
    assert eq28_fit.system.error(F) > eq28_fit.error
    assert eq28_fit.system.error(pc.eq28_augmenter_coefficients_on(eq28_fit.augmenter.basis)) > eq28_fit.error


def test_exact_moments():
    lo, hi = np.array([0.0, 1.0]), np.array([2.0, 3.0])
    assert np.isclose(box_moments(np.array([1, 2]), lo, hi), 2.0 * (27 - 1) / 3)
    assert np.isclose(box_moments(np.array([0, 0]), lo, hi), 4.0)


def test_sobol_and_pinocchio_path_give_a_rough_eq28(polycrank_task):
    """Through Pinocchio's Jacobian and Sobol points: right shape, few-percent accuracy."""
    fit = fit_variational(polycrank_task, pc.region_d(), MonomialBasis.full(7, 2), SobolRule(1 << 15), leaf=(3,))
    c = fit.augmenter.coefficients_by_name()
    assert fit.system.rule["rule"] == "sobol" and fit.system.n_points == 1 << 15
    assert abs(c["x5"] / pc.EQ28_COEFFICIENTS["x5"] - 1) < 0.1


def test_redundancy_four_on_panda(panda_robot):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    region = Region.around(panda_robot.x_reference, 0.3, panda_robot.lower_limits, panda_robot.upper_limits)
    fit = fit_variational(task, region, MonomialBasis.full(7, 2), SobolRule(1 << 12))
    aug = fit.augmenter
    assert aug.r == 4 and aug.info.robot == "panda" and fit.relative_error < 1
    inv = ExtendedJacobian(aug)
    X = region.lower + region.widths * np.random.default_rng(3).uniform(size=(20, 7))
    J = task.jacobian(X)
    keep = inv.condition(X, J) < 1e6
    JE = inv.matrix(X[keep], J[keep])
    assert keep.sum() >= 10
    assert np.max(np.abs(J[keep] @ JE - np.eye(3))) <= 1e-10
    assert np.max(np.abs(aug.differential(X[keep]) @ JE)) <= 1e-10


# ----------------------------------------------------------------------------- bad input


def test_region_touching_a_singularity_names_the_face(polycrank_task):
    lower = np.array(pc.REGION_D_LOWER)
    upper = np.array(pc.REGION_D_UPPER)
    upper[4] = np.pi
    with pytest.raises(RegionError, match=r"touches a singularity of omega on .*x5 = 3.14159 \(upper face\)"):
        fit_variational(polycrank_task, Region(lower, upper), MonomialBasis.full(7, 1), CHEAP,
                        codistribution=pc.codistribution())


@pytest.mark.parametrize("names", [["x1", "x1", "x2"], ["1", "x1", "x2"]])
def test_singular_ritz_matrix(polycrank_task, names):
    basis = MonomialBasis.from_names(names, 7)
    with pytest.raises(FitError, match="Ritz matrix M is singular"):
        fit_variational(polycrank_task, pc.region_d(), basis, CHEAP, codistribution=pc.codistribution())


def test_basis_for_another_dimension(polycrank_task):
    with pytest.raises(FitError, match="basis is in 6 coordinates"):
        assemble_ritz(pc.codistribution(), pc.region_d(), MonomialBasis.full(6, 2), CHEAP)


def test_region_of_the_wrong_dimension(polycrank_task):
    with pytest.raises(RegionError, match="region has 2 coordinates, the robot 7"):
        fit_variational(polycrank_task, Region([0, 0], [1, 1]), MonomialBasis.full(7, 1), CHEAP)

