"""1-D Gauss–Legendre nodes and weights, plain and graded."""

from __future__ import annotations

import numpy as np
import pytest

from extjac.errors import InvalidValueError
from extjac.quadrature import GradedGaussRule, gauss_legendre, graded_gauss_legendre


def test_gauss_legendre_is_exact_for_polynomials():
    nodes, weights = gauss_legendre(0.5, 2.0, 4, pieces=3)
    for p in range(8):  # 4 nodes: exact to degree 7
        assert np.isclose(np.sum(weights * nodes**p), (2.0 ** (p + 1) - 0.5 ** (p + 1)) / (p + 1), rtol=1e-13)


@pytest.mark.parametrize("toward", ["lower", "upper", "both"])
def test_graded_rule_resolves_a_near_singularity(toward):
    eps = 1e-3
    nodes, weights = graded_gauss_legendre(0.0, 1.0, 4, 7, 0.35, toward)
    assert np.isclose(weights.sum(), 1.0) and np.all(np.diff(nodes) > 0)
    assert nodes.min() > 0 and nodes.max() < 1
    f = {"lower": lambda x: 1 / (x + eps), "upper": lambda x: 1 / (1 - x + eps),
         "both": lambda x: 1 / (x + eps) + 1 / (1 - x + eps)}[toward]
    exact = np.log((1 + eps) / eps) * (2 if toward == "both" else 1)
    graded_error = abs(np.sum(weights * f(nodes)) / exact - 1)
    assert graded_error < 1e-4
    plain_n, plain_w = gauss_legendre(0.0, 1.0, nodes.size)
    # as many points, not graded: at least ten times worse
    assert abs(np.sum(plain_w * f(plain_n)) / exact - 1) > 10 * graded_error


def test_graded_rule_bad_parameters():
    with pytest.raises(InvalidValueError, match="ratio must be in"):
        GradedGaussRule(ratio=1.5)
    with pytest.raises(InvalidValueError, match="toward"):
        graded_gauss_legendre(0, 1, 4, 3, 0.3, "middle")
