"""Augmenting maps h for the extended Jacobian: the contract (:class:`Augmenter`), its designs (polynomial,
variational (Ritz) fit, geometric and its optimised foliation) and the augmenter file formats."""

from .approximation import ApproximationError, approximation_error, geometric_approximation_error
from .augmenter_file import FORMAT_NAME, FORMAT_VERSION
from .base import Augmenter, DesignInfo
from .fit_options import FitOptions
from .fit_plan import FitPlan, PlanOptions, plan_fit
from .foliation_design import FoliationDesign, FoliationError, foliation_error, optimise_foliation
from .geometric import GeometricAugmenter
from .geometric_file import save_design
from .geometric_settings import GeometricSettings
from .monomials import MonomialBasis
from .polynomial import PolynomialAugmenter, load_augmenter, nonoptimal_augmenter, random_polynomial_augmenter
from .region_check import RegionReport, inspect_region
from .ritz import RitzSystem, assemble_ritz
from .variational import VariationalFit, fit_variational

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "ApproximationError",
    "Augmenter",
    "DesignInfo",
    "FitOptions",
    "FitPlan",
    "FoliationDesign",
    "FoliationError",
    "GeometricAugmenter",
    "GeometricSettings",
    "MonomialBasis",
    "PlanOptions",
    "PolynomialAugmenter",
    "RegionReport",
    "RitzSystem",
    "VariationalFit",
    "approximation_error",
    "assemble_ritz",
    "fit_variational",
    "foliation_error",
    "geometric_approximation_error",
    "inspect_region",
    "load_augmenter",
    "nonoptimal_augmenter",
    "optimise_foliation",
    "plan_fit",
    "random_polynomial_augmenter",
    "save_design",
]
