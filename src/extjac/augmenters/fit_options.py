"""How a variational fit runs (:class:`FitOptions`): its memory, chunks, the polynomials
it solves in, the leaf of its default ω, the condition number it accepts and the name
of the map it makes, with the library's defaults, checked when made."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import describe, integer, real
from ..errors import InvalidValueError
from .fit_cost import DEFAULT_FIT_MEMORY, MAX_CHUNK, MAX_FIT_MEMORY

__all__ = ["DEFAULT_COND_MAX", "MAX_CHUNK_SIZE", "POLYNOMIALS", "FitOptions"]

#: Largest ``chunk_size`` of a fit.
MAX_CHUNK_SIZE = 1 << 24
#: The polynomials a fit solves in: ``legendre`` (tensor Legendre polynomials scaled
#: to the region, :mod:`~extjac.augmenters.legendre`: a well-conditioned M at any
#: degree), ``monomial`` (the basis's own monomials, as the paper), or ``auto``
#: (Legendre where the basis is a lower set, as every full basis is; else monomials).
#: The fitted map is saved in monomials either way.
POLYNOMIALS = ("auto", "legendre", "monomial")
#: Largest condition number of the Ritz matrix M a fit accepts by default: beyond it
#: the coefficients would carry fewer than ~4 correct digits of double precision.
DEFAULT_COND_MAX = 1e12


@dataclass(frozen=True)
class FitOptions:
    """How :func:`~extjac.augmenters.variational.fit_variational` (and the Ritz assembly) run.

    Attributes:
        chunk_size: The most points evaluated at once, 1..:data:`MAX_CHUNK_SIZE`.
        memory: Budget of the working set (bytes, 1..:data:`~extjac.augmenters.fit_cost.MAX_FIT_MEMORY`;
            see :mod:`~extjac.augmenters.fit_cost`): the chunks are made smaller to fit,
            and a basis whose M alone does not fit is refused before any work.
        polynomials: What the Ritz system is solved over (:data:`POLYNOMIALS`); the
            map is saved in monomials either way.
        cond_max: Largest acceptable condition number of M (≥ 1, see
            :attr:`~extjac.augmenters.ritz.RitzSystem.condition`).
        label: Name of the fitted augmenter (non-empty).
        leaf: 0-based leaf coordinates of the default codistribution (from the task's
            Jacobian), or None to choose them over the region
            (:func:`~extjac.augmenters.region_check.regular_codistribution`); unused
            when the fit is given ω.

    Raises:
        InvalidValueError: A field of the wrong type or outside its range, naming it.
    """

    chunk_size: int = MAX_CHUNK
    memory: int = DEFAULT_FIT_MEMORY
    polynomials: str = "auto"
    cond_max: float = DEFAULT_COND_MAX
    label: str = "variational"
    leaf: tuple[int, ...] | None = None

    def __post_init__(self) -> None:
        """Check every field and store it normalised (plain int / float / tuple)."""
        chunk_size = integer(self.chunk_size, "chunk_size", minimum=1, maximum=MAX_CHUNK_SIZE)
        memory = integer(self.memory, "memory", minimum=1, maximum=MAX_FIT_MEMORY)
        if not isinstance(self.polynomials, str) or self.polynomials not in POLYNOMIALS:
            raise InvalidValueError(
                f"polynomials must be one of {', '.join(POLYNOMIALS)}, got {describe(self.polynomials)}"
            )
        cond_max = real(self.cond_max, "cond_max", minimum=1.0)
        if not isinstance(self.label, str) or not self.label:
            raise InvalidValueError(f"label must be a non-empty string, got {describe(self.label)}")
        leaf = None if self.leaf is None else _leaf(self.leaf)
        for name, value in (("chunk_size", chunk_size), ("memory", memory), ("cond_max", cond_max), ("leaf", leaf)):
            object.__setattr__(self, name, value)  # frozen: normalised through object


def _leaf(value: object) -> tuple[int, ...]:
    """Leaf coordinates as a tuple of integers ≥ 0 (one integer: one coordinate); the
    codistribution checks them against the task."""
    items = list(value) if isinstance(value, (list, tuple, np.ndarray)) and np.ndim(value) > 0 else [value]
    return tuple(integer(j, "leaf", minimum=0) for j in items)
