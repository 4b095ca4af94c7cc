"""Task paths for tracking: circles, figure eights, polygons, sampled splines, user callables, constants."""

from __future__ import annotations

import numpy as np
import pytest

from extjac.errors import InvalidValueError, ShapeError
from extjac.paths import CirclePath, ConstantTarget, Figure8Path, FunctionPath, PolygonPath, SampledPath

START = np.array([0.3, 0.5, 1.6, 1.0, 0.5, 0.2])


@pytest.mark.parametrize("normal", [(0, 0, 1), (1, 0, 0), (1, 1, 1)])
def test_circle_is_closed_with_the_right_radius(normal):
    path = CirclePath(START, radius=0.05, period=10.0, normal=normal)
    y, dy = path.sample(np.linspace(0, 10, 201))
    assert np.allclose(y[0], START) and np.allclose(y[-1], START, atol=1e-15)
    centre = y[:-1, :3].mean(axis=0)  # 200 equally spaced points of one loop
    assert np.allclose(np.linalg.norm(y[:-1, :3] - centre, axis=1), 0.05, atol=1e-12)
    assert np.allclose((y[:, :3] - centre) @ (np.array(normal) / np.linalg.norm(normal)), 0, atol=1e-12)
    assert np.array_equal(y[:, 3:], np.repeat(START[None, 3:], 201, axis=0))
    assert np.allclose(np.linalg.norm(dy[:, :3], axis=1), 0.05 * 2 * np.pi / 10.0)


def test_circle_derivative_matches_finite_differences():
    path = CirclePath(START, radius=0.1, period=3.0)
    for theta in (0.0, 0.7, 2.9):
        h = 1e-6
        fd = (path(theta + h)[0] - path(theta - h)[0]) / (2 * h)
        assert np.allclose(path(theta)[1], fd, atol=1e-8)


def test_circle_validation():
    with pytest.raises(InvalidValueError, match="radius must be positive"):
        CirclePath(START, radius=-1.0)
    with pytest.raises(InvalidValueError, match="period must be positive"):
        CirclePath(START, radius=1.0, period=0.0)
    with pytest.raises(InvalidValueError, match="normal must be a non-zero 3-vector"):
        CirclePath(START, radius=1.0, normal=(0, 0, 0))
    with pytest.raises(ShapeError, match="start"):
        CirclePath([0.0, 1.0], radius=1.0)


@pytest.mark.parametrize("kwargs, fragment", [
    ({"radius": 1e308}, r"radius must be in \(0, 1000\] m, got 1e\+308"),
    ({"radius": 10**400}, "radius must be positive and finite"),
    ({"radius": "5"}, "radius must be a number, got '5'"),
    ({"radius": True}, "radius must be a number, got True"),
    ({"radius": 0.05, "period": 1e-9}, r"period must be in \[1e-06, 1e\+06\], got 1e-09"),
    ({"radius": 0.05, "period": 1e7}, r"period must be in \[1e-06, 1e\+06\], got 1e\+07"),
    ({"radius": 0.05, "normal": (0, 0, np.nan)}, "normal: all values must be finite"),
    ({"radius": 0.05, "normal": (1, 0)}, "normal: expected 3 values, got 2"),
    ({"radius": 0.05, "normal": (0, 1j, 1)}, "normal: expected real numbers"),
])
def test_circle_parameters_out_of_range(kwargs, fragment):
    with pytest.raises((InvalidValueError, ShapeError), match=fragment):
        CirclePath(START, **kwargs)


def test_start_points_out_of_range():
    with pytest.raises(InvalidValueError, match="start: task values must lie within ±1000"):
        CirclePath(np.r_[1e308, START[1:]], 0.05)
    with pytest.raises(InvalidValueError, match="start: expected numbers"):
        Figure8Path([10**400, 0, 0], 0.05)
    with pytest.raises(ShapeError, match="start"):
        PolygonPath(np.zeros((2, 6)), [[0.0, 0.0, 1.0]])


