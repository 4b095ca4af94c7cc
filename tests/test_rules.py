"""Quadrature rules over a region: points, weights, chunks and sizes."""

from __future__ import annotations

import numpy as np
import pytest

from extjac import polycrank as pc
from extjac.errors import InvalidValueError
from extjac.quadrature import (
    GaussRule,
    GradedGaussRule,
    Region,
    SobolRule,
    gauss_legendre,
    get_rule,
    graded_gauss_legendre,
)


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


@pytest.mark.parametrize("rule", [GaussRule(3), GradedGaussRule(), SobolRule(64)], ids=lambda r: r.name)
def test_no_coordinates_to_integrate_over_is_one_point_of_weight_one(rule):
    """ω may depend on none of the coordinates (a joint alone spans the null space)."""
    chunks = list(rule.chunks(Region([0.0, 1.0], [2.0, 3.0]), []))
    assert len(chunks) == 1 and chunks[0][0].shape == (1, 0) and chunks[0][1].tolist() == [1.0]


# ------------------------------------------------------------- bad arguments, sizes
@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: GaussRule("a"), "order must be an integer in [1, 1000], got 'a'"),
        (lambda: GaussRule(-5), "order must be an integer in [1, 1000], got -5"),
        (lambda: GaussRule(2.5), "order must be an integer in [1, 1000], got 2.5"),
        (lambda: GaussRule(10**6), "order must be an integer in [1, 1000], got 1000000"),
        (lambda: GaussRule(8, pieces=0), "pieces must be an integer ≥ 1, got 0"),
        (lambda: GaussRule(1000, pieces=10**4), "exceeds the limit of 1000000 nodes per coordinate"),
        (lambda: GradedGaussRule(layers=10**6), "layers must be an integer in [0, 100], got 1000000"),
        (lambda: GradedGaussRule(ratio=float("nan")), "grading ratio must be in (0, 1), got nan"),
        (lambda: GradedGaussRule(faces={0: "middle"}), "faces: the side of coordinate 0 must be"),
        (lambda: GradedGaussRule(faces={-1: "lower"}), "faces coordinate must be an integer ≥ 0, got -1"),
        (lambda: GradedGaussRule(smooth_order=0), "smooth_order must be an integer in [1, 1000], got 0"),
        (lambda: SobolRule(1), "points must be an integer in [2, 2147483648], got 1"),
        (lambda: SobolRule(2**40), "points must be an integer in [2, 2147483648], got 1099511627776"),
        (lambda: SobolRule(8, seed=-2), "seed must be an integer ≥ 0, got -2"),
        (lambda: get_rule("gauss", -5), "points must be an integer in [2, 2147483648], got -5"),
        (lambda: get_rule("gauss", 1e3 + 0.5), "points must be an integer in [2, 2147483648], got 1000.5"),
        (lambda: gauss_legendre(0.0, 1.0, "3"), "order must be an integer in [1, 1000], got '3'"),
        (lambda: gauss_legendre(1.0, 0.0, 3), "must have a < b, got [1.0, 0.0]"),
        (lambda: gauss_legendre(0.0, np.nan, 3), "b must be a finite number, got nan"),
        (lambda: graded_gauss_legendre(0.0, 1.0, 3, 2, 0.3, "sideways"), "toward must be 'lower', 'upper' or 'both'"),
    ],
)
def test_rules_refuse_bad_parameters(make, message):
    with pytest.raises(InvalidValueError) as err:
        make()
    assert message in str(err.value)


def test_tensor_rule_sizes_are_exact_and_refused_above_the_limit():
    """8 nodes over 100 coordinates: 8^100 points, exact (no int64 overflow), refused
    before any point is made, with the size, the limit and what to change."""
    from extjac.quadrature import MAX_RULE_POINTS

    box = Region(-np.ones(100), np.ones(100))
    assert GaussRule(8).size(box, range(100)) == 8**100
    assert GaussRule(8).size(box, range(10)) == 8**10 <= MAX_RULE_POINTS
    with pytest.raises(InvalidValueError) as err:
        next(GaussRule(8).chunks(box, list(range(100))))
    text = str(err.value)
    assert "gauss rule would have 2.04e+90 points over 100 coordinate(s) (8 nodes per coordinate)" in text
    assert "above the limit of 2147483648 (MAX_RULE_POINTS); use fewer points per axis, another rule (sobol)" in text
    wide = Region(-np.ones(256), np.ones(256))  # 32^256 is beyond a float
    with pytest.raises(InvalidValueError, match=r"would have about 10\^385 points over 256 coordinate"):
        GaussRule(32).check_size(wide, range(256))
    with pytest.raises(InvalidValueError, match=r"would have 5.5e\+11 points over 13 coordinate"):
        GaussRule(8).check_size(box, range(13))
    graded = GradedGaussRule(order=4, layers=7, pieces=1, faces={0: "both", 1: "upper"}, smooth_order=6)
    assert graded.size(box, [0, 1, 2]) == (2 * 4 * 8) * (4 * 8) * 6
    assert graded.size(box, [0, 1, 2]) == sum(1 for _ in np.concatenate([p for p, _ in graded.chunks(box, [0, 1, 2])]))


def test_chunks_check_the_coordinates_and_chunk_size():
    box = pc.region_d()
    with pytest.raises(InvalidValueError, match=r"coords must be an integer in \[0, 6\], got 7"):
        next(GaussRule(2).chunks(box, [7]))
    with pytest.raises(InvalidValueError, match=r"coords must be distinct, got \[1, 1\]"):
        next(SobolRule(8).chunks(box, [1, 1]))
    with pytest.raises(InvalidValueError, match="chunk_size must be an integer in"):
        next(SobolRule(8).chunks(box, [1], chunk_size=0))
