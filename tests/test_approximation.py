"""E(h) of any augmenter by direct quadrature: against the Ritz functional, and for the geometric design."""

from __future__ import annotations

import numpy as np
import pytest

from extjac import polycrank as pc
from extjac.augmenters.approximation import approximation_error
from extjac.augmenters.polynomial import MonomialBasis
from extjac.augmenters.ritz import assemble_ritz
from extjac.codistribution import FunctionCodistribution
from extjac.errors import FitError
from extjac.quadrature import GradedGaussRule, Region


@pytest.fixture(scope="module")
def geo():
    return pc.geometric_augmenter()


def test_approximation_error_matches_the_ritz_functional():
    """Direct quadrature of E(h) (any augmenter) equals the Ritz quadratic form."""
    D = pc.region_d()
    rule = GradedGaussRule(order=3, layers=3, ratio=0.3, smooth_order=3)
    system = assemble_ritz(pc.codistribution(), D, MonomialBasis.full(7, 2), rule)
    direct = approximation_error(pc.eq28_augmenter(), pc.codistribution(), D, rule)
    assert abs(direct.error / system.error(pc.eq28_augmenter_coefficients_on(system.basis)) - 1) < 1e-9
    assert abs(direct.omega_norm_sq / system.omega_norm_sq - 1) < 1e-12
    assert direct.rule["faces"] == {"x1": "both", "x2": "both", "x5": "upper"}
    doc = direct.to_dict()
    assert doc["error"] == direct.error and doc["points"] == direct.points


def test_approximation_error_of_the_geometric_design(geo):
    """On the middle half of D the geometric design approximates ω better than Eq. 28
    (which is fitted to all of D, where the faces dominate), and both Dh methods give
    the same E(h)."""
    D = pc.region_d()
    mid = Region(D.lower + 0.25 * D.widths, D.upper - 0.25 * D.widths)
    e_geo = approximation_error(geo.with_dh("sensitivity"), pc.codistribution(), mid)
    e_fd = approximation_error(geo, pc.codistribution(), mid)
    e_eq28 = approximation_error(pc.eq28_augmenter(), pc.codistribution(), mid)
    assert abs(e_geo.error / e_fd.error - 1) < 1e-6
    assert 0 < e_geo.error < e_eq28.error


def test_augmenter_for_another_redundancy_is_refused():
    two_forms = FunctionCodistribution(lambda x: np.stack([pc.omega(x), pc.omega(x)], axis=1), 7, 2, (3, 4))
    with pytest.raises(FitError, match=r"augmenter \(n = 7, r = 1\) and omega \(n = 7, r = 2\) do not match"):
        approximation_error(pc.eq28_augmenter(), two_forms, pc.region_d())


# --------------------------------------------- E(h) with adaptive characteristics
def _middle_half() -> Region:
    D = pc.region_d()
    return Region(D.lower + 0.25 * D.widths, D.upper - 0.25 * D.widths)


def test_adaptive_error_equals_the_fixed_step_error_in_the_middle(geo):
    """Away from the faces RK4 with 16 steps is accurate, so the adaptive E(h) equals the
    design's own. With ∫‖ω‖² on the same GaussRule(4) the two differ only by the adaptive
    tolerance (rtol 1e-8 per step, a few 1e-8 in Dh; E ≈ 0.3 ∫‖ω‖² is a difference, so
    relative errors grow a few times: measured 1.2e-7)."""
    from extjac.augmenters.approximation import geometric_approximation_error
    from extjac.quadrature import GaussRule

    mid = _middle_half()
    fixed = approximation_error(geo.with_dh("sensitivity"), geo.codistribution, mid, GaussRule(4))
    adaptive = geometric_approximation_error(geo, mid, GaussRule(4), omega_rule=GaussRule(4))
    assert adaptive.error == pytest.approx(fixed.error, rel=1e-6)
    assert adaptive.omega_norm_sq == pytest.approx(fixed.omega_norm_sq, rel=1e-12)
    assert adaptive.excluded_fraction == 0.0 and adaptive.excluded_points == 0
    assert adaptive.points == fixed.points == 4**5
    # the default: ∫‖ω‖² on the fine graded rule, the cross terms as before
    split = geometric_approximation_error(geo, mid, GaussRule(4))
    shift = split.omega_norm_sq - adaptive.omega_norm_sq
    assert shift != 0.0
    assert split.error - adaptive.error == pytest.approx(shift, rel=1e-9, abs=1e-9 * fixed.error)
    assert split.excluded_fraction == 0.0


