"""Task paths for tracking: closed circles, user callables, constant targets."""

from __future__ import annotations

import numpy as np
import pytest

from extjac.errors import InvalidValueError, ShapeError
from extjac.paths import CirclePath, ConstantTarget, FunctionPath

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


def test_constant_target():
    c = ConstantTarget(START, 6)
    y, dy = c(3.0)
    assert np.array_equal(y, START) and not np.any(dy)
    assert c.sample(np.arange(4))[0].shape == (4, 6)
    with pytest.raises(ShapeError, match="target: expected 6 values, got 5"):
        ConstantTarget(START[:5], 6)
