"""The paper's two designs on POLYCRANK as augmenters: the printed Eq. 28 (the variational
design, Section 5.2) and the geometric design of Section 5.1."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...augmenters.base import DesignInfo
from ...augmenters.geometric import GeometricAugmenter
from ...augmenters.geometric_settings import GeometricSettings
from ...augmenters.polynomial import MonomialBasis, PolynomialAugmenter
from .omega import codistribution
from .parameters import (
    LEAF_COORDINATE,
    N_JOINTS,
    ROBOT_NAME,
    TOOL_FRAME,
    ZERO_LEAF_A,
    ZERO_LEAF_B,
    ZERO_LEAF_C,
    zero_leaf_point,
)
from .published import EQ28_COEFFICIENTS

__all__ = ["eq28_augmenter", "eq28_augmenter_coefficients_on", "geometric_augmenter"]


def eq28_augmenter() -> PolynomialAugmenter:
    """The printed Eq. 28 as a :class:`~extjac.augmenters.polynomial.PolynomialAugmenter`."""
    basis = MonomialBasis.from_names(EQ28_COEFFICIENTS, N_JOINTS)
    return PolynomialAugmenter(
        basis,
        list(EQ28_COEFFICIENTS.values()),
        DesignInfo(ROBOT_NAME, TOOL_FRAME, "zxz"),
        label="eq28",
        metadata={"source": "Karpinska, Tchon, Janiak 2012, Eq. 28 (printed coefficients)"},
    )


def eq28_augmenter_coefficients_on(basis: MonomialBasis) -> np.ndarray:
    """The printed Eq. 28 coefficients laid out on ``basis`` (zeros elsewhere), shape (1, K)."""
    names = basis.names
    F = np.zeros((1, len(names)))
    for name, value in EQ28_COEFFICIENTS.items():
        F[0, names.index(name)] = value
    return F


def geometric_augmenter(
    steps: int = 16,
    dh: str = "fd",
    a: float = ZERO_LEAF_A,
    b: float = ZERO_LEAF_B,
    c: float = ZERO_LEAF_C,
    zero_leaf: ArrayLike | None = None,
) -> GeometricAugmenter:
    """The geometric design of Section 5.1: leaf coordinate x4, Eq. 26, zero-leaf
    (a, b, 0, ·, c, 0, 0), or through the point ``zero_leaf`` when given."""
    point = zero_leaf_point(a, b, c) if zero_leaf is None else zero_leaf
    return GeometricAugmenter(
        codistribution(), point, LEAF_COORDINATE, GeometricSettings(steps=steps, dh=dh),
        info=DesignInfo(ROBOT_NAME, TOOL_FRAME, "zxz"),
    )
