"""Augmenting maps h for the extended Jacobian: the contract and its designs."""

from .base import Augmenter, DesignInfo
from .polynomial import (
    FORMAT_NAME,
    FORMAT_VERSION,
    MonomialBasis,
    PolynomialAugmenter,
    load_augmenter,
    random_polynomial_augmenter,
)
from .variational import RitzSystem, VariationalFit, assemble_ritz, fit_variational, inspect_region

__all__ = [
    "Augmenter",
    "DesignInfo",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MonomialBasis",
    "PolynomialAugmenter",
    "RitzSystem",
    "VariationalFit",
    "assemble_ritz",
    "fit_variational",
    "inspect_region",
    "load_augmenter",
    "random_polynomial_augmenter",
]
