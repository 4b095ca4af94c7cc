"""The Legendre basis of the Ritz fit (extjac.augmenters.legendre) against independent
quadrature and numpy.polynomial.legendre."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from numpy.polynomial import legendre as npleg

from extjac.augmenters.legendre import (
    check_lower_set,
    legendre_dependent_values,
    legendre_gradient_terms,
    legendre_stiffness,
    legendre_to_monomials,
)
from extjac.augmenters.monomials import MonomialBasis
from extjac.augmenters.ritz import _exact_stiffness
from extjac.errors import FitError

#: The Panda-like box: half-width 0.5 around a typical configuration (rad).
PANDA_CENTRE = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8])


def _box(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A box away from 0 with unequal widths."""
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-2.0, 1.0, n)
    return lo, lo + rng.uniform(0.3, 1.5, n)


def _factor(e: int, s: np.ndarray, derivative: bool) -> np.ndarray:
    """P_e(s) or P'_e(s) by numpy (independent of the module's recurrences)."""
    p = npleg.Legendre.basis(e)
    return (p.deriv() if derivative else p)(s)


def _gradients(E: np.ndarray, X: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """∇L_k at points X (N, n) by numpy, shape (N, K, n)."""
    w = hi - lo
    S = (2.0 * X - lo - hi) / w
    K, n = E.shape
    out = np.empty((X.shape[0], K, n))
    for k, j in itertools.product(range(K), range(n)):
        f = np.ones(X.shape[0])
        for i in range(n):
            f = f * _factor(int(E[k, i]), S[:, i], i == j)
        out[:, k, j] = f * 2.0 / w[j]
    return out


def _values(E: np.ndarray, X: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """L_k at points X (N, n) by numpy, shape (N, K)."""
    S = (2.0 * X - lo - hi) / (hi - lo)
    return np.stack([np.prod([_factor(int(e), S[:, i], False) for i, e in enumerate(row)], axis=0) for row in E], 1)


def _gauss_grid(lo: np.ndarray, hi: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Tensor Gauss–Legendre nodes (m per coordinate) and weights over the box."""
    t, wt = npleg.leggauss(m)
    axes = [0.5 * (lo[i] + hi[i]) + 0.5 * (hi[i] - lo[i]) * t for i in range(lo.size)]
    weights = [0.5 * (hi[i] - lo[i]) * wt for i in range(lo.size)]
    X = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    W = np.prod(np.stack([g.ravel() for g in np.meshgrid(*weights, indexing="ij")], axis=1), axis=1)
    return X, W


@pytest.mark.parametrize(("n", "degree"), [(1, 5), (2, 4), (3, 3)])
def test_stiffness_matches_gauss_quadrature(n: int, degree: int) -> None:
    E = MonomialBasis.full(n, degree).exponents
    lo, hi = _box(n, seed=n)
    X, W = _gauss_grid(lo, hi, degree + 2)  # exact for the degree-2(degree−1) products per coordinate
    D = _gradients(E, X, lo, hi)
    expected = np.einsum("p,pkj,plj->kl", W, D, D)
    M = legendre_stiffness(E, lo, hi)
    np.testing.assert_allclose(M, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    # sparse: a pair couples only if the rows differ in at most one coordinate
    differ = np.count_nonzero(E[:, None, :] != E[None, :, :], axis=2)
    assert np.all(M[differ > 1] == 0.0)


def test_stiffness_of_non_full_rows_and_constant() -> None:
    E = np.array([[0, 0], [3, 0], [1, 2], [0, 2], [2, 2], [3, 2]])
    lo, hi = np.array([0.5, -3.0]), np.array([0.9, -1.0])
    X, W = _gauss_grid(lo, hi, 6)
    D = _gradients(E, X, lo, hi)
    expected = np.einsum("p,pkj,plj->kl", W, D, D)
    np.testing.assert_allclose(legendre_stiffness(E, lo, hi), expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def _omega(X: np.ndarray) -> np.ndarray:
    """A smooth made-up ω (r = 2, n = 4) depending only on x1 and x3 (0-based 0, 2), with
    components along every coordinate."""
    a, c = X[:, 0], X[:, 2]
    return np.stack(
        [
            np.stack([np.sin(a), np.cos(c) * a, np.exp(0.3 * a * c), 1.0 + c**2], axis=1),
            np.stack([np.cos(a + c), np.ones_like(a), np.sin(2 * c) - a, a * c], axis=1),
        ],
        axis=1,
    )


def test_gradient_terms_give_direct_quadrature_of_load_vector() -> None:
    n, dep, ind = 4, [0, 2], [1, 3]
    E = MonomialBasis.full(n, 3).exponents
    lo, hi = _box(n, seed=7)
    # direct: N_ik = ∫ ∇L_k·ω_i over the whole box (Gauss: exact in x2, x4; 16 nodes for the smooth ω)
    X, W = _gauss_grid(lo, hi, 16)
    expected = np.einsum("p,pkj,pij->ik", W, _gradients(E, X, lo, hi), _omega(X))
    # via the terms: G_a = ∫ F_a ω dx_dep on the dep nodes only, ind coordinates exactly
    terms = legendre_gradient_terms(E, dep, ind, lo, hi)
    assert np.all(terms.ind_moment != 0.0)
    Xd, Wd = _gauss_grid(lo[dep], hi[dep], 16)
    Xfull = np.zeros((Xd.shape[0], n))
    Xfull[:, dep] = Xd
    F = legendre_dependent_values(Xd, terms.dep_alphas, lo[dep], hi[dep])
    G = np.einsum("p,pa,prj->arj", Wd, F, _omega(Xfull))
    N = np.zeros((2, E.shape[0]))
    np.add.at(N.T, terms.k, (terms.coefficient * terms.ind_moment)[:, None] * G[terms.which, :, terms.j])
    np.testing.assert_allclose(N, expected, rtol=0, atol=1e-12 * np.abs(expected).max())
    # the terms kept are exactly the nonzero ones: e.g. x2^2 (even in an ind coordinate) has none
    x2sq = int(np.flatnonzero((E == [0, 2, 0, 0]).all(axis=1))[0])
    assert x2sq not in terms.k
    assert np.abs(expected[:, x2sq]).max() < 1e-12 * np.abs(expected).max()


def test_gradient_terms_without_dependent_coordinates() -> None:
    E = MonomialBasis.full(2, 3).exponents
    lo, hi = np.array([0.0, 1.0]), np.array([2.0, 1.5])
    terms = legendre_gradient_terms(E, [], [0, 1], lo, hi)
    # ∫ ∂_j L_k = 2 Π_{i≠j} w_i for L_k = P_e(s_j) with e odd, else 0
    kept = {(tuple(E[k].tolist()), int(j)) for k, j in zip(terms.k, terms.j, strict=True)}
    assert kept == {((1, 0), 0), ((3, 0), 0), ((0, 1), 1), ((0, 3), 1)}
    assert terms.dep_alphas.shape == (1, 0)
    np.testing.assert_allclose(sorted(terms.ind_moment), sorted([2 * 0.5, 2 * 0.5, 2 * 2.0, 2 * 2.0]))


def test_dependent_values_match_numpy_legendre() -> None:
    rng = np.random.default_rng(3)
    lo, hi = np.array([-2.7, 1.5, 0.1]), np.array([-1.7, 2.5, 0.4])
    pts = rng.uniform(lo, hi, (200, 3))
    codes = rng.integers(0, 14, (40, 3))  # degrees 0..6, with and without the derivative flag
    S = (2.0 * pts - lo - hi) / (hi - lo)
    expected = np.ones((200, 40))
    for a, c in itertools.product(range(40), range(3)):
        e, d = divmod(int(codes[a, c]), 2)
        expected[:, a] *= _factor(e, S[:, c], bool(d)) * (2.0 / (hi[c] - lo[c]) if d else 1.0)
    got = legendre_dependent_values(pts, codes, lo, hi)
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13 * np.abs(expected).max())


def _monomial_gradients(E: np.ndarray, X: np.ndarray) -> np.ndarray:
    """∇x^{E_k} at X, shape (N, K, n), directly."""
    out = np.empty((X.shape[0], *E.shape))
    for j in range(E.shape[1]):
        lowered = E.copy()
        lowered[:, j] = np.maximum(lowered[:, j] - 1, 0)
        out[:, :, j] = E[:, j] * np.prod(X[:, None, :] ** lowered[None], axis=2)
    return out


@pytest.mark.parametrize(("degree", "constant"), [(3, False), (4, True)])
def test_monomial_conversion_is_the_same_map(degree: int, constant: bool) -> None:
    n = 7
    E = MonomialBasis.full(n, degree, min_degree=0 if constant else 1).exponents
    lo, hi = PANDA_CENTRE - 0.5, PANDA_CENTRE + 0.5
    rng = np.random.default_rng(degree)
    F = rng.standard_normal((2, E.shape[0]))
    G = legendre_to_monomials(E, F, lo, hi)
    X = rng.uniform(lo, hi, (50, n))
    diff = _values(E, X, lo, hi) @ F.T - np.prod(X[:, None, :] ** E[None], axis=2) @ G.T  # (N, r)
    spread = np.abs(diff - diff[0]).max()
    assert spread < 1e-9 * np.abs(_values(E, X, lo, hi) @ F.T).max()
    if constant:  # the constant goes to the zero row: the values agree too
        assert np.abs(diff).max() < 1e-9 * np.abs(_values(E, X, lo, hi) @ F.T).max()
    grad_leg = np.einsum("ik,pkj->pij", F, _gradients(E, X, lo, hi))
    grad_mono = np.einsum("ik,pkj->pij", G, _monomial_gradients(E, X))
    assert np.abs(grad_leg - grad_mono).max() <= 1e-10 * np.abs(grad_leg).max()
    # 1-D coefficients give the 1-D row
    np.testing.assert_allclose(legendre_to_monomials(E, F[0], lo, hi), G[0], rtol=1e-13, atol=0)


def test_monomial_conversion_refuses_a_non_lower_set() -> None:
    E = np.array([[1, 0], [2, 1], [0, 1]])  # x1^2*x2 needs x1^2 and x1*x2
    with pytest.raises(FitError, match=r"monomial x1\*x2 is missing \(it is below x1\^2\*x2\)"):
        legendre_to_monomials(E, np.ones(3), np.zeros(2), np.ones(2))
    with pytest.raises(FitError, match="repeated"):
        legendre_to_monomials(np.array([[1, 0], [1, 0]]), np.ones(2), np.zeros(2), np.ones(2))
    with pytest.raises(FitError, match="widths"):
        legendre_stiffness(np.array([[1, 0]]), np.zeros(2), np.array([1.0, 0.0]))


def test_the_lower_set_check_is_the_conversions() -> None:
    """check_lower_set refuses what the conversion refuses, with the same message, and
    passes a full basis (with or without its constant)."""
    with pytest.raises(FitError, match=r"monomial x1\*x2 is missing \(it is below x1\^2\*x2\)"):
        check_lower_set(np.array([[1, 0], [2, 1], [0, 1]]))
    with pytest.raises(FitError, match="repeated"):
        check_lower_set(np.array([[1, 0], [1, 0]]))
    check_lower_set(MonomialBasis.full(4, 3).exponents)
    check_lower_set(MonomialBasis.full(3, 2, min_degree=0).exponents)


def test_condition_panda_like_degree_5() -> None:
    E = MonomialBasis.full(7, 5).exponents
    lo, hi = PANDA_CENTRE - 0.5, PANDA_CENTRE + 0.5
    cond_mono = np.linalg.cond(_exact_stiffness(E, lo, hi))
    cond_leg = np.linalg.cond(legendre_stiffness(E, lo, hi))
    # measured: monomials 5.4e12, Legendre 293 (a ratio of 1.9e10)
    assert cond_leg < 3e3
    assert cond_mono > 1e8 * cond_leg
