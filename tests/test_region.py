"""Boxes of joint space and their probe points."""

from __future__ import annotations

import numpy as np
import pytest

from extjac import polycrank as pc
from extjac.errors import InvalidValueError, RegionError
from extjac.quadrature import Region


def test_region_basics():
    D = pc.region_d()
    assert D.n == 7 and np.isclose(D.volume, np.prod(D.widths))
    assert D.contains(D.center) and not D.contains(D.upper + 1)
    assert D.face(4, "upper") == "x5 = 3.14059 (upper face)"


@pytest.mark.parametrize("lower, upper, fragment", [
    ([0, 1], [1, 0.5], "inverted in x2: lower 1 must be below upper 0.5"),
    ([0, 1], [1, 1], "empty in x2"),
    ([0, np.nan], [1, 2], "must be finite: x2"),
    ([0, 0], [1, np.inf], "must be finite"),
    ([0, 0], [1, 1, 1], "same length"),
    (["a", 0], [1, 1], "must be numbers"),
])
def test_bad_regions(lower, upper, fragment):
    with pytest.raises(RegionError, match=fragment):
        Region(lower, upper)


def test_region_around_is_clipped():
    R = Region.around([0.0, 1.0], 0.5, lower_limits=[-0.2, -5], upper_limits=[5, 1.2])
    assert np.allclose(R.lower, [-0.2, 0.5]) and np.allclose(R.upper, [0.5, 1.2])


def test_probe_points_see_the_centre_the_faces_and_the_corners():
    from extjac.quadrature import probe_points

    R = Region([0, 1, -1, 2], [1, 3, 2, 2.5])
    X = probe_points(R, samples=5, seed=3)
    assert X.shape == (1 + 2 * 4 + 2 * 5, 4) and np.all(R.contains(X))
    assert np.array_equal(X[0], R.center)
    faces = X[1:9].reshape(4, 2, 4)
    for j in range(4):
        for side, bound in ((0, R.lower), (1, R.upper)):
            expected = R.center.copy()
            expected[j] = bound[j]
            assert np.array_equal(faces[j, side], expected)
    corners = X[14:]
    assert np.all((corners == R.lower) | (corners == R.upper))
    assert np.array_equal(probe_points(R, samples=5, seed=3), X)  # seeded
    assert not np.array_equal(probe_points(R, samples=5, seed=4)[9:], X[9:])


def test_probe_points_on_chosen_coordinates_keep_the_others_at_the_centre():
    from extjac.quadrature import probe_points

    R = pc.region_d()
    X = probe_points(R, samples=8, coords=[0, 4])
    assert X.shape == (1 + 4 + 16, 7)
    assert np.array_equal(X[:, [1, 2, 3, 5, 6]], np.repeat(R.center[None, [1, 2, 3, 5, 6]], 21, axis=0))
    assert probe_points(R, samples=0, coords=[]).shape == (1, 7)


def test_region_around_checks_its_centre_and_widths():
    from extjac.errors import ShapeError

    lo, hi = -np.ones(7), np.ones(7)
    with pytest.raises(ShapeError, match=r"center: expected 7 values \(as many as lower_limits\), got 3"):
        Region.around([0.0, 0.0, 0.0], 0.5, lo, hi)
    with pytest.raises(ShapeError, match=r"center: expected one value per coordinate"):
        Region.around(0.0, 0.5)
    with pytest.raises(InvalidValueError, match="center: all values must be finite, got nan"):
        Region.around([np.nan, 0.0], 0.5)
    with pytest.raises(InvalidValueError, match="center: expected real numbers"):
        Region.around(np.zeros(2, dtype=complex), 0.5)
    with pytest.raises(InvalidValueError, match="half_width must be positive and finite, got -0.5"):
        Region.around([0.0, 0.0], -0.5)
    with pytest.raises(ShapeError, match="half_width: expected 2 values, got 3"):
        Region.around([0.0, 0.0], [0.1, 0.2, 0.3])
    box = Region.around([0.0, 0.9], [0.5, 0.25], [-1.0, -1.0], [1.0, 1.0])
    assert np.allclose(box.lower, [-0.5, 0.65]) and np.allclose(box.upper, [0.5, 1.0])
    assert np.allclose(Region.around([0.0, 0.0], 0.5, [-np.inf, -0.2], [np.inf, 0.1]).lower, [-0.5, -0.2])


def test_region_refuses_complex_points_and_bounds():
    box = pc.region_d()
    with pytest.raises(InvalidValueError, match="x: expected real numbers, got complex values"):
        box.contains(box.center + 1e-3j)
    with pytest.raises(RegionError, match="region bounds must be real numbers"):
        Region(np.zeros(2, dtype=complex), np.ones(2))
    assert box.contains(box.center) is True and box.contains(np.stack([box.center, box.upper + 1])).tolist() == [
        True, False]


def test_probe_points_check_their_arguments():
    from extjac.quadrature import probe_points

    box = pc.region_d()
    with pytest.raises(InvalidValueError, match="samples must be an integer in"):
        probe_points(box, -1)
    with pytest.raises(InvalidValueError, match="seed must be an integer ≥ 0"):
        probe_points(box, 4, seed=-1)
    with pytest.raises(InvalidValueError, match=r"coords must be an integer in \[0, 6\], got 9"):
        probe_points(box, 4, coords=[9])
    assert probe_points(box, 4, coords=[0, 4]).shape == (1 + 4 + 8, 7)


def test_regions_stop_at_the_coordinate_bound():
    edge = Region([-1000, 0], [1000, 1])  # the bound itself is inside
    assert edge.widths.tolist() == [2000, 1]
    with pytest.raises(RegionError, match=r"within ±1000 \(MAX_COORDINATE.*\): x2 has \[0, 1000.5\]"):
        Region([-1, 0], [1, 1000.5])
    with pytest.raises(RegionError, match=r"x1 has \[-1e\+16, 1e\+16\] \(2 coordinates affected\)"):
        Region([-1e16, -1e16], [1e16, 1e16])


def test_around_clips_unlimited_joints_to_the_bound():
    # ±1e16 is how URDF loaders spell "no limit"; ±inf and no limits at all behave alike
    for lower, upper in (([-1e16, 0.0], [1e16, 1.0]), ([-np.inf, 0.0], [np.inf, 1.0])):
        box = Region.around([0.0, 0.5], 5000.0, lower, upper)
        assert box.lower.tolist() == [-1000.0, 0.0] and box.upper.tolist() == [1000.0, 1.0]
    box = Region.around([999.0, 0.0], 3.0)
    assert box.lower.tolist() == [996.0, -3.0] and box.upper.tolist() == [1000.0, 3.0]
    with pytest.raises(InvalidValueError, match=r"center must be within ±1000.*: x1 has -1001"):
        Region.around([-1001.0, 0.0], 3.0)


def test_embed_sets_the_given_coordinates_and_centres_the_others():
    box = Region([0.0, -1.0, 2.0], [1.0, 1.0, 4.0])
    X = box.embed([2, 0], np.array([[2.5, 0.1], [3.5, 0.9]]))
    assert X.tolist() == [[0.1, 0.0, 2.5], [0.9, 0.0, 3.5]]
