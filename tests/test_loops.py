"""Closed loops of the tool position: circles, figure eights, polygons."""

from __future__ import annotations

import numpy as np
import pytest

from extjac.errors import InvalidValueError, ShapeError
from extjac.paths import CirclePath, Figure8Path, PolygonPath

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


WAYPOINTS = np.array([[0.4, 0.5, 1.6], [0.4, 0.62, 1.7], [0.25, 0.55, 1.65]])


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
