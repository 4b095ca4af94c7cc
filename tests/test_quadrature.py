"""Regions and quadrature rules."""

from __future__ import annotations

import numpy as np
import pytest

from extjac import polycrank as pc
from extjac.errors import InvalidValueError, RegionError
from extjac.quadrature import (
    GaussRule,
    GradedGaussRule,
    Region,
    SobolRule,
    gauss_legendre,
    get_rule,
    graded_gauss_legendre,
)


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


def test_gauss_legendre_is_exact_for_polynomials():
    nodes, weights = gauss_legendre(0.5, 2.0, 4, pieces=3)
    for p in range(8):  # 4 nodes: exact to degree 7
        assert np.isclose(np.sum(weights * nodes**p), (2.0 ** (p + 1) - 0.5 ** (p + 1)) / (p + 1), rtol=1e-13)


@pytest.mark.parametrize("toward", ["lower", "upper", "both"])
def test_graded_rule_resolves_a_near_singularity(toward):
    eps = 1e-3
    nodes, weights = graded_gauss_legendre(0.0, 1.0, 4, 7, 0.35, toward)
    assert np.isclose(weights.sum(), 1.0) and np.all(np.diff(nodes) > 0)
    assert nodes.min() > 0 and nodes.max() < 1
    f = {"lower": lambda x: 1 / (x + eps), "upper": lambda x: 1 / (1 - x + eps),
         "both": lambda x: 1 / (x + eps) + 1 / (1 - x + eps)}[toward]
    exact = np.log((1 + eps) / eps) * (2 if toward == "both" else 1)
    graded_error = abs(np.sum(weights * f(nodes)) / exact - 1)
    assert graded_error < 1e-4
    plain_n, plain_w = gauss_legendre(0.0, 1.0, nodes.size)
    # as many points, not graded: at least ten times worse
    assert abs(np.sum(plain_w * f(plain_n)) / exact - 1) > 10 * graded_error


def test_graded_rule_bad_parameters():
    with pytest.raises(InvalidValueError, match="ratio must be in"):
        GradedGaussRule(ratio=1.5)
    with pytest.raises(InvalidValueError, match="toward"):
        graded_gauss_legendre(0, 1, 4, 3, 0.3, "middle")


@pytest.mark.parametrize(
    "rule", [GaussRule(3, pieces=2), GradedGaussRule(faces={0: "both", 2: "upper"}), SobolRule(1000)]
)
def test_chunks_cover_the_rule_once(rule):
    R = Region([0, 1, -1], [1, 3, 2])
    coords = [0, 1, 2]
    chunks = list(rule.chunks(R, coords, chunk_size=100))
    assert all(p.shape[0] <= 128 for p, _ in chunks)
    pts = np.vstack([p for p, _ in chunks])
    w = np.concatenate([w for _, w in chunks])
    assert pts.shape == (rule.size(R, coords), 3)
    assert np.isclose(w.sum(), R.volume)
    assert np.all(R.contains(pts))
    # a polynomial integral: ∫ x1 x2^2 over the box
    exact = 0.5 * (27 - 1) / 3 * 3
    tol = 1e-12 if not isinstance(rule, SobolRule) else 2e-2
    assert abs(np.sum(w * pts[:, 0] * pts[:, 1] ** 2) / exact - 1) < tol
    if not isinstance(rule, SobolRule):
        assert len({p.tobytes() for p in pts}) == pts.shape[0]


def test_rule_on_a_subset_of_coordinates():
    R = pc.region_d()
    pts, w = next(GaussRule(2).chunks(R, [0, 4]))
    assert pts.shape == (4, 2) and np.isclose(w.sum(), R.widths[0] * R.widths[4])


def test_sobol_rounds_to_a_power_of_two():
    assert SobolRule(1000).points == 1024


def test_get_rule():
    assert isinstance(get_rule("graded"), GradedGaussRule)
    assert get_rule("sobol", 5000).points == 8192
    assert get_rule("gauss", 3 ** 5).order == 3
    with pytest.raises(InvalidValueError, match="unknown quadrature rule 'simpson'; valid rules: graded"):
        get_rule("simpson")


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


@pytest.mark.parametrize("rule", [GaussRule(3), GradedGaussRule(), SobolRule(64)], ids=lambda r: r.name)
def test_no_coordinates_to_integrate_over_is_one_point_of_weight_one(rule):
    """ω may depend on none of the coordinates (a joint alone spans the null space)."""
    chunks = list(rule.chunks(Region([0.0, 1.0], [2.0, 3.0]), []))
    assert len(chunks) == 1 and chunks[0][0].shape == (1, 0) and chunks[0][1].tolist() == [1.0]