def _kept_error(design, region, rule, max_steps):
    """E over the points integrate_adaptive resolves, the excluded volume fraction, and the
    number of points, recomputed node by node (one batch; the rule over ω's coordinates)."""
    from extjac.augmenters.region_check import inspect_region

    report = inspect_region(design.codistribution, region)
    dep = list(report.dependent)
    rest = [j for j in range(region.n) if j not in dep]
    vol_rest = float(np.prod(region.widths[rest]))

    def nodes(r):
        pts, w = (np.concatenate(a) for a in zip(*r.with_faces(report.graded_faces).chunks(region, dep, 1 << 14),
                                                  strict=True))
        X = np.repeat(region.center[None], pts.shape[0], axis=0)
        X[:, dep] = pts
        return X, w

    X, w = nodes(rule)
    c = design.integrate_adaptive(X, rtol=1e-8, max_steps=max_steps)
    keep = c.resolved
    W, Dh = design.codistribution.value(X)[:, 0], c.Dh[:, 0]
    error = float(np.sum(w[keep] * np.sum((Dh[keep] - W[keep]) ** 2, 1))) * vol_rest
    fraction = float(np.sum(w[~keep])) * vol_rest / region.volume
    return error, fraction, int(np.count_nonzero(~keep)), X.shape[0]


def test_points_needing_too_many_steps_are_left_out_and_accounted():
    """Over all of D with the zero-leaf at D's centre, characteristics near the faces need
    more than 50 steps: they are excluded, and E is the rule's sum over the others (the fine
    rule's ∫_D ‖ω‖² is over all of D, so it is not used then)."""
    from extjac.augmenters.approximation import geometric_approximation_error

    D = pc.region_d()
    design = pc.geometric_augmenter(zero_leaf=D.center)
    rule = GradedGaussRule(order=2, layers=1, smooth_order=2)
    out = geometric_approximation_error(design, D, rule, max_steps=50)
    error, fraction, left_out, points = _kept_error(design, D, rule, 50)
    assert out.points == points and out.excluded_points == left_out > 0
    assert 0 < out.excluded_fraction < 1
    assert out.excluded_fraction == pytest.approx(fraction, rel=1e-12)
    assert np.isfinite(out.error) and out.error == pytest.approx(error, rel=1e-10)
    assert out.integration["largest_steps"] <= 50 and out.integration["omega_rule"].startswith("the same rule")


def test_a_zero_leaf_beyond_x5_pi_excludes_points_without_raising():
    """The zero-leaf at x5 = 3.4 > π: every characteristic from x5 in [2.6, 3.0] crosses the
    singular x5 = π (t x5 + (1 − t) 3.4 = π for some t in (0, 1)), so they are all left out."""
    from extjac.augmenters.approximation import geometric_approximation_error

    D = pc.region_d()
    lower, upper = D.lower.copy(), D.upper.copy()
    lower[4], upper[4] = 2.6, 3.0  # regular (x5 < π - 1e-3): the region check accepts it
    R = Region(lower, upper)
    c = R.center
    c[4] = 3.4
    with pytest.raises(FitError, match="every one of the 512 quadrature points was left out"):
        geometric_approximation_error(pc.geometric_augmenter(zero_leaf=c), R,
                                      GradedGaussRule(order=2, layers=1, smooth_order=2))
