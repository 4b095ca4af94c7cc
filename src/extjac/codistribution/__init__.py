"""The null-space codistribution ω(x): the contract (base), from a task map's Jacobian
(task), from a closed form (function), normalised on leaf directions (directed)."""

from .base import Codistribution, coordinate_dependence, singular_forms_error
from .directed import DirectedCodistribution
from .function import FunctionCodistribution
from .task import TaskCodistribution, greedy_leaf

__all__ = [
    "Codistribution",
    "DirectedCodistribution",
    "FunctionCodistribution",
    "TaskCodistribution",
    "coordinate_dependence",
    "greedy_leaf",
    "singular_forms_error",
]
