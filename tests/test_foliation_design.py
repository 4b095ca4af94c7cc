"""The foliation design (optimise_foliation, foliation_error, distribution_error) and the
adaptive characteristics of the geometric design (integrate_adaptive) on POLYCRANK.

Expected values come from an independent path (approximation_error, the fixed-step RK4 at
16384 steps, central differences of h), closed forms (principal angles, the straight
homotopy path of x5) or a re-derivation of the documented seeded starts.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from extjac import backend
from extjac import polycrank as pc
from extjac.augmenters import approximation_error
from extjac.augmenters.foliation_design import (
    _sine_squares,
    distribution_error,
    foliation_error,
    optimise_foliation,
)
from extjac.augmenters.geometric import GeometricAugmenter
from extjac.augmenters.region_check import inspect_region
from extjac.errors import AugmenterError, FitError, InvalidValueError
from extjac.quadrature import GaussRule, GradedGaussRule, Region

#: The corner of D where 16 fixed RK4 steps are wrong (x5 within 6e-3 of the singular x5 = π).
CORNER = np.array([1.56841, 1.57418, 0.35406, 1.39388, 3.13582, 0.7859, 1.5708])
#: The coordinates the optimiser moves the zero-leaf on: those ω depends on, without the leaf x4.
FREE_C = [0, 1, 2, 4]


def middle_half() -> Region:
    """The middle half of D, away from every singular face."""
    D = pc.region_d()
    return Region(D.lower + 0.25 * D.widths, D.upper - 0.25 * D.widths)


def middle_points() -> np.ndarray:
    """Three configurations inside the middle half, off its centre, shape (3, 7)."""
    mid = middle_half()
    return mid.center + np.array([[0.1], [-0.2], [0.3]]) * mid.widths * np.array([1, -1, 1, 1, -1, 1, 1])


@pytest.fixture(autouse=True, scope="module")
def python_backend() -> Iterator[None]:
    """The Python reference throughout (the closed-form ω is not the core's anyway)."""
    with backend.use("python"):
        yield


@pytest.fixture(scope="module")
def optimised(python_backend):
    """The acceptance run: free zero-leaf, defaults (~15 s, so once)."""
    return optimise_foliation(pc.geometric_augmenter(), middle_half())


# ------------------------------------------------------------------ 1. acceptance
def test_optimised_zero_leaf_lowers_E_by_a_third_at_least(optimised):
    assert optimised.after.error <= 0.7 * optimised.before.error
    assert optimised.status.value == "converged"


def test_before_and_after_agree_with_approximation_error(optimised):
    """E(h) on the optimiser's own nodes equals the generic quadrature on GaussRule(4)."""
    mid, cod = middle_half(), pc.codistribution()
    before = approximation_error(pc.geometric_augmenter(), cod, mid, GaussRule(4))
    after = approximation_error(optimised.augmenter, cod, mid, GaussRule(4))
    assert optimised.before.error == pytest.approx(before.error, rel=1e-10)
    assert optimised.after.error == pytest.approx(after.error, rel=1e-10)
    assert optimised.before.relative_error == pytest.approx(before.relative_error, rel=1e-10)
    assert optimised.before.points == before.points == 4**5


def test_optimised_design_keeps_its_leaf_and_stays_in_the_region(optimised):
    design, mid = optimised.augmenter, middle_half()
    assert design.leaf == (3,) and design.direction is None
    c = design.zero_leaf
    # the bounds hold c on the free coordinates only; the leaf entry is zeroed by the design
    assert np.all(c[FREE_C] >= mid.lower[FREE_C]) and np.all(c[FREE_C] <= mid.upper[FREE_C])
    assert not np.allclose(c[FREE_C], pc.zero_leaf_point()[FREE_C])
    assert set(optimised.quadrature_error) == {"before", "after", "rk4_steps"}
    assert all(0 <= q < 1e-2 for q in optimised.quadrature_error.values())


def test_distribution_error_drops_with_E(optimised):
    """The normalisation-free measure agrees in direction (same leaves: same normalisation)."""
    assert 0 <= optimised.after.distribution_error < optimised.before.distribution_error <= 1
    assert distribution_error(optimised.augmenter, middle_half()) == optimised.after.distribution_error


# ---------------------------------------------------------------- 2. determinism
def _short_run(seed: int):
    # order 2 (32 nodes) keeps three runs cheap; determinism does not depend on the rule
    return optimise_foliation(pc.geometric_augmenter(), middle_half(), order=2, max_iterations=3, starts=2, seed=seed)


def test_runs_are_bit_identical_and_the_seed_moves_the_second_start():
    a, b, other = _short_run(5), _short_run(5), _short_run(6)
    assert np.array_equal(a.augmenter.zero_leaf, b.augmenter.zero_leaf)
    assert a.after.error == b.after.error and a.optimiser["runs"] == b.optimiser["runs"]
    # the first start is the design itself, whatever the seed
    assert other.optimiser["runs"][0] == a.optimiser["runs"][0]
    assert other.optimiser["runs"][1]["fun"] != a.optimiser["runs"][1]["fun"]
    # the documented start: c uniform in the region on the free coordinates, default_rng(seed);
    # L-BFGS-B returns a point no worse than its start
    mid = middle_half()
    for seed, run in ((5, a), (6, other)):
        c = pc.zero_leaf_point()
        c[FREE_C] = mid.lower[FREE_C] + np.random.default_rng(seed).random(4) * mid.widths[FREE_C]
        start = foliation_error(pc.geometric_augmenter(zero_leaf=c), mid, order=2).error
        assert run.optimiser["runs"][1]["fun"] <= start


# -------------------------------------------------------- 3. free leaf direction
def test_free_direction_gives_a_unit_direction_and_a_consistent_Dh():
    res = optimise_foliation(pc.geometric_augmenter(), middle_half(), order=3, max_iterations=3,
                             free=("zero_leaf", "direction"))
    assert res.free == ("zero_leaf", "direction")
    V = res.augmenter.direction
    assert V is not None and V.shape == (7, 1)
    assert float(np.linalg.norm(V)) == pytest.approx(1.0, abs=1e-14)
    assert not np.allclose(V[:, 0], np.eye(7)[3])  # it did move off x4
    design, step = res.augmenter, 1e-4
    for x in middle_points():
        E = np.eye(7) * step
        central = (design.value(x + E) - design.value(x - E))[:, 0] / (2 * step)
        np.testing.assert_allclose(design.differential(x)[0], central, atol=1e-6)
        np.testing.assert_allclose(design.with_dh("sensitivity").differential(x)[0], central, atol=1e-6)


# ------------------------------------------------- 4. principal angles, closed form
def test_sine_squares_of_parallel_and_orthogonal_forms():
    rng = np.random.default_rng(1)
    W = rng.normal(size=(5, 1, 7))
    assert np.allclose(_sine_squares(2 * W, W), 0.0, atol=1e-12)
    # D ⟂ W: remove W's component from random rows
    D = rng.normal(size=(5, 1, 7))
    D -= np.sum(D * W, axis=2, keepdims=True) / np.sum(W * W, axis=2, keepdims=True) * W
    np.testing.assert_allclose(_sine_squares(D, W), 1.0, atol=1e-12)


@pytest.mark.parametrize("theta", [0.0, 0.3, 1.0, np.pi / 2])
def test_sine_squares_of_planes_at_a_known_angle(theta):
    """span{e1, e2} against span{e1, cos θ e2 + sin θ e3}: principal angles 0 and θ; any
    invertible mix of the rows keeps the row space."""
    e = np.eye(7)
    D = np.stack([e[0], e[1]])[None]
    W = np.stack([e[0], np.cos(theta) * e[1] + np.sin(theta) * e[2]])[None]
    mix = np.array([[2.0, 1.0], [-0.5, 3.0]])
    assert _sine_squares(D, W)[0] == pytest.approx(np.sin(theta) ** 2, abs=1e-12)
    assert _sine_squares(mix @ D, 3 * W)[0] == pytest.approx(np.sin(theta) ** 2, abs=1e-12)


def test_sine_squares_adds_two_principal_angles():
    a, b = 0.4, 1.1
    e = np.eye(7)
    D = np.stack([e[0], e[1]])[None]
    W = np.stack([np.cos(a) * e[0] + np.sin(a) * e[2], np.cos(b) * e[1] + np.sin(b) * e[3]])[None]
    assert _sine_squares(D, W)[0] == pytest.approx(np.sin(a) ** 2 + np.sin(b) ** 2, abs=1e-12)


def test_distribution_error_is_the_mean_squared_sine_on_the_gauss_nodes():
    """r = 1: sin² = 1 − (Dh·ω)² / (‖Dh‖² ‖ω‖²), averaged with the Gauss weights over D's middle."""
    mid, design = middle_half(), pc.geometric_augmenter()
    dep = list(inspect_region(design.codistribution, mid).dependent)
    pts, w = next(iter(GaussRule(2).chunks(mid, dep, 1 << 12)))
    X = np.repeat(mid.center[None], pts.shape[0], axis=0)
    X[:, dep] = pts
    Dh, W = design.differential(X)[:, 0], pc.omega(X)
    sin2 = 1 - np.sum(Dh * W, axis=1) ** 2 / (np.sum(Dh**2, axis=1) * np.sum(W**2, axis=1))
    rest = [j for j in range(7) if j not in dep]
    expected = float(np.sum(w * sin2)) * float(np.prod(mid.widths[rest])) / mid.volume
    assert distribution_error(design, mid, order=2) == pytest.approx(expected, rel=1e-9)
    assert 0 < expected < 1


# ------------------------------------------------------------------ 5. bad input
@pytest.mark.parametrize("free", [(), ("bogus",), ("zero_leaf", "bogus")])
def test_nothing_or_something_unknown_to_optimise_is_refused(free):
    with pytest.raises(AugmenterError, match="free parameters must be some of zero_leaf, direction"):
        optimise_foliation(pc.geometric_augmenter(), middle_half(), free=free)


def test_zero_starts_is_refused():
    with pytest.raises(InvalidValueError, match="starts"):
        optimise_foliation(pc.geometric_augmenter(), middle_half(), starts=0)


def test_a_region_of_another_dimension_is_refused():
    mid = middle_half()
    with pytest.raises(FitError, match="n = 7 coordinates but the region has 6"):
        optimise_foliation(pc.geometric_augmenter(), Region(mid.lower[:6], mid.upper[:6]))


# ------------------------------------------------------ 6. adaptive characteristics
def test_adaptive_characteristic_at_a_corner_matches_16384_rk4_steps():
    design = pc.geometric_augmenter(zero_leaf=pc.region_d().center)
    c = design.integrate_adaptive(CORNER)
    assert c.h.shape == (1, 1) and c.Dh.shape == (1, 1, 7)
    assert bool(c.resolved[0]) and int(c.steps[0]) > 0
    h_ref = design.with_steps(16384).value(CORNER)
    dh_ref = design.with_dh("sensitivity").with_steps(16384).differential(CORNER)
    np.testing.assert_allclose(c.h[0], h_ref, rtol=0, atol=1e-8)
    np.testing.assert_allclose(c.Dh[0], dh_ref, rtol=0, atol=1e-6)
    # the point is hard: the design's own 16 steps are far off here
    assert abs(design.value(CORNER)[0] - h_ref[0]) > 1.0


def test_adaptive_characteristics_in_the_middle_match_16_rk4_steps():
    design = pc.geometric_augmenter(zero_leaf=pc.region_d().center)
    X = middle_points()
    c = design.integrate_adaptive(X)
    assert c.resolved.all() and np.all(c.steps > 0)
    np.testing.assert_allclose(c.h, design.value(X), rtol=0, atol=1e-8)
    np.testing.assert_allclose(c.Dh, design.with_dh("sensitivity").differential(X), rtol=0, atol=1e-6)


# --------------------------------------------------- 7. leaving the regular region
def leaving_region() -> Region:
    """D with x5 in [2.6, 3.0]: regular (x5 < π), so the region check accepts it."""
    D = pc.region_d()
    lower, upper = D.lower.copy(), D.upper.copy()
    lower[4], upper[4] = 2.6, 3.0
    return Region(lower, upper)


def leaving_design() -> GeometricAugmenter:
    """A zero-leaf at x5 = 3.4, beyond the singular x5 = π."""
    c = leaving_region().center
    c[4] = 3.4
    return pc.geometric_augmenter(zero_leaf=c)


def leaving_nodes() -> np.ndarray:
    """The nodes of GradedGaussRule(2, 1, smooth 2) on the leaving region, shape (512, 7)."""
    region, design = leaving_region(), leaving_design()
    report = inspect_region(design.codistribution, region)
    rule = GradedGaussRule(order=2, layers=1, smooth_order=2).with_faces(report.graded_faces)
    dep = list(report.dependent)
    pts = np.concatenate([p for p, _ in rule.chunks(region, dep, 1 << 12)])
    X = np.repeat(region.center[None], pts.shape[0], axis=0)
    X[:, dep] = pts
    return X


def test_every_characteristic_from_the_leaving_region_crosses_x5_pi():
    """Closed form: x5 on Φ_t is t x5 + (1 − t) c5 (x5 is transverse), = π at
    t* = (c5 − π) / (c5 − x5), inside (0, 1) for every x5 < π < c5."""
    X, c5 = leaving_nodes(), leaving_design().zero_leaf[4]
    t_star = (c5 - np.pi) / (c5 - X[:, 4])
    assert np.all((t_star > 0) & (t_star < 1))


def test_integrate_adaptive_leaves_crossing_points_unresolved_without_raising():
    c = leaving_design().integrate_adaptive(leaving_nodes(), rtol=1e-8)
    assert c.resolved.shape == (512,)
    assert np.count_nonzero(~c.resolved) >= 0.95 * 512


def test_integrate_adaptive_leaves_every_crossing_point_unresolved():
    """Also those whose steps go over x5 = π without evaluating ω there: the orientation's sign gives them away."""
    c = leaving_design().integrate_adaptive(leaving_nodes(), rtol=1e-8)
    assert not c.resolved.any()


def test_integrate_adaptive_does_not_raise_when_a_batch_leaves_at_once():
    """A directed design whose characteristic through this point meets a singular ω mid-step."""
    region = leaving_region()
    c = region.center
    c[4] = 3.0
    design = pc.geometric_augmenter(zero_leaf=c)._replace(direction=[0, 0, 0, 1, -0.5, 0, 0])
    x = [0.8972833659407732, 1.669856917739864, 1.7546223938976602, 0.029830424923255407, 2.771357501010259,
         0.6529191509875556, 0.2684187034345876]
    out = design.integrate_adaptive(x)
    assert not out.resolved[0]


def test_one_iteration_is_max_steps_not_converged():
    """L-BFGS-B stopped by its iteration limit says so (and still reports both E's)."""
    result = optimise_foliation(pc.geometric_augmenter(), middle_half(), order=3, max_iterations=1)
    assert result.status.value == "max_steps" and "1 iterations" in result.reason
    assert result.after.error <= result.before.error


def test_moving_leaves_are_measured_in_the_start_normalisation():
    """With the direction free, E is ∫ ‖(Dh − ω_v) / (ω_v · e4)‖² (r = 1: M = 1 / (ω_v · v0)),
    recomputed here from the design's own Dh and forms on the Gauss nodes; its own-normalisation
    E is ∫ ‖Dh − ω_v‖²."""
    result = optimise_foliation(pc.geometric_augmenter(), middle_half(), free=("zero_leaf", "direction"),
                                order=2, max_iterations=3)
    design = result.augmenter
    region = middle_half()
    dep = [0, 1, 2, 3, 4]
    pts, w = (np.concatenate(a) for a in zip(*GaussRule(2).chunks(region, dep, 1 << 12), strict=True))
    X = np.repeat(region.center[None], pts.shape[0], axis=0)
    X[:, dep] = pts
    w = w * float(np.prod(region.widths[5:]))
    Dh, W = design.differential(X)[:, 0], design.codistribution.value(X)[:, 0]
    scale = W[:, 3]  # ω_v · e4
    start = float(np.sum(w * np.sum(((Dh - W) / scale[:, None]) ** 2, axis=1)))
    own = float(np.sum(w * np.sum((Dh - W) ** 2, axis=1)))
    assert result.after.error == pytest.approx(start, rel=1e-10)
    assert result.after.own_error == pytest.approx(own, rel=1e-10)
    assert result.before.error == result.before.own_error  # the start's leaves: one normalisation
