r"""The numerical settings of a geometric design: how its characteristics are
integrated and how Dh is computed (:class:`GeometricSettings`), with the library's
defaults and limits.

The defaults reach ~2e-10 on POLYCRANK with 16 fixed RK4 steps; the Chebyshev
collocation of 16 nodes gives h to ~1e-12 and Dh to ~4e-11 on the middle of the
paper's region D (:mod:`~extjac.augmenters.collocation`).
"""

from __future__ import annotations

from dataclasses import dataclass

from .._validation import describe, integer, positive
from ..errors import AugmenterError

__all__ = [
    "AUTO_COLLOCATION_MAX",
    "DH_CHOICES",
    "DH_METHODS",
    "INTEGRATORS",
    "MAX_NODES",
    "MAX_RK4_STEPS",
    "MAX_SWEEPS",
    "GeometricSettings",
]

#: How the differential of a geometric augmenter can be computed.
DH_METHODS = ("fd", "sensitivity")
#: What a design may ask for: a method, or "auto" (the sensitivity in the core, else differences).
DH_CHOICES = ("auto", *DH_METHODS)
#: How the characteristic equation can be integrated.
INTEGRATORS = ("auto", "collocation", "rk4")
#: "auto" uses collocation up to this batch size: above it RK4 does less arithmetic
#: (4·steps evaluations of N points against M·sweeps of N points) and wins.
AUTO_COLLOCATION_MAX = 64
#: Largest number of RK4 steps (16 already reach ~2e-10; each step evaluates ω 4 times).
MAX_RK4_STEPS = 100_000
#: Largest number of Chebyshev collocation nodes (their integration matrix is nodes²).
MAX_NODES = 1000
#: Largest number of Picard sweeps of the collocation.
MAX_SWEEPS = 10_000


@dataclass(frozen=True)
class GeometricSettings:
    """How a :class:`~extjac.augmenters.geometric.GeometricAugmenter` integrates and differentiates.

    Attributes:
        steps: RK4 steps from t = 1 to t = 0, 1..:data:`MAX_RK4_STEPS`.
        dh: ``"fd"`` (central differences, the 2n points in one batch),
            ``"sensitivity"`` (forward sensitivity) or ``"auto"`` (the default): the
            sensitivity where the compiled core integrates the design (one integration
            with the analytic ∂ω, several times cheaper than 2n), differences in
            Python (numpy batches favour one wide evaluation of ω over the extra work
            for ∂ω). They agree to ~1e-10 on POLYCRANK.
        fd_step: Step of the central differences (rad), positive.
        integrator: ``"auto"``, ``"collocation"`` (r = 1 along a coordinate only) or
            ``"rk4"`` (see :mod:`~extjac.augmenters.geometric`).
        nodes: Chebyshev nodes M of the collocation, 3..:data:`MAX_NODES` (16: h to
            ~1e-12, Dh to ~4e-11 on the middle of POLYCRANK's D, against 2e-10 for 16
            RK4 steps).
        max_sweeps: Picard sweeps before a point falls back to RK4, 1..:data:`MAX_SWEEPS`.

    Raises:
        AugmenterError: An unknown ``dh`` or integrator (naming the valid ones).
        InvalidValueError: A number of the wrong type or outside its range, naming it.
    """

    steps: int = 16
    dh: str = "auto"
    fd_step: float = 1e-5
    integrator: str = "auto"
    nodes: int = 16
    max_sweeps: int = 60

    def __post_init__(self) -> None:
        """Check every field (in the order above) and store it normalised (plain int / float)."""
        steps = integer(self.steps, "steps", minimum=1, maximum=MAX_RK4_STEPS)
        if not isinstance(self.dh, str) or self.dh not in DH_CHOICES:
            raise AugmenterError(f"unknown Dh method {describe(self.dh)}; expected one of {', '.join(DH_CHOICES)}")
        fd_step = positive(self.fd_step, "fd_step")
        if not isinstance(self.integrator, str) or self.integrator not in INTEGRATORS:
            raise AugmenterError(
                f"unknown integrator {describe(self.integrator)}; expected one of {', '.join(INTEGRATORS)}"
            )
        nodes = integer(self.nodes, "nodes", minimum=3, maximum=MAX_NODES)
        max_sweeps = integer(self.max_sweeps, "max_sweeps", minimum=1, maximum=MAX_SWEEPS)
        for name, value in (("steps", int(steps)), ("fd_step", float(fd_step)), ("nodes", int(nodes)),
                            ("max_sweeps", int(max_sweeps))):
            object.__setattr__(self, name, value)  # frozen: normalised through object
