"""Monomial bases: names, 0-based coordinates, gradients (augmenters/monomials.py)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from extjac.augmenters import MonomialBasis
from extjac.errors import AugmenterError


def test_full_quadratic_basis_has_35_monomials():
    basis = MonomialBasis.full(7, 2)
    assert len(basis) == 35 and basis.degree == 2
    assert basis.names[:8] == ["x1", "x2", "x3", "x4", "x5", "x6", "x7", "x1^2"]
    assert basis.names[8] == "x1*x2" and basis.names[-1] == "x7^2"
    assert len(MonomialBasis.full(7, 3)) == 119
    assert MonomialBasis.full(7, 2, coordinates=[0, 1, 4]).names == [
        "x1", "x2", "x5", "x1^2", "x1*x2", "x1*x5", "x2^2", "x2*x5", "x5^2"]


@pytest.mark.parametrize("coordinates, bad", [([7], "[7]"), ([0, -1], "[-1]")])
def test_basis_coordinates_are_0_based(coordinates, bad):
    with pytest.raises(AugmenterError, match=re.escape(f"coordinates must be 0-based indices in 0..6, got {bad}")):
        MonomialBasis.full(7, 2, coordinates=coordinates)


def test_names_round_trip():
    basis = MonomialBasis.full(5, 3)
    assert MonomialBasis.from_names(basis.names, 5) == basis
    assert MonomialBasis.from_names(["x2*x1", "x3^2*x1", "1"], 3).names == ["x1*x2", "x1*x3^2", "1"]


@pytest.mark.parametrize("name, fragment", [
    ("y1", "invalid monomial name 'y1'"),
    ("x8", "coordinate x8 is not in x1..x7"),
    ("x0", "coordinate x0 is not in x1..x7"),
    ("x1**2", "invalid monomial name"),
    ("", "invalid monomial name"),
])
def test_bad_monomial_names(name, fragment):
    with pytest.raises(AugmenterError, match=fragment):
        MonomialBasis.from_names([name], 7)


def test_degree_zero_is_refused():
    with pytest.raises(AugmenterError, match="degree must be at least 1, got 0"):
        MonomialBasis.full(7, 0)


def test_gradient_at_zero_coordinates():
    basis = MonomialBasis.from_names(["x1", "x1^2", "x1*x2", "x2^3"], 2)
    g = basis.gradient(np.array([[0.0, 0.0]]))[0]
    assert np.array_equal(g, [[1, 0], [0, 0], [0, 0], [0, 0]])
    g = basis.gradient(np.array([[2.0, 3.0]]))[0]
    assert np.array_equal(g, [[1, 0], [4, 0], [3, 2], [0, 27]])
