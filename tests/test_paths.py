"""The TaskPath contract and the simple paths: user callables and constant targets; the contract's
checks (derivative, closing, period, tracking) on every closed path."""

from __future__ import annotations

import numpy as np
import pytest

from extjac.errors import InvalidValueError, ShapeError
from extjac.paths import ConstantTarget, Figure8Path, FunctionPath, PolygonPath, SampledPath
from helpers import loop_points

START = np.array([0.3, 0.5, 1.6, 1.0, 0.5, 0.2])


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


# ------------------------------------------------------------ every closed path: figure eight, polygon, sampled

WAYPOINTS = np.array([[0.4, 0.5, 1.6], [0.4, 0.62, 1.7], [0.25, 0.55, 1.65]])


CLOSED_PATHS = {
    "figure8": lambda: Figure8Path(START, size=0.06, period=4.0),
    "figure8_tilted": lambda: Figure8Path(START, size=0.06, period=4.0, normal=(1, 1, 0), axis=(0, 0, 1)),
    "polygon": lambda: PolygonPath(START, WAYPOINTS, period=6.0),
    "polygon_one_waypoint": lambda: PolygonPath(START, WAYPOINTS[0], period=2.0),
    "sampled": lambda: SampledPath(loop_points(START), period=5.0),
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


@pytest.mark.parametrize("make", [
    lambda y0: Figure8Path(y0, size=0.03, period=8.0),
    lambda y0: PolygonPath(y0, [y0[:3] + [0.03, 0, 0], y0[:3] + [0.03, 0.03, 0.01]], period=8.0),
    lambda y0: SampledPath(y0 + np.outer(np.sin(np.linspace(0, 2 * np.pi, 9)), [0.02, 0.01, 0, 0, 0, 0.05]),
                           period=8.0),
], ids=["figure8", "polygon", "sampled"])
def test_new_paths_are_tracked_repeatably_on_polycrank(polycrank_task, make):
    from extjac import polycrank as pc
    from extjac.cyclic import RepeatOptions, repeat
    from extjac.inverses import ExtendedJacobian

    x0 = np.array(pc.PROBLEM_1.x0)
    path = make(polycrank_task.value(x0))
    r = repeat(polycrank_task, ExtendedJacobian(pc.eq28_augmenter()), x0, path, cycles=2,
               options=RepeatOptions(samples_per_cycle=20))
    assert r.status == "completed" and np.max(r.drift) < 1e-7 and r.max_tracking_error < 1e-6
