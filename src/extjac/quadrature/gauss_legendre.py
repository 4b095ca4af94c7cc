r"""1-D Gauss–Legendre nodes and weights: composite on equal subintervals, or graded
geometrically toward an end of the interval (for integrands nearly singular there).
"""

from __future__ import annotations

import numpy as np

from .._validation import describe, integer, real
from ..errors import InvalidValueError

#: Largest Gauss order (nodes per subinterval): the nodes come from an eigenvalue
#: problem of this size.
MAX_GAUSS_ORDER = 1000
#: Largest number of nodes of a 1-D rule (order × subintervals).
MAX_AXIS_NODES = 1_000_000
#: Largest number of geometric layers toward a graded face (the smallest layer is
#: ratio^layers of the range: beyond ~50 it is below the resolution of a float).
MAX_GRADING_LAYERS = 100


def gauss_legendre(a: float, b: float, order: int, pieces: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss–Legendre on [a, b]: ``pieces`` equal subintervals, ``order`` nodes each.

    Raises:
        InvalidValueError: ``order`` not in 1..:data:`MAX_GAUSS_ORDER`, ``pieces`` < 1,
            more than :data:`MAX_AXIS_NODES` nodes, or a, b not finite with a < b.
    """
    a, b = _interval(a, b)
    order, pieces = _order(order), integer(pieces, "pieces", minimum=1)
    _check_axis_nodes(order * pieces, f"order {order} x {pieces} pieces")
    edges = np.linspace(a, b, pieces + 1)
    return _composite(edges, order)


def _interval(a: object, b: object) -> tuple[float, float]:
    """The ends of a 1-D rule: finite numbers with a < b."""
    lo, hi = real(a, "a"), real(b, "b")
    if not lo < hi:
        raise InvalidValueError(f"the interval [a, b] must have a < b, got [{lo}, {hi}]")
    return lo, hi


def _order(order: object, name: str = "order") -> int:
    return integer(order, name, minimum=1, maximum=MAX_GAUSS_ORDER)


def _check_axis_nodes(count: int, what: str) -> None:
    if count > MAX_AXIS_NODES:
        raise InvalidValueError(
            f"a 1-D rule of {count} nodes ({what}) exceeds the limit of {MAX_AXIS_NODES} nodes per coordinate; "
            "use a lower order or fewer pieces"
        )


def graded_gauss_legendre(
    a: float, b: float, order: int, layers: int, ratio: float, toward: str, pieces: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss–Legendre on [a, b] graded geometrically toward an end.

    Toward ``"lower"`` the breakpoints are a + (b − a)·ratio^k, k = 1..layers: each
    subinterval is ``ratio`` times its neighbour, the smallest (b − a)·ratio^layers
    wide at a. ``"both"`` grades each half toward its own end. The remaining bulk
    subinterval is split into ``pieces`` equal parts.
    """
    a, b = _interval(a, b)
    order, pieces = _order(order), integer(pieces, "pieces", minimum=1)
    layers = integer(layers, "layers", minimum=0, maximum=MAX_GRADING_LAYERS)
    ratio = _ratio(ratio)
    sides = 2 if toward == "both" else 1
    _check_axis_nodes(sides * order * (layers + pieces), f"order {order} x ({layers} layers + {pieces} pieces)")
    if toward == "both":
        mid = 0.5 * (a + b)
        n1, w1 = graded_gauss_legendre(a, mid, order, layers, ratio, "lower", pieces)
        n2, w2 = graded_gauss_legendre(mid, b, order, layers, ratio, "upper", pieces)
        return np.concatenate([n1, n2]), np.concatenate([w1, w2])
    if toward not in ("lower", "upper"):
        raise InvalidValueError(f"toward must be 'lower', 'upper' or 'both', got {describe(toward)}")
    t = ratio ** np.arange(int(layers), 0, -1)  # small to large, all < 1
    bulk = np.linspace(ratio if layers else 0.0, 1.0, int(pieces) + 1)
    s = np.concatenate([[0.0], t, bulk[1:]]) if layers else bulk
    edges = a + (b - a) * s if toward == "lower" else b - (b - a) * s[::-1]
    return _composite(np.asarray(edges), int(order))


def _ratio(ratio: object) -> float:
    """A grading ratio: a number strictly between 0 and 1."""
    try:
        v = real(ratio, "ratio")
    except InvalidValueError:
        v = float("nan")  # one message for every bad value: what is valid
    if not 0 < v < 1:
        raise InvalidValueError(f"grading ratio must be in (0, 1), got {describe(ratio)}")
    return v


def _composite(edges: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(order)
    left, right = edges[:-1, None], edges[1:, None]
    half = 0.5 * (right - left)
    nodes = (left + half * (x[None, :] + 1.0)).ravel()
    weights = (half * w[None, :]).ravel()
    return nodes, weights

