r"""The leaves of a geometric design: along r leaf coordinates L, or along the
orthonormal columns of V (n × r), and the forms ω normalised on them (ω[:, L] = I_r,
or ω V = I_r).

A design made from a task map takes ω from its Jacobian; along directions, ω goes
through a base normalisation on the coordinates where V is largest (singular where
either normalisation is, :class:`~extjac.codistribution.DirectedCodistribution`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .._validation import describe
from ..codistribution import Codistribution, DirectedCodistribution, TaskCodistribution
from ..errors import AugmenterError
from ..task_maps import TaskMap
from .base import DesignInfo

__all__ = ["DesignForms", "design_forms", "leaf_directions"]


class DesignForms(NamedTuple):
    """ω of a design on its leaves.

    Attributes:
        codistribution: ω, normalised on the leaf coordinates, or along V
            (a :class:`~extjac.codistribution.DirectedCodistribution`).
        task_info: What the task map it was made from serves, or None (given ω).
        direction: V, read-only, shape (n, r), or None: the leaves run along coordinates.
    """

    codistribution: Codistribution
    task_info: DesignInfo | None
    direction: np.ndarray | None


def design_forms(
    codistribution: Codistribution | TaskMap, leaf: int | Sequence[int] | None, direction: ArrayLike | None
) -> DesignForms:
    """ω for a design's leaves, from a codistribution or a task map (see the module docstring).

    Raises:
        AugmenterError: Leaf coordinates other than the codistribution's, or directions
            of the wrong shape, not finite or not spanning r dimensions.
    """
    wanted = _leaf_tuple(leaf)
    task_info = None
    if isinstance(codistribution, TaskMap):
        if direction is not None and wanted is None:
            # ω along V goes through the base's normalisation: base it where V is largest
            V0 = leaf_directions(direction, codistribution.n, codistribution.redundancy)
            wanted = _largest_components(V0)
        task_info = DesignInfo.of_task(codistribution)
        codistribution = TaskCodistribution(codistribution, leaf=wanted)
    if isinstance(codistribution, DirectedCodistribution):
        direction = codistribution.directions if direction is None else direction
        codistribution = codistribution.base
    _check_leaf_matches(wanted, tuple(codistribution.leaf))
    if direction is None:
        return DesignForms(codistribution, task_info, None)
    V = leaf_directions(direction, codistribution.n, codistribution.r)
    V.setflags(write=False)
    return DesignForms(DirectedCodistribution(codistribution, V), task_info, V)


def leaf_directions(direction: ArrayLike, n: int, r: int) -> np.ndarray:
    """Leaf directions as V (n, r) with orthonormal columns spanning the given ones.

    Args:
        direction: One vector (n,) for r = 1, or r vectors as the columns of (n, r).

    Raises:
        AugmenterError: The wrong shape, not finite, or not spanning r dimensions.
    """
    D = np.asarray(direction, dtype=float) if _numeric(direction) else None
    if D is None or D.size != n * r or (D.ndim == 2 and D.shape != (n, r)) or D.ndim > 2:
        raise AugmenterError(f"the leaf direction must be {r} vector(s) of length {n} (shape ({n}, {r})), "
                             f"got {describe(direction)}")
    D = D.reshape(n, r)
    if not np.all(np.isfinite(D)):
        raise AugmenterError(f"the leaf direction must be finite, got {np.round(D.T, 6).tolist()}")
    if np.allclose(D.T @ D, np.eye(r), rtol=0.0, atol=1e-14):
        return D.copy()  # already orthonormal (e.g. read back from a file): kept as it is
    Q, R = np.linalg.qr(D)
    scale = float(np.max(np.linalg.norm(D, axis=0)))
    if scale == 0.0 or float(np.min(np.abs(np.diag(R)))) <= 1e-12 * scale:
        raise AugmenterError(f"the leaf direction(s) {np.round(D.T, 6).tolist()} do not span {r} dimension(s)")
    return Q * np.sign(np.diag(R))  # the first column points along the first vector given


def _largest_components(V: np.ndarray) -> tuple[int, ...]:
    """r distinct coordinates, one per column of V (n, r), each the largest |entry| left."""
    chosen: list[int] = []
    for a in range(V.shape[1]):
        order = np.argsort(-np.abs(V[:, a]), kind="stable")
        chosen.append(int(next(j for j in order if j not in chosen)))
    return tuple(chosen)


def _numeric(value: Any) -> bool:
    """Whether ``value`` converts to a float array (not text, not objects)."""
    if isinstance(value, (str, bytes)):
        return False
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True


def _leaf_tuple(leaf: int | Sequence[int] | None) -> tuple[int, ...] | None:
    """The leaf coordinates asked for as a tuple (one integer: r = 1), or None; validated by
    the codistribution (:class:`~extjac.codistribution.TaskCodistribution`) or against it."""
    if leaf is None:
        return None
    if isinstance(leaf, (int, np.integer)):
        return (int(leaf),)
    return tuple(leaf)


def _check_leaf_matches(wanted: tuple[int, ...] | None, actual: tuple[int, ...]) -> None:
    """Refuse leaf coordinates other than the codistribution's (ω is normalised on those)."""
    if wanted is None or wanted == actual:
        return
    if len(wanted) == 1 and len(actual) == 1:
        raise AugmenterError(f"leaf coordinate {wanted[0]} (0-based) differs from the codistribution's {actual[0]}")
    raise AugmenterError(f"leaf coordinates {list(wanted)} (0-based) differ from the codistribution's {list(actual)}")
