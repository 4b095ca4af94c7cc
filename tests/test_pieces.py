"""The continuous solver's accepted steps (extjac.solver.pieces): the state at any θ from
each step's dense output, slopes between the knots, checkpoints inside every step."""

from __future__ import annotations

import numpy as np

from extjac.solver.pieces import Pieces, interpolate_rows


def _line(a: np.ndarray, b: np.ndarray, t0: float, t1: float):
    """The dense output of a step along the straight line from a (at t0) to b (at t1)."""

    def dense(theta):
        s = (np.asarray(theta, dtype=float) - t0) / (t1 - t0)
        return a[:, None] + (b - a)[:, None] * np.atleast_1d(s)[None, :] if np.ndim(theta) else a + (b - a) * s

    return dense


def _two_steps() -> Pieces:
    start, mid, end = np.array([0.0, 0.0]), np.array([1.0, 2.0]), np.array([3.0, 2.0])
    pieces = Pieces(start)
    pieces.slopes.append(np.array([1.0]))
    pieces.add(1.0, _line(start, mid, 0.0, 1.0), np.array([1.0]))
    pieces.add(2.0, _line(mid, end, 1.0, 2.0), np.array([2.0]))
    return pieces


def test_the_state_at_any_theta_comes_from_its_step():
    pieces = _two_steps()
    theta = np.array([1.5, 0.0, 0.5, 2.0, 1.0])  # unsorted on purpose
    out = pieces.evaluate(theta)
    assert np.allclose(out.T, [[2.0, 2.0], [0.0, 0.0], [0.5, 1.0], [3.0, 2.0], [1.0, 2.0]])
    assert np.allclose(pieces.at_end(), [3.0, 2.0])


def test_slopes_are_interpolated_between_knots_and_checkpoints_cover_every_step():
    pieces = _two_steps()
    assert np.allclose(pieces.slopes_at(np.array([0.0, 0.5, 1.5, 2.0])), [[1.0], [1.0], [1.5], [2.0]])
    theta, X = pieces.checkpoints(per_step=4)
    assert np.allclose(theta, [0, 0.25, 0.5, 0.75, 1, 1.25, 1.5, 1.75, 2])
    assert X.shape == (9, 1) and np.allclose(X[:, 0], pieces.evaluate(theta)[0])


def test_a_run_that_never_started_stays_at_its_start():
    pieces = Pieces(np.array([4.0, 0.0]))
    assert np.allclose(pieces.evaluate(np.array([0.0, 1.0])), [[4.0, 4.0], [0.0, 0.0]])
    assert np.allclose(pieces.slopes_at(np.array([0.3])), [[0.0]])


def test_rows_are_interpolated_column_by_column_and_held_beyond_the_ends():
    knots = np.array([0.0, 1.0, 3.0])
    values = np.array([[0.0, 10.0], [1.0, 20.0], [5.0, 0.0]])
    out = interpolate_rows(np.array([-1.0, 0.5, 2.0, 4.0]), knots, values)
    assert np.allclose(out, [[0.0, 10.0], [0.5, 15.0], [3.0, 10.0], [5.0, 0.0]])
