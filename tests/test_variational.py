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
from extjac.augmenters.fit_options import FitOptions
from extjac.augmenters.polynomial import MonomialBasis
from extjac.augmenters.ritz import assemble_ritz, box_moments
from extjac.augmenters.variational import fit_variational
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
    system = assemble_ritz(pc.codistribution(), D, MonomialBasis.full(7, 2), small, FitOptions(polynomials="monomial"))
    claimed = system.error(pc.eq28_augmenter_coefficients_on(system.basis))
    rule7 = small.with_faces({0: "both", 1: "both", 4: "upper"})
    total = 0.0
    for pts, w in rule7.chunks(D, range(7), chunk_size=1 << 17):
        diff = aug.differential(pts)[:, 0] - pc.omega(pts)
        total += np.sum(w * np.sum(diff**2, axis=1))
    assert abs(total / claimed - 1) < 1e-9


def test_a_legendre_fit_claims_the_error_of_its_monomial_map(polycrank_task):
    """Solved over Legendre polynomials (the default for a full basis), the claimed
    E(h) is the direct quadrature of the saved monomial map's |Dh - omega|^2, and the
    coefficients are the monomial solve's (M's condition number far smaller)."""
    D = pc.region_d()
    small = GradedGaussRule(order=3, layers=2, ratio=0.3, smooth_order=3)
    basis = MonomialBasis.full(7, 2)
    fits = {kind: fit_variational(polycrank_task, D, basis, small, codistribution=pc.codistribution(),
                                  options=FitOptions(polynomials=kind)) for kind in ("legendre", "monomial")}
    legendre = fits["legendre"]
    assert legendre.system.polynomials == "legendre" and legendre.augmenter.metadata["polynomials"] == "legendre"
    rule7 = small.with_faces({0: "both", 1: "both", 4: "upper"})
    total = 0.0
    for pts, w in rule7.chunks(D, range(7), chunk_size=1 << 17):
        diff = legendre.augmenter.differential(pts)[:, 0] - pc.omega(pts)
        total += np.sum(w * np.sum(diff**2, axis=1))
    assert abs(total / legendre.error - 1) < 1e-9
    mono = fits["monomial"].augmenter.coefficients
    assert np.allclose(legendre.augmenter.coefficients, mono, rtol=1e-8, atol=1e-9 * np.abs(mono).max())
    assert legendre.condition < 1e-2 * fits["monomial"].condition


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
    fit = fit_variational(polycrank_task, pc.region_d(), MonomialBasis.full(7, 2), SobolRule(1 << 15),
                          options=FitOptions(leaf=(3,)))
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



# ------------------------------------------------------------------ leaf chosen over the region


XARM7_CENTER = np.array([0.515, -0.174, -0.053, 0.526, 0.289, 0.539, 0.412])  # its regular reference, rounded


def test_fit_without_a_leaf_chooses_one_the_inspection_accepts():
    """xArm7, ±0.5 rad: the best-scored leaf (x3) meets a singular set inside the box,
    the fit falls back to the next (x1) and says so in its codistribution's leaf."""
    from extjac.augmenters.region_check import regular_codistribution

    xarm = extjac.load_robot("xarm7")
    task = extjac.FrameTaskMap(xarm, "link_eef", "zxz")
    region = Region.around(XARM7_CENTER, 0.5, xarm.lower_limits, xarm.upper_limits)
    chosen = regular_codistribution(task, region)
    assert chosen.choice.leaf == (2,) and [leaf for leaf, _ in chosen.rejected] == [(2,)]
    assert chosen.codistribution.leaf == (0,)
    fit = fit_variational(task, region, MonomialBasis.full(7, 1), CHEAP)
    assert fit.augmenter.metadata["leaf"] == [1] and fit.system.report == chosen.report
    with pytest.raises(RegionError, match="singular"):
        # the user's choice is kept
        fit_variational(task, region, MonomialBasis.full(7, 1), CHEAP, options=FitOptions(leaf=(2,)))


def test_a_given_inspection_is_not_repeated_and_gives_the_same_fit(polycrank_task):
    from extjac.augmenters.region_check import RegularCodistribution, inspect_region

    report = inspect_region(pc.codistribution(), pc.region_d())
    basis = MonomialBasis.full(7, 1)
    a = fit_variational(polycrank_task, pc.region_d(), basis, CHEAP, codistribution=pc.codistribution())
    b = fit_variational(polycrank_task, pc.region_d(), basis, CHEAP,
                        codistribution=RegularCodistribution(pc.codistribution(), report))
    assert np.array_equal(a.augmenter.coefficients, b.augmenter.coefficients) and b.system.report is report