@pytest.mark.parametrize("scale", [1e308, 1e-320])
def test_a_normal_of_extreme_entries_is_a_direction(scale):
    """(s, s, 0) for s = 1e308 (whose norm overflows) or 1e-320 (subnormal): the plane normal
    to (1, 1, 0), as for s = 1."""
    path = CirclePath(START, radius=0.05, normal=(scale, scale, 0.0))
    plain = CirclePath(START, radius=0.05, normal=(1.0, 1.0, 0.0))
    theta = np.linspace(0, 10, 21)
    assert np.all(np.isfinite(path.sample(theta)[0])) and np.allclose(path.sample(theta)[0], plain.sample(theta)[0])
    y = path.sample(theta)[0][:, :3] - START[:3]
    assert np.allclose(y @ np.array([1.0, 1.0, 0.0]), 0.0, atol=1e-15)


def test_function_path_validates_its_output():
    good = FunctionPath(lambda t: (START * np.cos(t), -START * np.sin(t)), m=6, period=2 * np.pi)
    y, dy = good(0.0)
    assert np.array_equal(y, START) and np.allclose(dy, 0)
    assert good.sample([0.0, 1.0])[0].shape == (2, 6)
    bad = FunctionPath(lambda t: (np.zeros(5), np.zeros(6)), m=6)
    with pytest.raises(ShapeError, match="path value"):
        bad(0.0)
    nan = FunctionPath(lambda t: (np.zeros(6), np.full(6, np.nan)), m=6)
    with pytest.raises(InvalidValueError, match="path derivative"):
        nan(0.0)
    later = FunctionPath(lambda t: (np.zeros(6) if t < 2 else np.full(6, np.inf), np.zeros(6)), m=6)
    assert np.all(later(1.0)[0] == 0)
    with pytest.raises(InvalidValueError, match=r"path value y_d\(theta = 2.5\): all values must be finite"):
        later(2.5)
    with pytest.raises(InvalidValueError, match=r"path value y_d\(theta = 0\): task values must lie within"):
        FunctionPath(lambda t: (np.full(6, 1e5), np.zeros(6)), m=6)(0.0)
    with pytest.raises(InvalidValueError, match="must return .y_d, dy_d/dtheta., got 3"):
        FunctionPath(lambda t: 3, m=6)(0.0)
    with pytest.raises(InvalidValueError, match="path value.*expected real numbers"):
        FunctionPath(lambda t: (np.zeros(6) + 1j, np.zeros(6)), m=6)(0.0)


@pytest.mark.parametrize("kwargs, fragment", [
    ({"function": "circle"}, "function must be a callable"),
    ({"m": "6"}, "m must be an integer"),
    ({"m": 0}, r"m must be an integer in \[1, 600\], got 0"),
    ({"m": 6.5}, "m must be an integer"),
    ({"period": -1.0}, "period must be positive and finite, got -1.0"),
    ({"period": 1e300}, r"period must be in \[1e-06, 1e\+06\]"),
])
def test_function_path_parameters(kwargs, fragment):
    args = {"function": lambda t: (START, np.zeros(6)), "m": 6, "period": None, **kwargs}
    with pytest.raises(InvalidValueError, match=fragment):
        FunctionPath(**args)


def test_constant_target():
    c = ConstantTarget(START, 6)
    y, dy = c(3.0)
    assert np.array_equal(y, START) and not np.any(dy)
    assert c.sample(np.arange(4))[0].shape == (4, 6)
    with pytest.raises(ShapeError, match="target: expected 6 values, got 5"):
        ConstantTarget(START[:5], 6)
    with pytest.raises(ShapeError, match=r"target: expected 6 values, got \(2, 3\)"):
        ConstantTarget(START.reshape(2, 3), 6)  # not reshaped into 6 values
    with pytest.raises(ShapeError, match="target: expected one task point"):
        ConstantTarget(START.reshape(2, 3))
    with pytest.raises(InvalidValueError, match="target: expected real numbers"):
        ConstantTarget(START + 1j, 6)
    assert ConstantTarget(START).m == 6


# ------------------------------------------------------------ figure eight, polygon, sampled

WAYPOINTS = np.array([[0.4, 0.5, 1.6], [0.4, 0.62, 1.7], [0.25, 0.55, 1.65]])


def _loop_points(k: int = 7) -> np.ndarray:
    """k task points of a tilted ellipse around START (6 columns), not closed."""
    phi = 2 * np.pi * np.arange(k) / k
    pts = np.repeat(START[None], k, axis=0)
    pts[:, 0] += 0.05 * np.cos(phi)
    pts[:, 1] += 0.03 * np.sin(phi)
    pts[:, 2] += 0.01 * np.sin(phi)
    pts[:, 5] += 0.1 * np.cos(phi)
    return pts


