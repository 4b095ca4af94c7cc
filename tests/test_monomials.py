"""Monomial bases: names, 0-based coordinates, gradients (augmenters/monomials.py)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from extjac.augmenters import MonomialBasis
from extjac.errors import AugmenterError, InvalidValueError, ShapeError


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


def test_a_basis_above_the_size_limit_is_refused_before_it_is_built():
    # 256 linear + 256·257/2 quadratic monomials = 33152, counted by hand
    with pytest.raises(AugmenterError, match=re.escape(
            "a full basis of degree 1..2 in 256 coordinates has 33152 monomials, above the limit of 8192 "
            "(MAX_BASIS_SIZE); lower the degree or use fewer coordinates")):
        MonomialBasis.full(256, 2)
    with pytest.raises(AugmenterError, match="has 10295471 monomials"):  # C(37, 7) − 1
        MonomialBasis.full(7, 30)
    assert len(MonomialBasis.full(7, 8)) == 6434  # C(15, 7) − 1: the largest `extjac fit --degree`
    assert len(MonomialBasis.full(3, 2, min_degree=0)) == 10 and MonomialBasis.full(3, 2, min_degree=0).names[0] == "1"
    assert MonomialBasis.full(3, 3, min_degree=3).names[:2] == ["x1^3", "x1^2*x2"]


@pytest.mark.parametrize("args, kwargs, fragment", [
    ((7, 65), {}, "degree must be at most 64 (the limit MAX_DEGREE), got 65"),
    ((7, 2.5), {}, "degree must be an integer, got 2.5"),
    ((7, "2"), {}, "degree must be an integer, got '2'"),
    ((True, 2), {}, "n must be an integer in [1, 256], got True"),
    ((300, 1), {}, "n must be an integer in [1, 256], got 300"),
    ((0, 1), {}, "n must be an integer in [1, 256], got 0"),
    ((7, 2), {"min_degree": 3}, "min_degree must be an integer in [0, 2], got 3"),
    ((7, 2), {"coordinates": "01"}, "coordinates must be 0-based indices in 0..6, got the string '01'"),
    ((7, 2), {"coordinates": [0.5]}, "coordinates must be 0-based indices in 0..6, got 0.5"),
    ((7, 2), {"coordinates": []}, "coordinates must be 0-based indices in 0..6, got none"),
    ((7, 2), {"coordinates": 3}, "coordinates must be 0-based indices in 0..6, got 3"),
])
def test_bad_full_basis_arguments(args, kwargs, fragment):
    with pytest.raises(AugmenterError, match=re.escape(fragment)):
        MonomialBasis.full(*args, **kwargs)


@pytest.mark.parametrize("names, n, fragment", [
    ("x1", 7, "monomial names must be a list of names, not the single string 'x1'"),
    ([1], 7, "monomial names must be strings, got 1"),
    ([], 7, "the basis has no monomials"),
    (["x1"] * 8193, 7, "the basis has more than 8192 monomials (the limit MAX_BASIS_SIZE)"),
    (["x1^65"], 7, "exponents must be 1..64 and the total degree at most 64"),
    (["x1^0"], 7, "exponents must be 1..64"),
    (["x1^40*x2^30"], 7, "the total degree at most 64"),
    (["x1^99999999999999999999999"], 7, "exponents must be 1..64"),
    (["x" + "9" * 50], 7, "coordinate x" + "9" * 37 + "... is not in x1..x7"),  # cut to 40 characters
    (["x1*" * 400 + "x1"], 7, "is longer than 1024 characters (the limit MAX_NAME_LENGTH)"),
    (["x1"], 7.5, "n must be an integer in [1, 256], got 7.5"),
    (["x1"], 1000, "n must be an integer in [1, 256], got 1000"),
])
def test_bad_names_and_limits(names, n, fragment):
    with pytest.raises(AugmenterError, match=re.escape(fragment)):
        MonomialBasis.from_names(names, n)


def test_the_exponent_limits_are_inclusive():
    assert MonomialBasis.from_names(["x1^64", "x1^32*x7^32"], 7).degree == 64
    assert MonomialBasis.from_names(["x256"], 256).exponents[0, 255] == 1


@pytest.mark.parametrize("exponents, fragment", [
    ([[1.5, 0]], "must be a (K, n) array of integers, got dtype float64"),
    ([[True, False]], "must be a (K, n) array of integers, got dtype bool"),
    ([["1", "0"]], "must be a (K, n) array of integers"),
    ([[1, -1]], "basis exponents must be non-negative, got -1"),
    ([1, 2], "got shape (2,)"),
    (np.zeros((0, 3), dtype=int), "got shape (0, 3)"),
    ([[10**30]], "must be a (K, n) array of integers, got dtype object"),
    ([[40, 30]], "each monomial must have total degree at most 64"),
])
def test_bad_exponent_arrays(exponents, fragment):
    with pytest.raises(AugmenterError, match=re.escape(fragment)):
        MonomialBasis(exponents)


def test_the_basis_keeps_its_own_copy_of_the_exponents():
    E = np.array([[1, 0], [0, 2]])
    basis = MonomialBasis(E)
    E[0, 0] = 5
    assert basis.names == ["x1", "x2^2"]
    assert MonomialBasis(np.array([[1.0, 0.0]])).names == ["x1"]  # integral floats are integers


def test_evaluation_checks_its_points():
    basis = MonomialBasis.from_names(["x1", "x1*x2^2"], 2)
    assert np.array_equal(basis.value([2.0, 3.0]), [2.0, 18.0])
    assert np.array_equal(basis.gradient([2.0, 3.0]), [[1.0, 0.0], [9.0, 12.0]])
    assert basis.value([[2.0, 3.0], [1.0, 1.0]]).shape == (2, 2)
    with pytest.raises(ShapeError, match="x: expected 2 values, got 3"):
        basis.value([1.0, 2.0, 3.0])
    with pytest.raises(InvalidValueError, match="x: all values must be finite, got nan"):
        basis.gradient([np.nan, 1.0])