def test_exact_stiffness_skips_the_zero_terms_and_equals_the_dense_sum():
    """M = Σ_j c_j c_jᵀ ∘ moments, restricted to the monomials containing x_j: the same
    numbers, bit for bit, as the sum over all K² pairs."""
    from extjac.augmenters.ritz import _exact_stiffness

    rng = np.random.default_rng(3)
    lo = rng.uniform(-1, 0, size=6)
    hi = lo + rng.uniform(0.2, 2, size=6)
    for degree in (1, 2, 3):
        E = MonomialBasis.full(6, degree).exponents
        dense = np.zeros((E.shape[0], E.shape[0]))
        for j in range(6):
            c = E[:, j].astype(float)
            lowered = E.copy()
            lowered[:, j] = np.maximum(lowered[:, j] - 1, 0)
            dense += np.outer(c, c) * box_moments(lowered[:, None, :] + lowered[None, :, :], lo, hi)
        assert np.array_equal(_exact_stiffness(E, lo, hi), dense)


def test_ritz_condition_is_computed_once(eq28_fit):
    system = eq28_fit.system
    assert system.condition is system.condition and system.condition == eq28_fit.condition


def test_fit_of_a_fifteen_joint_chain(tmp_path):
    """15 joints, a 6-D task (r = 9): leaf chosen among C(15, 6) = 5005 by greedy
    choices and swaps, the region inspected on lines, Sobol points over the 13
    coordinates ω depends on; the fitted map is an extended Jacobian there."""
    from chain_robot import load_chain

    robot = load_chain(tmp_path)
    task = extjac.FrameTaskMap(robot, "tool", "zxz")
    region = Region.around(task.reference, 0.2, robot.lower_limits, robot.upper_limits)
    fit = fit_variational(task, region, MonomialBasis.full(15, 1), SobolRule(1 << 10))
    assert fit.augmenter.r == 9 and fit.system.report.design == "lines" and fit.relative_error < 1
    X = region.lower + region.widths * np.random.default_rng(4).uniform(size=(5, 15))
    J = task.jacobian(X)
    JE = ExtendedJacobian(fit.augmenter).matrix(X, J)
    assert np.max(np.abs(J @ JE - np.eye(6))) <= 1e-8


# --------------------------------------------------------------- memory and arguments
@pytest.mark.parametrize(
    ("change", "error", "message"),
    [
        ({"chunk_size": 0}, "InvalidValueError", "chunk_size must be an integer in [1, 16777216], got 0"),
        ({"cond_max": float("nan")}, "InvalidValueError", "cond_max must be a finite number ≥ 1.0, got nan"),
        ({"label": ""}, "InvalidValueError", "label must be a non-empty string"),
        ({"progress": "yes"}, "InvalidValueError", "progress must be a callable, True, False or None"),
        ({"rule": "gauss"}, "InvalidValueError", "rule must be a QuadratureRule or None, got str"),
        ({"region": ((0, 1),) * 7}, "InvalidValueError", "region must be a Region, got tuple"),
        ({"basis": MonomialBasis.full(6, 2)}, "FitError", "the basis is in 6 coordinates, the robot has 7"),
    ],
)
def test_fit_arguments_are_checked_before_any_work(polycrank_task, change, error, message):
    from extjac import errors

    args = {"region": pc.region_d(), "basis": MonomialBasis.full(7, 2), "codistribution": pc.codistribution()}
    options = {key: change.pop(key) for key in ("chunk_size", "cond_max", "label") if key in change}
    args.update(change)
    region, basis = args.pop("region"), args.pop("basis")
    with pytest.raises(getattr(errors, error)) as err:
        fit_variational(polycrank_task, region, basis, options=FitOptions(**options), **args)
    assert message in str(err.value)


def test_a_tensor_rule_too_large_for_the_region_is_refused_before_integrating(polycrank_task):
    from extjac.errors import InvalidValueError
    from extjac.quadrature import GaussRule

    message = r"the gauss rule would have 1e\+15 points over 5 coordinate\(s\) \(1000 nodes per coordinate\)"
    with pytest.raises(InvalidValueError, match=message):
        fit_variational(polycrank_task, pc.region_d(), MonomialBasis.full(7, 2), GaussRule(1000),
                        codistribution=pc.codistribution())