CLOSED_PATHS = {
    "figure8": lambda: Figure8Path(START, size=0.06, period=4.0),
    "figure8_tilted": lambda: Figure8Path(START, size=0.06, period=4.0, normal=(1, 1, 0), axis=(0, 0, 1)),
    "polygon": lambda: PolygonPath(START, WAYPOINTS, period=6.0),
    "polygon_one_waypoint": lambda: PolygonPath(START, WAYPOINTS[0], period=2.0),
    "sampled": lambda: SampledPath(_loop_points(), period=5.0),
}


@pytest.mark.parametrize("name", sorted(CLOSED_PATHS))
def test_closed_path_derivative_matches_finite_differences(name):
    path = CLOSED_PATHS[name]()
    theta = np.linspace(-0.3 * path.period, 2.2 * path.period, 157)
    h = 1e-6
    y, dy = path.sample(theta)
    fd = (path.sample(theta + h)[0] - path.sample(theta - h)[0]) / (2 * h)
    assert y.shape == dy.shape == (theta.size, path.m)
    assert np.allclose(dy, fd, atol=1e-7, rtol=0)
    for t in (0.0, 0.3 * path.period, 1.7 * path.period):  # one point agrees with the batch
        one = path(t)
        both = path.sample([t])
        assert np.allclose(one[0], both[0][0], atol=1e-15) and np.allclose(one[1], both[1][0], atol=1e-15)


@pytest.mark.parametrize("name", sorted(CLOSED_PATHS))
def test_closed_path_is_closed_and_periodic(name):
    path = CLOSED_PATHS[name]()
    P = path.period
    (y0, dy0), (yP, dyP) = path(0.0), path(P)
    assert np.allclose(y0, yP, atol=1e-12) and np.allclose(dy0, dyP, atol=1e-10)
    theta = np.linspace(0, P, 23)
    for k in (1, 3):
        a, b = path.sample(theta), path.sample(theta + k * P)
        assert np.allclose(a[0], b[0], atol=1e-10) and np.allclose(a[1], b[1], atol=1e-9)


def test_figure8_shape():
    a = 0.06
    path = Figure8Path(START, size=a, period=4.0)
    y, _ = path.sample(np.linspace(0, 4.0, 401))
    assert np.allclose(path(0.0)[0], START) and np.allclose(path(2.0)[0], START, atol=1e-15)  # crosses at start
    d = y[:, :3] - START[:3]
    assert np.allclose(d @ np.array([0, 0, 1.0]), 0, atol=1e-15)  # in the horizontal plane
    assert np.isclose(np.max(d @ path.u), a, atol=1e-12) and np.isclose(np.min(d @ path.u), -a, atol=1e-12)
    assert np.isclose(np.max(d @ path.v), a / 2, atol=1e-5)
    assert np.array_equal(y[:, 3:], np.repeat(START[None, 3:], y.shape[0], axis=0))  # orientation held
    tilted = Figure8Path(START, size=a, normal=(0, 1, 0), axis=(1, 0, 1))
    assert np.allclose(tilted.u, np.array([1, 0, 1]) / np.sqrt(2)) and np.allclose(tilted.u @ [0, 1, 0], 0)


def test_figure8_validation():
    with pytest.raises(InvalidValueError, match="size must be positive"):
        Figure8Path(START, size=0.0)
    with pytest.raises(InvalidValueError, match="period must be positive"):
        Figure8Path(START, size=0.1, period=-1.0)
    with pytest.raises(InvalidValueError, match="must not be parallel to the normal"):
        Figure8Path(START, size=0.1, normal=(0, 0, 2), axis=(0, 0, 1))
    with pytest.raises(InvalidValueError, match="normal must be a non-zero 3-vector"):
        Figure8Path(START, size=0.1, normal=(0, 0, 0))
    with pytest.raises(ShapeError, match="start"):
        Figure8Path([0.1, 0.2], size=0.1)


