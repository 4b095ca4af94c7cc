r"""A well-conditioned basis for the Ritz fit: tensor Legendre polynomials scaled to the box.

With monomials φ_k = x^{E_k} the Ritz matrix M of :mod:`~extjac.augmenters.ritz`
is a Hilbert-like Gram matrix whose condition number explodes with the degree, the
more so when the box D = [lo, hi] is far from 0 and narrow. The same polynomial space
is spanned by

.. math::  L_k(x) = \prod_j P_{E_{kj}}(s_j),\qquad s_j = \frac{2 x_j - lo_j - hi_j}{hi_j - lo_j} \in [-1, 1],

with the Legendre polynomials P_e, over the same exponent rows E (K, n) (so
``MonomialBasis.full(n, d).exponents`` gives the Legendre basis of total degree 1..d).
Their orthogonality on [−1, 1],

.. math::  \int_{-1}^{1} P_a P_b\, ds = \frac{2\,\delta_{ab}}{2a + 1},\qquad
           \int_{-1}^{1} P'_a P'_b\, ds = \begin{cases} m(m+1), & m = \min(a, b),\ a + b \text{ even} \\
           0, & \text{otherwise,} \end{cases}

makes M sparse and close to diagonal (:func:`legendre_stiffness`). The functions here
mirror the private ones of :mod:`~extjac.augmenters.ritz` (``_exact_stiffness``,
``_gradient_terms``, ``_monomials``) so a fit can use either basis; the fitted map is
written back in monomials by :func:`legendre_to_monomials`.

Units: x in the joint coordinates (rad or m), w_j = hi_j − lo_j in the same units,
ds_j/dx_j = 2/w_j.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.polynomial import legendre as npleg
from scipy.special import comb

from ..errors import FitError
from .monomials import _monomial_name
from .ritz_moments import GradientTerms, factor_products

__all__ = [
    "check_lower_set",
    "legendre_dependent_values",
    "legendre_gradient_terms",
    "legendre_stiffness",
    "legendre_to_monomials",
]


def _widths(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """w = hi − lo, refused unless finite and positive (the map to s divides by it)."""
    w = np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)
    if not np.all(np.isfinite(w) & (w > 0)):
        raise FitError(f"the box must have finite positive widths hi - lo, got {w.tolist()}")
    return w


def _derivative_gram(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """∫_{−1}^{1} P'_a P'_b ds = m(m+1), m = min(a, b), when a + b is even, else 0 (elementwise)."""
    m = np.minimum(a, b).astype(float)
    return np.where((a + b) % 2 == 0, m * (m + 1.0), 0.0)


def legendre_stiffness(E: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    r"""M_kl = Σ_j ∫_D ∂_j L_k ∂_j L_l dx, exactly, shape (K, K).

    With ∂_j L_k = (2/w_j) P'_{E_kj}(s_j) Π_{i≠j} P_{E_ki}(s_i) and dx = Π_i (w_i/2) ds_i,

    .. math::  M_{kl} = \sum_j [E_{k,\neg j} = E_{l,\neg j}]\; \frac{2}{w_j}\,
               D(E_{kj}, E_{lj}) \prod_{i \ne j} \frac{w_i}{2 E_{ki} + 1},

    D the derivative Gram above: a pair couples only when its rows agree outside one
    coordinate j (the diagonal through every j). Per j the rows are grouped by their
    other exponents (a sort), and pairs are taken within groups (at most max E + 1
    rows each), so the cost is K log K per coordinate, not K² n.

    Args:
        E: The exponent rows, shape (K, n), non-negative integers.
        lo, hi: The box, shape (n,).

    Raises:
        FitError: A width hi − lo that is not finite and positive.
    """
    E = np.asarray(E, dtype=np.int64)
    K, n = E.shape
    w = _widths(lo, hi)
    # Π_i w_i/(2E_ki+1) over all i; the factor of coordinate j is divided out below
    mass = w[None, :] / (2.0 * E + 1.0)
    full = np.prod(mass, axis=1)
    M = np.zeros((K, K))
    for j in range(n):
        others = np.delete(E, j, axis=1)
        order = np.lexsort(others.T[::-1]) if n > 1 else np.arange(K)
        key = others[order]
        starts = np.ones(K, dtype=bool)
        starts[1:] = np.any(key[1:] != key[:-1], axis=1)
        group = np.cumsum(starts)
        weight = full / mass[:, j] * (2.0 / w[j])
        for offset in range(int(np.max(np.bincount(group))) if K else 0):
            # pairs (p, p + offset) in sorted order within one group; both orders are added
            p = np.flatnonzero(group[: K - offset] == group[offset:])
            row, col = order[p], order[p + offset]
            value = weight[row] * _derivative_gram(E[row, j], E[col, j])
            M[row, col] += value
            if offset:
                M[col, row] += value
    return M


def legendre_gradient_terms(
    E: np.ndarray, dep: Sequence[int], ind: Sequence[int], lo: np.ndarray, hi: np.ndarray
) -> GradientTerms:
    """The gradient terms of the Legendre basis with exponents E (K, n), split dep / ind.

    N_ik = Σ_terms coefficient · ind_moment · G[which, i, j] with
    G_a = ∫ F_a(x_dep) ω dx_dep.

    A term (k, j) is (2/w_j) P'_{E_kj}(s_j) Π_{i≠j} P_{E_ki}(s_i). Its independent
    factor integrates exactly over the ind coordinates (ω does not depend on them):
    ∫ P_e(s_i) dx_i = w_i δ_{e0} and ∫ (2/w_j) P'_e(s_j) dx_j = P_e(1) − P_e(−1) = 2 for
    e odd, 0 for e even; terms where it vanishes are dropped. Its dependent factor
    F_a(x_dep) = Π_{i∈dep} (P_e(s_i) or (2/w_i) P'_e(s_i)) is row ``which`` of
    ``dep_alphas``, integer codes per dep coordinate: **code = 2 e + d**, e the
    Legendre degree and d = 1 for the derivative factor (2/w_i) P'_e, 0 for P_e.
    The coefficient is 1: the chain-rule factor 2/w_j is in the ind or the dep factor.

    Args:
        E: The exponent rows, shape (K, n).
        dep, ind: 0-based coordinates ω depends on, and the others (a partition of 0..n−1).
        lo, hi: The box, shape (n,).

    Raises:
        FitError: A width hi − lo that is not finite and positive.
    """
    E = np.asarray(E, dtype=np.int64)
    _widths(lo, hi)
    dep, ind = list(dep), list(ind)
    terms_k, terms_j = np.nonzero(E > 0)
    rows = E[terms_k]
    flags = np.zeros_like(rows)
    flags[np.arange(terms_k.size), terms_j] = 1
    # ind factor: w_i for an undifferentiated P_0, 2 for a differentiated odd P_e, else 0
    w = np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)
    ind_rows, ind_flags = rows[:, ind], flags[:, ind]
    plain = np.where(ind_rows == 0, w[ind][None, :], 0.0)
    derived = np.where(ind_rows % 2 == 1, 2.0, 0.0)
    ind_moment = np.prod(np.where(ind_flags == 1, derived, plain), axis=1)
    keep = ind_moment != 0.0
    source, codes, coefficient = _plain_factors(terms_j[keep], rows[keep][:, dep], dep, w)
    if codes.shape[1] == 0:
        # no dependent coordinate: one empty factor F = 1 shared by every term
        dep_alphas, which = np.zeros((1 if codes.shape[0] else 0, 0), dtype=np.int64), np.zeros(codes.shape[0], int)
    else:
        dep_alphas, which = np.unique(codes, axis=0, return_inverse=True)
    return GradientTerms(terms_k[keep][source], terms_j[keep][source], coefficient, ind_moment[keep][source],
                         dep_alphas, np.asarray(which).reshape(-1))


def _plain_factors(
    j: np.ndarray, dep_rows: np.ndarray, dep: list[int], w: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The terms' dependent factors as products of P_e alone: a derivative factor
    (2/w_j) P'_e(s_j) along a dependent coordinate is Σ (2/w_j)(2q+1) P_q(s_j) over
    q = e − 1, e − 3, … ≥ 0, one term each.

    Without this, the factors with a derivative would be distinct from those without,
    and there would be several times as many moments of ω to sum (36 instead of 6
    factors for POLYCRANK's degree 2, whose monomials have 6); with it they are the
    Legendre products of the monomials' own exponents.

    Args:
        j: Each term's differentiated coordinate, shape (T,).
        dep_rows: Each term's exponents along the dependent coordinates, shape (T, d).
        dep: The dependent coordinates.
        w: The box's widths, shape (n,).

    Returns:
        (the source term of each new term (T',), codes 2q of the new terms (T', d), their
        coefficients (T',)).
    """
    position = {c: i for i, c in enumerate(dep)}
    col = np.array([position.get(int(c), -1) for c in j], dtype=np.int64)
    e = np.zeros(j.size, dtype=np.int64)
    along = np.flatnonzero(col >= 0)
    e[along] = dep_rows[along, col[along]]
    count = np.where(col >= 0, (e + 1) // 2, 1)  # a P'_e along ind stays one term
    source = np.repeat(np.arange(j.size), count)
    step = np.arange(source.size) - np.repeat(np.cumsum(count) - count, count)  # 0, 1, ... within a term
    codes = 2 * dep_rows[source]
    coefficient = np.ones(source.size)
    derived = col[source] >= 0
    q = e[source] - 1 - 2 * step
    rows, cols = np.flatnonzero(derived), col[source][derived]
    codes[rows, cols] = 2 * q[derived]
    coefficient[derived] = 2.0 / w[j[source][derived]] * (2 * q[derived] + 1)
    return source, codes, coefficient


def legendre_dependent_values(
    pts: np.ndarray, dep_alphas: np.ndarray, lo_dep: np.ndarray, hi_dep: np.ndarray
) -> np.ndarray:
    """The dependent factors F_a at points, shape (N, A), one coordinate at a time.

    Per coordinate, P_0..P_top at s by (m+1) P_{m+1} = (2m+1) s P_m − m P_{m−1} and
    P'_{m+1} = P'_{m−1} + (2m+1) P_m, tabulated as columns 2e (P_e) and 2e + 1
    ((2/w) P'_e), so the codes index the table directly; no (N, A, d) intermediate.

    Args:
        pts: Points in x, shape (N, d), d = len(dep).
        dep_alphas: Codes 2e + d, shape (A, d) (see :func:`legendre_gradient_terms`).
        lo_dep, hi_dep: The box over the dep coordinates, shape (d,).

    Raises:
        FitError: A width hi − lo that is not finite and positive.
    """
    pts = np.asarray(pts, dtype=float)
    dep_alphas = np.asarray(dep_alphas, dtype=np.int64)
    w = _widths(lo_dep, hi_dep)
    lo = np.asarray(lo_dep, dtype=float)

    def table(c: int, top: int) -> np.ndarray:
        s = 2.0 * (pts[:, c] - lo[c]) / w[c] - 1.0
        return np.ascontiguousarray(_legendre_table(s, top // 2, 2.0 / w[c]).T)

    return factor_products(pts.shape[0], dep_alphas, table)


def _legendre_table(s: np.ndarray, top: int, scale: float) -> np.ndarray:
    """Columns 2e = P_e(s) and 2e + 1 = scale · P'_e(s) for e = 0..top, shape (N, 2 top + 2)."""
    T = np.empty((s.size, 2 * top + 2))
    T[:, 0], T[:, 1] = 1.0, 0.0
    prev_p, prev_d = np.zeros_like(s), np.zeros_like(s)  # P_{−1}, P'_{−1} (never weighted)
    cur_p, cur_d = np.ones_like(s), np.zeros_like(s)
    for m in range(top):
        next_p = ((2 * m + 1) * s * cur_p - m * prev_p) / (m + 1)
        next_d = prev_d + (2 * m + 1) * cur_p
        prev_p, cur_p, prev_d, cur_d = cur_p, next_p, cur_d, next_d
        T[:, 2 * m + 2], T[:, 2 * m + 3] = cur_p, scale * cur_d
    return T


def legendre_to_monomials(E: np.ndarray, F: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    r"""The map h = Σ_k f_k L_k in the monomials x^{E_k}: G with h − Σ_k g_k x^{E_k} constant.

    Each factor expands exactly, P_e(a x + b) = Σ_q l_{eq} (a x + b)^q
    = Σ_p (Σ_q l_{eq} C(q, p) a^p b^{q−p}) x^p with a = 2/w, b = −(lo + hi)/w and
    l_{eq} the power coefficients of P_e (``leg2poly``); L_k is then a sum over the
    exponents β ≤ E_k componentwise of Π_j c^{(j)}_{E_kj β_j} x^β. The constant
    (β = 0) goes to the zero row of E when there is one, else it is dropped (Dh
    ignores it).

    Args:
        E: The exponent rows, shape (K, n): a lower set apart from the zero row (every
            nonzero β ≤ some row is a row), without repeated rows.
        F: Legendre coefficients, shape (r, K) or (K,).
        lo, hi: The box, shape (n,).

    Returns:
        The monomial coefficients, shape (r, K) (or (K,) for a 1-D F).

    Raises:
        FitError: E is not a lower set (naming the first missing monomial and a row
            needing it), has a repeated row, F does not match, or a width is not
            finite and positive.
    """
    E = np.asarray(E, dtype=np.int64)
    K = E.shape[0]
    F_arr = np.asarray(F, dtype=float)
    F2 = np.atleast_2d(F_arr)
    if F2.ndim != 2 or F2.shape[1] != K:
        raise FitError(f"the coefficients have shape {F_arr.shape}, the basis {K} functions")
    coeffs = _power_coefficients(int(E.max()) if E.size else 0, lo, hi)  # (n, e, p)
    k, beta, value = _sub_exponents(E, coeffs)
    target = _row_index(E, beta, k)
    kept = target >= 0  # a constant without a zero row in E is dropped (Dh ignores it)
    T = np.zeros((K, K))
    np.add.at(T, (k[kept], target[kept]), value[kept])
    G = F2 @ T
    return G if F_arr.ndim == 2 else G[0]


def check_lower_set(E: np.ndarray) -> None:
    """Refuse exponent rows :func:`legendre_to_monomials` cannot write back: not a lower
    set apart from the zero row, or a repeated row (the same check, without building the
    K × K map).

    Raises:
        FitError: Naming the first missing monomial and a row needing it, or the repetition.
    """
    E = np.asarray(E, dtype=np.int64)
    top = int(E.max()) if E.size else 0
    k, beta, _ = _sub_exponents(E, np.ones((E.shape[1], top + 1, top + 1)))
    _row_index(E, beta, k)


def _power_coefficients(top: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """c[j, e, p]: coefficient of x_j^p in P_e((2 x_j − lo_j − hi_j)/w_j), shape (n, top+1, top+1)."""
    w = _widths(lo, hi)
    a = 2.0 / w
    b = -(np.asarray(lo, dtype=float) + np.asarray(hi, dtype=float)) / w
    L = np.zeros((top + 1, top + 1))  # L[e, q]: coefficient of s^q in P_e
    for e in range(top + 1):
        L[e, : e + 1] = npleg.leg2poly(np.eye(top + 1)[e, : e + 1])
    q = np.arange(top + 1)
    binom = comb(q[:, None], q[None, :])  # C(q, p), zero for p > q
    # (a s + b)^q = Σ_p C(q, p) a^p b^(q−p) x^p; b^(q−p) only where p ≤ q (0^0 = 1)
    shift = np.where(q[:, None] >= q[None, :], q[:, None] - q[None, :], 0)
    B = binom[None] * a[:, None, None] ** q[None, None, :] * b[:, None, None] ** shift[None]
    return np.einsum("eq,jqp->jep", L, B)


def _sub_exponents(E: np.ndarray, coeffs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every (k, β ≤ E_k) with the coefficient Π_j c[j, E_kj, β_j], grown one coordinate at a time.

    Returns:
        (k of shape (P,), β of shape (P, n), coefficient of shape (P,)).
    """
    K, n = E.shape
    k = np.arange(K)
    beta = np.zeros((K, n), dtype=np.int64)
    value = np.ones(K)
    for j in range(n):
        counts = E[k, j] + 1
        idx = np.repeat(np.arange(k.size), counts)
        # β_j = 0..E_kj within each repeated block
        step = np.arange(idx.size) - np.repeat(np.cumsum(counts) - counts, counts)
        k, beta, value = k[idx], beta[idx], value[idx]
        beta[:, j] = step
        value = value * coeffs[j, E[k, j], step]
    return k, beta, value


def _row_index(E: np.ndarray, beta: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The row of E equal to each β: the zero β → the zero row, or −1 when E has none.

    Raises:
        FitError: A nonzero β that is not a row (the first in basis order), or a repeated row.
    """
    K = E.shape[0]
    uniq, inverse = np.unique(np.concatenate([E, beta]), axis=0, return_inverse=True)
    inverse = np.asarray(inverse).reshape(-1)
    if np.unique(inverse[:K]).size != K:
        raise FitError("the basis has a repeated exponent row; the Legendre map to monomials is not unique")
    row_of = np.full(uniq.shape[0], -1)
    row_of[inverse[:K]] = np.arange(K)
    target = row_of[inverse[K:]]
    zero = ~np.any(beta, axis=1)
    missing = np.flatnonzero((target < 0) & ~zero)
    if missing.size:
        first = missing[0]
        raise FitError(
            f"the exponents are not a lower set: monomial {_monomial_name(beta[first])} is missing "
            f"(it is below {_monomial_name(E[k[first]])}); add it to write the Legendre fit in monomials"
        )
    return target
