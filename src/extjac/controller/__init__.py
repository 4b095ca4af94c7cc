"""The fixed-rate controller: a repeatable arm stepped tick by tick, as a robot runs it.

:class:`Controller` (frozen, with a compiled twin) steps one tick a call;
:func:`run_loop` tracks a closed path at the controller's rate and reports the drift
after each loop, the tracking errors, the motion and the step times.
"""

from .controller import Controller
from .designs import DESIGN_KINDS, ControllerDesign, Posture, design_kind
from .options import LIMIT_MODES, MAX_RATE, ControllerOptions
from .result import ControllerRun
from .state import ControllerState
from .tick import Tick, reference_tick

__all__ = ["DESIGN_KINDS", "LIMIT_MODES", "MAX_RATE", "Controller", "ControllerDesign", "ControllerOptions",
           "ControllerRun", "ControllerState", "Posture", "Tick", "design_kind", "reference_tick"]
