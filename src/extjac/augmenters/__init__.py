"""Augmenting maps h for the extended Jacobian: the contract (:class:`Augmenter`), its designs
(polynomial maps, the variational (Ritz) fit, the geometric design) and the augmenter file format."""

from .approximation import ApproximationError, approximation_error
from .augmenter_file import FORMAT_NAME, FORMAT_VERSION
from .base import Augmenter, DesignInfo
from .geometric import GeometricAugmenter
from .monomials import MonomialBasis
from .polynomial import PolynomialAugmenter, load_augmenter, nonoptimal_augmenter, random_polynomial_augmenter
from .region_check import RegionReport, inspect_region
from .variational import RitzSystem, VariationalFit, assemble_ritz, fit_variational

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "ApproximationError",
    "Augmenter",
    "DesignInfo",
    "GeometricAugmenter",
    "MonomialBasis",
    "PolynomialAugmenter",
    "RegionReport",
    "RitzSystem",
    "VariationalFit",
    "approximation_error",
    "assemble_ritz",
    "fit_variational",
    "inspect_region",
    "load_augmenter",
    "nonoptimal_augmenter",
    "random_polynomial_augmenter",
]
