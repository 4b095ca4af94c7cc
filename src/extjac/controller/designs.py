"""What a controller runs: the pseudo-inverse, an extended Jacobian design, or the
posture baseline of QP-based IK.

A design is one of three frozen kinds, each with its own tick (:mod:`.tick`):

* :class:`~extjac.inverses.PseudoInverse`: Newton on the task rows with the
  minimum-norm step, F = k(x) − y.
* :class:`~extjac.inverses.ExtendedJacobian` (an augmenter h): Newton on the square
  system F = (k(x) − y, h(x) − h₀), h₀ = h(x₀) fixed when the controller starts.
* :class:`Posture`: the pseudo-inverse with a null-space pull towards the start x₀,
  what a QP-IK library's posture task does beside a stiff frame task.
"""

from __future__ import annotations

from dataclasses import dataclass

from .._validation import real
from ..errors import InvalidValueError
from ..inverses import ExtendedJacobian, PseudoInverse

__all__ = ["DESIGN_KINDS", "ControllerDesign", "Posture", "design_kind"]


@dataclass(frozen=True)
class Posture:
    r"""The posture baseline: each tick the minimum-norm step to the target plus the
    null-space projection of a pull towards the rest configuration x₀,

    .. math::  x \leftarrow x - J^{\#}(k(x) - y) + (I - J^{\#}J)\,(p - x),\qquad
               p = x_k + \alpha\,(x_0 - x_k),

    iterated to convergence within the tick (p fixed for the tick). With α = 1 (the
    default, a dead-beat posture task) the tick ends at the point of the target's
    fibre nearest x₀ to first order: the limit of a QP ``min ‖J Δx + e‖² + c²‖Δx − (x₀ − x)‖²`` (e = k(x) − y)
    as its posture cost c → 0.

    Attributes:
        gain: α, the fraction of the posture error pulled in each tick, in (0, 1].
        name: The name reports use.
    """

    gain: float = 1.0
    name: str = "posture"

    def __post_init__(self) -> None:
        gain = real(self.gain, "posture gain", minimum=0.0, maximum=1.0)
        if not gain > 0:
            raise InvalidValueError(f"posture gain must be in (0, 1] (the fraction pulled a tick), got {gain:g}")
        object.__setattr__(self, "gain", gain)


#: Everything a controller can run.
ControllerDesign = PseudoInverse | ExtendedJacobian | Posture

#: The kinds of design, as :func:`design_kind` names them.
DESIGN_KINDS = ("pinv", "extended", "posture")


def design_kind(design: object) -> str:
    """Which of :data:`DESIGN_KINDS` ``design`` is.

    Raises:
        InvalidValueError: ``design`` is none of them.
    """
    if isinstance(design, ExtendedJacobian):
        return "extended"
    if isinstance(design, PseudoInverse):
        return "pinv"
    if isinstance(design, Posture):
        return "posture"
    raise InvalidValueError(f"a controller runs a PseudoInverse, an ExtendedJacobian or a Posture, "
                            f"got {type(design).__name__}")
