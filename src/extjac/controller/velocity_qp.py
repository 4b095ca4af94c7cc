r"""The velocity-limited tick: a small QP that keeps the design's rows as equalities and
the joints' velocity bounds as inequalities, giving up progress along the path instead.

Linearised at the last tick's x, the design's rows ask A Δx = −F (A = [J; Dh] and
F = (k − y, h − h₀) for an extended Jacobian, A = J and F = k − y for the
pseudo-inverse). Where that step is too fast for a joint, the QP

.. math::  \min_{\Delta x,\ s}\ \tfrac12\|\Delta x\|^2 + \tfrac{W}{2}(1 - s)^2
           \quad\text{s.t.}\quad A\,\Delta x + s\,F = 0,\quad
           |T^{-1}\Delta x| \le \mu\,\bar v / f,\quad 0 \le s \le 1,

takes the largest fraction s of the way to the target that the bounds allow: W is
10⁴ times the largest motion the bounds admit, Σ (μ v̄_j / f)², so progress comes first,
then the least motion; a larger W only worsens the QP's conditioning. The tick then solves its rows to the
intermediate target y_s = k(x) − s (k(x) − y) by Newton from x + Δx: the arm stays on
the path and on its leaf h = h₀, only later, and catches up where the path is slower.
"""

from __future__ import annotations

import numpy as np

__all__ = ["PROGRESS_WEIGHT", "QP_MARGIN", "progress_step"]

#: W over the largest motion the bounds admit: the weight of progress against motion.
PROGRESS_WEIGHT = 1e4
#: μ: the fraction of each velocity limit the QP's step aims at (the Newton correction
#: after it adds a little).
QP_MARGIN = 0.95


def progress_step(A: np.ndarray, F: np.ndarray, v_of_x: np.ndarray, bound: np.ndarray
                  ) -> tuple[np.ndarray, float | None]:
    """(Δx, s) of the QP above, solved in the coordinates that satisfy the equalities:
    Δx = s d + N w with d = −A⁺F (in the row space of A) and N an orthonormal basis of
    its null space, so the QP left over (w, s) has only inequalities.

    Args:
        A: The rows' matrix at x, shape (k, n), of full row rank.
        F: The rows' residual at x for the tick's target, shape (k,).
        v_of_x: T⁻¹, the joint displacements' change per change of x, shape (n, n).
        bound: The largest |Δv| a tick, μ v̄ / f, shape (n,) (inf where none).

    Returns:
        Δx and s; s is None where the QP solver found no solution (Δx is then 0).
        With the weight W, s is W / (‖Δx‖² + W) of the largest progress the bounds allow
        where that is not 1: a few parts in 10⁴ less, traded for a well-conditioned QP.
    """
    from qpsolvers import solve_qp

    _, sv, Vt = np.linalg.svd(A)
    rank = int(np.sum(sv > sv[0] * 1e-12))
    N = Vt[rank:].T  # (n, n − rank)
    d = -np.linalg.lstsq(A, F, rcond=None)[0]
    finite = np.isfinite(bound)
    weight = PROGRESS_WEIGHT * max(float(np.sum(bound[finite] ** 2)), 1e-300)
    free = N.shape[1]
    P = np.diag(np.concatenate((np.ones(free), [float(d @ d) + weight])))
    q = np.concatenate((np.zeros(free), [-weight]))
    rows = v_of_x[finite] @ np.column_stack((N, d))
    unit = np.concatenate((np.zeros(free), [1.0]))
    G = np.vstack((rows, -rows, unit, -unit))
    h = np.concatenate((bound[finite], bound[finite], [1.0, 0.0]))
    z = solve_qp(P, q, G=G, h=h, solver="daqp")
    if z is None or not np.all(np.isfinite(z)):
        return np.zeros(A.shape[1]), None
    s = float(np.clip(z[free], 0.0, 1.0))
    return s * d + N @ z[:free], s
