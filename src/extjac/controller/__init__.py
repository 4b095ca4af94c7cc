"""The fixed-rate controller: :class:`Controller` steps a repeatable arm tick by tick,
:func:`~extjac.controller.loop.run_loop` tracks a closed path at its rate."""

from .controller import Controller
from .designs import DESIGN_KINDS, ControllerDesign, Posture, design_kind
from .options import LIMIT_MODES, MAX_RATE, ControllerOptions
from .result import ControllerRun
from .state import ControllerState
from .tick import Tick, TickRows, reference_tick

__all__ = ["DESIGN_KINDS", "LIMIT_MODES", "MAX_RATE", "Controller", "ControllerDesign", "ControllerOptions",
           "ControllerRun", "ControllerState", "Posture", "Tick", "TickRows", "design_kind",
           "reference_tick"]