def test_polygon_visits_the_corners_and_stops_there():
    path = PolygonPath(START, WAYPOINTS, period=6.0)
    corners = np.vstack([START[:3], WAYPOINTS, START[:3]])
    y, dy = path.sample(path.corner_theta)
    assert np.allclose(y[:, :3], corners, atol=1e-15) and np.allclose(dy, 0, atol=1e-15)
    assert np.array_equal(y[:, 3:], np.repeat(START[None, 3:], corners.shape[0], axis=0))
    lengths = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    assert np.allclose(np.diff(path.corner_theta), 6.0 * lengths / lengths.sum())  # the same mean speed
    eps = 1e-9  # dy_d/dθ is continuous through every corner
    for t in path.corner_theta[1:-1]:
        assert np.allclose(path(t - eps)[1], path(t + eps)[1], atol=1e-7)
    mid = 0.5 * (path.corner_theta[1] + path.corner_theta[2])  # straight segments
    p = path(mid)[0][:3]
    assert np.allclose(p, 0.5 * (WAYPOINTS[0] + WAYPOINTS[1]))


def test_polygon_validation():
    with pytest.raises(InvalidValueError, match="waypoint 1 and waypoint 2 coincide"):
        PolygonPath(START, [WAYPOINTS[0], WAYPOINTS[0]])
    with pytest.raises(InvalidValueError, match="start and waypoint 1 coincide"):
        PolygonPath(START, [START[:3], WAYPOINTS[0]])
    with pytest.raises(ShapeError, match=r"waypoints: expected positions of shape \(K, 3\)"):
        PolygonPath(START, np.zeros((2, 2)))
    with pytest.raises(InvalidValueError, match="waypoints: all values must be finite"):
        PolygonPath(START, [[0.0, np.nan, 1.0]])
    with pytest.raises(InvalidValueError, match="period must be positive"):
        PolygonPath(START, WAYPOINTS, period=0.0)


def test_sampled_path_interpolates_and_closes_itself():
    pts = _loop_points(7)
    path = SampledPath(pts, period=7.0)
    y, _ = path.sample(np.arange(8.0))  # the points sit at θ_k = k P / K; θ = P is the start again
    assert np.allclose(y[:7], pts, atol=1e-14) and np.allclose(y[7], pts[0], atol=1e-14)
    closed = SampledPath(np.vstack([pts, pts[:1]]), period=7.0)  # already closed: the same path
    theta = np.linspace(0, 7, 50)
    assert np.allclose(closed.sample(theta)[0], path.sample(theta)[0], atol=1e-14)
    assert closed.points.shape == (7, 6) and path.m == 6


def test_sampled_path_from_csv(tmp_path):
    pts = _loop_points(6)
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


def test_figure8_and_polygon_limits():
    y0 = START
    with pytest.raises(InvalidValueError, match=r"size must be in \(0, 1000\] m, got 1e\+308"):
        Figure8Path(y0, size=1e308)
    with pytest.raises(InvalidValueError, match=r"period must be in \[1e-06, 1e\+06\]"):
        Figure8Path(y0, size=0.05, period=1e-300)
    with pytest.raises(InvalidValueError, match="waypoints: task values must lie within ±1000"):
        PolygonPath(y0, [[1e308, 0, 0]])
    with pytest.raises(ShapeError, match="1 <= K <= 100000"):
        PolygonPath(y0, np.zeros((100_001, 3)))
    with pytest.raises(InvalidValueError, match="waypoints: expected an array of numbers"):
        PolygonPath(y0, [[0, 0, 1], [0, 1]])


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
        SampledPath(_loop_points(), period=float("nan"))


@pytest.mark.parametrize("make", [
    lambda y0: Figure8Path(y0, size=0.03, period=8.0),
    lambda y0: PolygonPath(y0, [y0[:3] + [0.03, 0, 0], y0[:3] + [0.03, 0.03, 0.01]], period=8.0),
    lambda y0: SampledPath(y0 + np.outer(np.sin(np.linspace(0, 2 * np.pi, 9)), [0.02, 0.01, 0, 0, 0, 0.05]),
                           period=8.0),
], ids=["figure8", "polygon", "sampled"])
def test_new_paths_are_tracked_repeatably_on_polycrank(polycrank_task, make):
    from extjac import polycrank as pc
    from extjac.cyclic import repeat
    from extjac.inverses import ExtendedJacobian

    x0 = np.array(pc.PROBLEM_1.x0)
    path = make(polycrank_task.value(x0))
    r = repeat(polycrank_task, ExtendedJacobian(pc.eq28_augmenter()), x0, path, cycles=2, samples_per_cycle=20)
    assert r.status == "completed" and np.max(r.drift) < 1e-7 and r.max_tracking_error < 1e-6
