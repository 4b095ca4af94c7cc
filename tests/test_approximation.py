"""E(h) of any augmenter by direct quadrature: against the Ritz functional, and for the geometric design."""

from __future__ import annotations

import numpy as np
import pytest

from extjac import polycrank as pc
from extjac.augmenters.approximation import approximation_error
from extjac.augmenters.polynomial import MonomialBasis
from extjac.augmenters.variational import assemble_ritz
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
