"""Sampled paths: periodic splines through task points, from arrays and CSV files."""

from __future__ import annotations

import numpy as np
import pytest

from extjac.errors import InvalidValueError, ShapeError
from extjac.paths import SampledPath
from helpers import loop_points

START = np.array([0.3, 0.5, 1.6, 1.0, 0.5, 0.2])


def test_sampled_path_interpolates_and_closes_itself():
    pts = loop_points(START, 7)
    path = SampledPath(pts, period=7.0)
    y, _ = path.sample(np.arange(8.0))  # the points sit at θ_k = k P / K; θ = P is the start again
    assert np.allclose(y[:7], pts, atol=1e-14) and np.allclose(y[7], pts[0], atol=1e-14)
    closed = SampledPath(np.vstack([pts, pts[:1]]), period=7.0)  # already closed: the same path
    theta = np.linspace(0, 7, 50)
    assert np.allclose(closed.sample(theta)[0], path.sample(theta)[0], atol=1e-14)
    assert closed.points.shape == (7, 6) and path.m == 6


def test_sampled_path_from_csv(tmp_path):
    pts = loop_points(START, 6)
    f = tmp_path / "loop.csv"
    body = "\n".join(",".join(f"{v:.17g}" for v in row) for row in pts)
    f.write_text("x,y,z,a1,a2,a3\n# a comment\n\n" + body + "\n")
    path = SampledPath.from_csv(f, m=6, period=3.0)
    assert path.period == 3.0 and path.points.shape == (6, 6)
    assert np.allclose(path.sample(np.arange(6) * 0.5)[0], pts, atol=1e-15)


@pytest.mark.parametrize(
    "text, fragment, error",
    [
        ("0,0,0\n1,0,0\n0,1,0,4\n", "line 3: expected 3 columns (the task dimension), got 4", ShapeError),
        ("0,0,0\n1,0,nan\n0,1,0\n", "line 2: all values must be finite", InvalidValueError),
        ("0,0,0\n1,0,inf\n0,1,0\n", "line 2: all values must be finite", InvalidValueError),
        ("0,0,0\n1,0,zero\n0,1,0\n", "line 2: not a number: 'zero'", InvalidValueError),
        ("0,0,0\n1,0,0\n", "at least 3 rows of task points, got 2", InvalidValueError),
        ("x,y,z\n", "at least 3 rows of task points, got 0", InvalidValueError),
    ],
)
def test_sampled_path_bad_files(tmp_path, text, fragment, error):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(error, match="bad.csv") as exc:
        SampledPath.from_csv(f, m=3)
    assert fragment in str(exc.value)


def test_sampled_path_limits(tmp_path):
    with pytest.raises(InvalidValueError, match=r"points: task values must lie within ±1000 .*at index \(1, 2\)"):
        SampledPath([[0, 0, 0], [0, 0, 2e3], [0, 1, 0]])
    with pytest.raises(ShapeError, match="K <= 100000"):
        SampledPath(np.zeros((100_002, 1)))
    with pytest.raises(InvalidValueError, match="points: expected an array of numbers"):
        SampledPath([[0, 0, 0], [1, 0]])
    big = tmp_path / "big.csv"
    with big.open("w") as fh:  # just over the 16 MiB limit
        fh.write("0.1,0.2,0.3\n" * 1_400_000)  # 12 bytes a line
    with pytest.raises(InvalidValueError, match="big.csv: is larger than the limit of 16777216 bytes"):
        SampledPath.from_csv(big, m=3)
    rows = tmp_path / "rows.csv"
    rows.write_text("".join(f"{k % 7},0,0\n" for k in range(100_001)))
    with pytest.raises(InvalidValueError, match="rows.csv line 100001: a path has at most 100000 points"):
        SampledPath.from_csv(rows, m=3)
    with pytest.raises(InvalidValueError, match="m must be an integer"):
        SampledPath.from_csv(rows, m="3")


def test_sampled_path_from_a_fifo_or_a_device_is_refused(tmp_path):
    import os

    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    with pytest.raises(InvalidValueError, match="pipe.csv: is a FIFO"):
        SampledPath.from_csv(fifo, m=3)  # refused at once, not blocking on the pipe
    with pytest.raises(InvalidValueError, match="/dev/zero: is a character device"):
        SampledPath.from_csv("/dev/zero", m=3)


def test_sampled_path_missing_file_and_bad_points(tmp_path):
    with pytest.raises(InvalidValueError, match="nope.csv: file not found"):
        SampledPath.from_csv(tmp_path / "nope.csv", m=3)
    with pytest.raises(InvalidValueError, match="is a directory; expected a regular file"):
        SampledPath.from_csv(tmp_path, m=3)
    with pytest.raises(InvalidValueError, match="at least 3 rows"):
        SampledPath(np.zeros((2, 3)))
    with pytest.raises(InvalidValueError, match="at least 2 distinct points"):
        SampledPath(np.zeros((3, 3)))
    with pytest.raises(ShapeError, match="points"):
        SampledPath(np.zeros(6))
    with pytest.raises(InvalidValueError, match="period must be positive"):
        SampledPath(loop_points(START), period=float("nan"))


def test_the_solver_steps_end_at_the_knots():
    """The spline's third derivative jumps at θ_k = k P / K: the solver's steps stop
    there (each period's), θmax last."""
    from extjac.solver.continuous import breakpoints

    path = SampledPath(loop_points(START, 4), period=2.0)
    assert np.allclose(path.breaks, [0.0, 0.5, 1.0, 1.5], atol=1e-15)
    assert np.allclose(list(breakpoints(path, 3.0)), [0.5, 1.0, 1.5, 2.0, 2.5, 3.0], atol=1e-15)
    assert np.allclose(list(breakpoints(path, 1.2)), [0.5, 1.0, 1.2], atol=1e-15)


def test_a_spline_loop_is_as_repeatable_as_the_design(polycrank_task):
    """Eq. 28 comes back to its start after each loop of a 12-point spline to the
    integrator's accuracy (rtol 1e-10); steps across the knots left it 1e-9 away."""
    from extjac import polycrank as pc
    from extjac.cyclic import repeat
    from extjac.inverses import ExtendedJacobian

    start = pc.kinematics(pc.PROBLEM_1.x0)
    phi = np.linspace(0, 2 * np.pi, 13)[:-1]
    rows = np.repeat(start[None], phi.size, axis=0)
    rows[:, 0] += 0.03 * (np.cos(phi) - 1)
    rows[:, 2] += 0.03 * np.sin(phi)
    res = repeat(polycrank_task, ExtendedJacobian(pc.eq28_augmenter()), pc.PROBLEM_1.x0, SampledPath(rows, 10.0), 2)
    assert res.status == "completed" and res.approach is None and np.max(res.drift) < 1e-10
