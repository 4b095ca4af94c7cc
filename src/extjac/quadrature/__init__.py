"""Boxes in joint space (Region, probe points) and quadrature rules over them: 1-D
Gauss–Legendre nodes and the tensor, graded and Sobol rules, in chunks of bounded size."""

from .gauss_legendre import MAX_AXIS_NODES, MAX_GAUSS_ORDER, MAX_GRADING_LAYERS, gauss_legendre, graded_gauss_legendre
from .region import MAX_PROBE_SAMPLES, Region, probe_points
from .rules import MAX_RULE_POINTS, RULE_NAMES, GaussRule, GradedGaussRule, QuadratureRule, SobolRule, get_rule

__all__ = [
    "MAX_AXIS_NODES",
    "MAX_GAUSS_ORDER",
    "MAX_GRADING_LAYERS",
    "MAX_PROBE_SAMPLES",
    "MAX_RULE_POINTS",
    "RULE_NAMES",
    "GaussRule",
    "GradedGaussRule",
    "QuadratureRule",
    "Region",
    "SobolRule",
    "gauss_legendre",
    "get_rule",
    "graded_gauss_legendre",
    "probe_points",
]
