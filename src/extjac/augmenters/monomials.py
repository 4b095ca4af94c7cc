r"""Monomials on n coordinates, named like ``x1``, ``x1^2``, ``x1*x3`` (1-based names,
factors in increasing order, ``1`` for the constant), and their gradients.

.. math::  \varphi_k(x) = \prod_j x_j^{e_{kj}},\qquad
           \frac{\partial \varphi_k}{\partial x_j} = e_{kj}\, x_j^{e_{kj}-1}\prod_{l\ne j} x_l^{e_{kl}}.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_points, describe, integer
from ..errors import AugmenterError, InvalidValueError

__all__ = ["MAX_BASIS_SIZE", "MAX_COORDINATES", "MAX_DEGREE", "MAX_NAME_LENGTH", "MonomialBasis"]

#: The most coordinates a basis may have: far above any robot's joint count.
MAX_COORDINATES = 256
#: The highest total degree of a monomial (so also the highest exponent).
MAX_DEGREE = 64
#: The most monomials in a basis (degree 8 in 7 coordinates has 6434): a Ritz fit
#: assembles a K × K matrix, so K bounds the memory of everything built on the basis.
MAX_BASIS_SIZE = 8192
#: The longest monomial name read (characters).
MAX_NAME_LENGTH = 1024

_FACTOR = re.compile(r"^x(\d+)(?:\^(\d+))?$")


class MonomialBasis:
    """Monomials φ_k(x) = Π_j x_j^{e_kj} on n coordinates.

    Args:
        exponents: Integer array (K, n) of non-negative exponents, one row a monomial;
            1 ≤ K ≤ :data:`MAX_BASIS_SIZE`, 1 ≤ n ≤ :data:`MAX_COORDINATES`, each row of
            total degree ≤ :data:`MAX_DEGREE`. A repeated row is allowed here (a fit
            reports its singular Ritz matrix); saved files refuse it.

    Raises:
        AugmenterError: Not an integer array of that shape, negative exponents, or a
            degree above the limit.
    """

    def __init__(self, exponents: ArrayLike):
        self.exponents = _exponent_array(exponents)

    # ------------------------------------------------------------------ construction
    @classmethod
    def full(
        cls,
        n: int,
        degree: int,
        coordinates: Sequence[int] | None = None,
        min_degree: int = 1,
    ) -> MonomialBasis:
        """All monomials of degree ``min_degree``..``degree`` in the chosen coordinates.

        Args:
            n: Number of coordinates.
            degree: Highest total degree (≥ 1).
            coordinates: 0-based indices 0..n−1 of the coordinates to use (default
                all n); e.g. ``[0, 2]`` gives monomials in x1 and x3.
            min_degree: Lowest total degree (default 1: no constant).

        Returns:
            The basis, ordered by degree, then lexicographically (x1 first). The
            monomial names stay 1-based (``x1`` is coordinate 0).

        Raises:
            AugmenterError: ``n`` not in 1..:data:`MAX_COORDINATES`, ``degree`` not in
                1..:data:`MAX_DEGREE`, ``min_degree`` not in 0..``degree``, a coordinate
                outside 0..n−1, or a basis of more than :data:`MAX_BASIS_SIZE` monomials
                (refused before anything is allocated).
        """
        n = _checked_int(n, "n", 1, MAX_COORDINATES)
        degree = _checked_int(degree, "degree", None, None)
        if degree < 1:
            raise AugmenterError(f"degree must be at least 1, got {degree}")
        if degree > MAX_DEGREE:
            raise AugmenterError(f"degree must be at most {MAX_DEGREE} (the limit MAX_DEGREE), got {degree}")
        min_degree = _checked_int(min_degree, "min_degree", 0, degree)
        coords = _coordinate_list(coordinates, n)
        size = full_basis_size(len(coords), degree, min_degree)
        if size > MAX_BASIS_SIZE:
            raise AugmenterError(
                f"a full basis of degree {min_degree}..{degree} in {len(coords)} coordinates has {size} monomials, "
                f"above the limit of {MAX_BASIS_SIZE} (MAX_BASIS_SIZE); lower the degree or use fewer coordinates"
            )
        rows = []
        for d in range(min_degree, degree + 1):
            for combo in itertools.combinations_with_replacement(coords, d):
                e = np.zeros(n, dtype=int)
                for c in combo:
                    e[c] += 1
                rows.append(e)
        return cls(np.array(rows))

    @classmethod
    def from_names(cls, names: Iterable[str], n: int) -> MonomialBasis:
        """A basis from monomial names such as ``x1``, ``x1^2``, ``x2*x5``, ``1``.

        Args:
            names: 1 to :data:`MAX_BASIS_SIZE` names (a list, not a single string).
            n: Number of coordinates, 1..:data:`MAX_COORDINATES`.

        Raises:
            AugmenterError: A name that is not a monomial in x1..xn, an exponent or
                degree above :data:`MAX_DEGREE`, no names or too many.
        """
        n = _checked_int(n, "n", 1, MAX_COORDINATES)
        if isinstance(names, (str, bytes)):
            raise AugmenterError(f"monomial names must be a list of names, not the single string {names!r}")
        try:
            # one more than the limit is enough to refuse, even for an endless iterable
            items = list(itertools.islice(names, MAX_BASIS_SIZE + 1))
        except TypeError:
            raise AugmenterError(f"monomial names must be a list of names, got {describe(names)}") from None
        if not items:
            raise AugmenterError("the basis has no monomials")
        if len(items) > MAX_BASIS_SIZE:
            raise AugmenterError(f"the basis has more than {MAX_BASIS_SIZE} monomials (the limit MAX_BASIS_SIZE)")
        return cls(np.array([_parse_monomial(name, n) for name in items]))

    # ------------------------------------------------------------------- properties
    @property
    def n(self) -> int:
        """Number of coordinates."""
        return self.exponents.shape[1]

    def __len__(self) -> int:
        return self.exponents.shape[0]

    @property
    def names(self) -> list[str]:
        """Monomial names, in basis order."""
        return [_monomial_name(e) for e in self.exponents]

    @property
    def degree(self) -> int:
        """Highest total degree."""
        return int(self.exponents.sum(axis=1).max())

    def __eq__(self, other: object) -> bool:
        return isinstance(other, MonomialBasis) and np.array_equal(self.exponents, other.exponents)

    def __repr__(self) -> str:
        return f"MonomialBasis(n={self.n}, K={len(self)}, degree={self.degree})"

    # ------------------------------------------------------------------- evaluation
    def value(self, x: ArrayLike) -> np.ndarray:
        """φ(x), shape (N, K), for points x of shape (N, n); shape (K,) for one point (n,).

        Raises:
            ShapeError: ``x`` is not of shape (n,) or (N, n).
            InvalidValueError: ``x`` holds NaN, inf or non-numbers.
        """
        pts, single = as_points(x, self.n, "x")
        phi = self._value(pts)
        return phi[0] if single else phi

    def _value(self, x: np.ndarray) -> np.ndarray:
        """:meth:`value` of points already checked, shape (N, n) (the augmenters' path)."""
        return np.prod(x[:, None, :] ** self.exponents[None, :, :], axis=2)

    def gradient(self, x: ArrayLike) -> np.ndarray:
        """∂φ_k/∂x_j, shape (N, K, n), for points x of shape (N, n); (K, n) for one point.

        ∂_j φ_k = e_kj x_j^(e_kj − 1) Π_{i<j} x_i^e_ki Π_{i>j} x_i^e_ki, the two products
        from exclusive cumulative products (no division, so x_j = 0 is fine).

        Raises:
            ShapeError: ``x`` is not of shape (n,) or (N, n).
            InvalidValueError: ``x`` holds NaN, inf or non-numbers.
        """
        pts, single = as_points(x, self.n, "x")
        grad = self._gradient(pts)
        return grad[0] if single else grad

    def _gradient(self, x: np.ndarray) -> np.ndarray:
        """:meth:`gradient` of points already checked, shape (N, n) (the augmenters' path)."""
        E = self.exponents
        powers = x[:, None, :] ** E[None, :, :]  # (N, K, n)
        ones = np.ones((*powers.shape[:2], 1))
        left = np.cumprod(np.concatenate([ones, powers[:, :, :-1]], axis=2), axis=2)
        right = np.cumprod(np.concatenate([ones, powers[:, :, :0:-1]], axis=2), axis=2)[:, :, ::-1]
        lowered = x[:, None, :] ** np.maximum(E - 1, 0)[None, :, :]
        return E[None, :, :] * lowered * left * right


def _monomial_name(e: np.ndarray) -> str:
    parts = []
    for j, p in enumerate(e):
        if p == 1:
            parts.append(f"x{j + 1}")
        elif p > 1:
            parts.append(f"x{j + 1}^{p}")
    return "*".join(parts) if parts else "1"


def full_basis_size(coordinates: int, degree: int, min_degree: int = 1) -> int:
    """The number of monomials of total degree min_degree..degree in ``coordinates`` variables.

    There are C(c + d, c) monomials of degree ≤ d in c variables, so the count is
    C(c + degree, c) − C(c + min_degree − 1, c) (exact integers, nothing allocated).
    """
    below = math.comb(coordinates + min_degree - 1, coordinates) if min_degree > 0 else 0
    return math.comb(coordinates + degree, coordinates) - below


def _checked_int(value: object, name: str, minimum: int | None, maximum: int | None) -> int:
    """:func:`~extjac._validation.integer`, raising :class:`AugmenterError`."""
    try:
        return integer(value, name, minimum=minimum, maximum=maximum)
    except InvalidValueError as exc:
        raise AugmenterError(str(exc)) from None


def _coordinate_list(coordinates: Sequence[int] | None, n: int) -> list[int]:
    """The distinct 0-based coordinates to build a basis on, sorted (all n for None)."""
    if coordinates is None:
        return list(range(n))
    valid = f"coordinates must be 0-based indices in 0..{n - 1}"
    if isinstance(coordinates, (str, bytes)):
        raise AugmenterError(f"{valid}, got the string {coordinates!r}")
    try:
        items = list(itertools.islice(coordinates, MAX_COORDINATES * 4 + 1))
    except TypeError:
        raise AugmenterError(f"{valid}, got {describe(coordinates)}") from None
    if len(items) > MAX_COORDINATES * 4:
        raise AugmenterError(f"{valid}, got more than {MAX_COORDINATES * 4} of them")
    kinds = [c for c in items if isinstance(c, (bool, np.bool_)) or not isinstance(c, (int, np.integer))]
    if kinds:
        raise AugmenterError(f"{valid}, got {describe(kinds[0])}")
    bad = [int(c) for c in items if not 0 <= c < n]
    if bad:
        raise AugmenterError(f"{valid}, got {bad}")
    if not items:
        raise AugmenterError(f"{valid}, got none")
    return sorted({int(c) for c in items})


def _exponent_array(exponents: ArrayLike) -> np.ndarray:
    """``exponents`` as a read-only int array (K, n) within the limits, or AugmenterError."""
    what = "basis exponents"
    try:
        raw = np.asarray(exponents)
    except (TypeError, ValueError) as exc:
        raise AugmenterError(f"{what} must be a (K, n) array of integers ({exc})") from None
    if raw.dtype.kind == "f" and np.all(np.isfinite(raw)) and np.all(raw == np.round(raw)):
        raw = raw.astype(np.int64)
    if raw.dtype.kind not in "iu":
        raise AugmenterError(f"{what} must be a (K, n) array of integers, got dtype {raw.dtype}")
    if raw.ndim != 2 or not 1 <= raw.shape[0] <= MAX_BASIS_SIZE or not 1 <= raw.shape[1] <= MAX_COORDINATES:
        raise AugmenterError(
            f"{what} must be a (K, n) array with 1 ≤ K ≤ {MAX_BASIS_SIZE} (MAX_BASIS_SIZE) and "
            f"1 ≤ n ≤ {MAX_COORDINATES} (MAX_COORDINATES), got shape {raw.shape}"
        )
    if np.any(raw < 0):
        raise AugmenterError(f"{what} must be non-negative, got {raw.min()}")
    if np.any(raw > MAX_DEGREE) or np.any(raw.sum(axis=1, dtype=np.float64) > MAX_DEGREE):
        raise AugmenterError(f"{what}: each monomial must have total degree at most {MAX_DEGREE} (MAX_DEGREE)")
    E = raw.astype(int)  # a copy, so the caller's array cannot change the basis
    E.setflags(write=False)
    return E


def _parse_monomial(name: object, n: int) -> np.ndarray:
    """The exponent row (n,) of a monomial name such as ``x1^2*x3``, or AugmenterError."""
    if not isinstance(name, str):
        raise AugmenterError(f"monomial names must be strings, got {describe(name)}")
    if len(name) > MAX_NAME_LENGTH:
        raise AugmenterError(f"monomial name {describe(name)} is longer than {MAX_NAME_LENGTH} characters "
                             "(the limit MAX_NAME_LENGTH)")
    text = name.replace(" ", "")
    e = np.zeros(n, dtype=int)
    if text == "1":
        return e
    hint = f"expected a product of x1..x{n} such as 'x1', 'x1^2', 'x1*x3' (or '1')"
    if not text:
        raise AugmenterError(f"invalid monomial name {name!r}: {hint}")
    for factor in text.split("*"):
        m = _FACTOR.match(factor)
        if not m:
            raise AugmenterError(f"invalid monomial name {describe(name)}: {hint}")
        # the name is at most MAX_NAME_LENGTH characters, so int() of its digits is cheap
        j, p = int(m.group(1)), int(m.group(2) or 1)
        if not 1 <= j <= n:
            raise AugmenterError(f"invalid monomial name {describe(name)}: coordinate x{describe(j, 40)} "
                                 f"is not in x1..x{n}")
        if not 1 <= p <= MAX_DEGREE or e.sum() + p > MAX_DEGREE:
            raise AugmenterError(f"invalid monomial name {describe(name)}: exponents must be 1..{MAX_DEGREE} "
                                 f"and the total degree at most {MAX_DEGREE} (the limit MAX_DEGREE)")
        e[j - 1] += p
    return e
