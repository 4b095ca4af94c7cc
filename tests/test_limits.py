"""Joint limits asked about in x (robot/limits.py), on POLYCRANK's x = T q and the Panda."""

from __future__ import annotations

import numpy as np
import pytest

from extjac.errors import InvalidValueError, ShapeError
from extjac.robot import JointLimits, JointMap

TWO_PI = 2 * np.pi


def test_bounding_box_of_polycrank_limits(polycrank_robot):
    """Each joint is within ±2π in q; x sums one to three of them (x = T q)."""
    limits = polycrank_robot.joint_limits
    terms = np.array([1, 2, 3, 1, 2, 3, 1])  # how many q's each absolute angle adds up
    assert np.allclose(limits.upper, TWO_PI * terms) and np.allclose(limits.lower, -TWO_PI * terms)
    assert np.array_equal(polycrank_robot.lower_limits, limits.lower)


def test_inside_the_box_is_not_inside_the_limits(polycrank_robot):
    limits = polycrank_robot.joint_limits
    x = np.zeros(7)
    x[1] = 5.0  # q2 = x2 - x1 = 5 is fine ...
    assert limits.contains(x) and limits.violation(x) is None
    x[0] = -2.0  # ... but now q2 = 7 > 2π, although x1 and x2 are inside the box
    assert not limits.contains(x)
    assert limits.violation(x) == (
        f"joint 'joint2' would be 7, above its upper limit {TWO_PI:.6g} by {7 - TWO_PI:.3g}"
    )


def test_clamp_projects_in_joint_displacements(polycrank_robot):
    limits = polycrank_robot.joint_limits
    x = np.array([-2.0, 5.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    clamped = limits.clamp(x)
    # q = T⁻¹ x = (-2, 7, -5, 0, 0, 0, 0): only q2 is outside, and is clipped to 2π
    q = np.linalg.solve(polycrank_robot.joint_map.matrix, clamped)
    assert np.allclose(q, [-2.0, TWO_PI, -5.0, 0, 0, 0, 0], atol=1e-12)
    assert limits.contains(clamped)


def test_identity_map_limits_are_the_urdf_limits(panda_robot):
    limits = panda_robot.joint_limits
    assert np.array_equal(limits.lower, panda_robot.model.lowerPositionLimit)
    assert np.array_equal(limits.upper, panda_robot.model.upperPositionLimit)
    x = panda_robot.x_reference.copy()
    x[3] = 0.0
    assert "joint 'panda_joint4' would be 0, above its upper limit" in limits.violation(x)
    assert np.array_equal(limits.clamp(x)[3], limits.upper[3])


def test_unbounded_limits_contain_everything():
    limits = JointLimits.unbounded(3)
    assert limits.contains(np.array([1e300, -1e300, 0.0])) and limits.violation([5.0, 6.0, 7.0]) is None
    assert np.all(np.isinf(limits.lower)) and limits.n == 3


def test_a_shear_map_box_by_interval_arithmetic():
    """x = [[1, 0], [-2, 1]] v + (1, 0) with 0 ≤ v ≤ 1: x1 ∈ [1, 2], x2 ∈ [-2, 1]."""
    jm = JointMap(np.array([[1.0, 0.0], [-2.0, 1.0]]), np.array([1.0, 0.0]))
    limits = JointLimits(jm, np.zeros(2), np.ones(2), ("a", "b"))
    assert np.allclose(limits.lower, [1.0, -2.0]) and np.allclose(limits.upper, [2.0, 1.0])
    assert limits.violation([1.5, -0.5]) is None  # v = (0.5, 0.5)
    assert limits.violation([1.5, 0.5]) == "joint 'b' would be 1.5, above its upper limit 1 by 0.5"  # v2 = 1.5


def test_inverted_or_nan_limits_are_refused_naming_the_joint():
    jm = JointMap.identity(2)
    with pytest.raises(InvalidValueError, match="joint 'b' has inverted limits: lower 1 > upper -1"):
        JointLimits(jm, np.array([0.0, 1.0]), np.array([1.0, -1.0]), ("a", "b"))
    with pytest.raises(InvalidValueError, match="joint 'x1' has a NaN limit"):
        JointLimits(jm, np.array([np.nan, 0.0]), np.ones(2))
    with pytest.raises(ShapeError, match="joint limits v_upper: expected 2 values, got 3"):
        JointLimits(jm, np.zeros(2), np.ones(3))
    held = JointLimits(jm, np.zeros(2), np.array([0.0, 1.0]))  # a joint held at one value
    assert held.contains(np.array([0.0, 0.5])) and not held.contains(np.array([0.1, 0.5]))
