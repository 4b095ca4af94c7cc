r"""Monomials on n coordinates, named like ``x1``, ``x1^2``, ``x1*x3`` (1-based names,
factors in increasing order, ``1`` for the constant), and their gradients.

.. math::  \varphi_k(x) = \prod_j x_j^{e_{kj}},\qquad
           \frac{\partial \varphi_k}{\partial x_j} = e_{kj}\, x_j^{e_{kj}-1}\prod_{l\ne j} x_l^{e_{kl}}.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..errors import AugmenterError

__all__ = ["MonomialBasis"]

_FACTOR = re.compile(r"^x(\d+)(?:\^(\d+))?$")


class MonomialBasis:
    """Monomials φ_k(x) = Π_j x_j^{e_kj} on n coordinates.

    Args:
        exponents: Integer array (K, n) of non-negative exponents, one row a monomial.

    Raises:
        AugmenterError: Negative exponents, or a repeated monomial.
    """

    def __init__(self, exponents: ArrayLike):
        E = np.array(exponents, dtype=int)
        if E.ndim != 2 or E.shape[0] == 0:
            raise AugmenterError(f"basis exponents must be a non-empty (K, n) array, got shape {E.shape}")
        if np.any(E < 0):
            raise AugmenterError("basis exponents must be non-negative")
        E.setflags(write=False)
        self.exponents = E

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
            AugmenterError: ``degree`` < 1, or a coordinate outside 0..n−1.
        """
        if int(degree) < 1:
            raise AugmenterError(f"degree must be at least 1, got {degree}")
        coords = list(range(n)) if coordinates is None else [int(c) for c in coordinates]
        bad = [c for c in coords if not 0 <= c < n]
        if bad:
            raise AugmenterError(f"coordinates must be 0-based indices in 0..{n - 1}, got {bad}")
        rows = []
        for d in range(max(0, int(min_degree)), int(degree) + 1):
            for combo in itertools.combinations_with_replacement(sorted(set(coords)), d):
                e = np.zeros(n, dtype=int)
                for c in combo:
                    e[c] += 1
                rows.append(e)
        return cls(np.array(rows))

    @classmethod
    def from_names(cls, names: Iterable[str], n: int) -> MonomialBasis:
        """A basis from monomial names such as ``x1``, ``x1^2``, ``x2*x5``, ``1``."""
        rows = [_parse_monomial(name, n) for name in names]
        if not rows:
            raise AugmenterError("the basis has no monomials")
        return cls(np.array(rows))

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
    def value(self, x: np.ndarray) -> np.ndarray:
        """φ(x), shape (N, K), for points x of shape (N, n)."""
        return np.prod(x[:, None, :] ** self.exponents[None, :, :], axis=2)

    def gradient(self, x: np.ndarray) -> np.ndarray:
        """∂φ_k/∂x_j, shape (N, K, n), for points x of shape (N, n).

        ∂_j φ_k = e_kj x_j^(e_kj − 1) Π_{i<j} x_i^e_ki Π_{i>j} x_i^e_ki, the two products
        from exclusive cumulative products (no division, so x_j = 0 is fine).
        """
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


def _parse_monomial(name: str, n: int) -> np.ndarray:
    text = str(name).replace(" ", "")
    e = np.zeros(n, dtype=int)
    if text == "1":
        return e
    hint = f"expected a product of x1..x{n} such as 'x1', 'x1^2', 'x1*x3' (or '1')"
    if not text:
        raise AugmenterError(f"invalid monomial name {name!r}: {hint}")
    for factor in text.split("*"):
        m = _FACTOR.match(factor)
        if not m:
            raise AugmenterError(f"invalid monomial name {name!r}: {hint}")
        j = int(m.group(1))
        if not 1 <= j <= n:
            raise AugmenterError(f"invalid monomial name {name!r}: coordinate x{j} is not in x1..x{n}")
        e[j - 1] += int(m.group(2) or 1)
    return e
