"""Leaves along general directions: ω normalised on them (ω V = I), the geometric design
along them (r = 1 on POLYCRANK's Eq. 26, r = 3 on a position-only UR5), checked against
the coordinate design, the task Jacobian and differences of h."""

from __future__ import annotations

import numpy as np
import pytest

import extjac
from extjac import backend
from extjac import polycrank as pc
from extjac.augmenters.geometric import GeometricAugmenter
from extjac.augmenters.geometric_settings import GeometricSettings
from extjac.augmenters.leaves import leaf_directions
from extjac.codistribution import DirectedCodistribution, TaskCodistribution
from extjac.errors import AugmenterError, CodistributionError
from extjac.inverses import ExtendedJacobian
from extjac.task_maps import FrameTaskMap
from helpers import differences_of_h

E4 = np.eye(7)[3]


def middle_points(count: int = 6, seed: int = 3) -> np.ndarray:
    """Seeded configurations in the middle half of POLYCRANK's D."""
    D = pc.region_d()
    return D.lower + D.widths * (0.25 + 0.5 * np.random.default_rng(seed).random((count, 7)))


def tilted(seed: int = 1, size: float = 0.05) -> np.ndarray:
    """A unit vector near e4."""
    v = E4 + size * np.random.default_rng(seed).standard_normal(7)
    return v / np.linalg.norm(v)



def test_direction_along_a_coordinate_is_the_coordinate_design():
    X = middle_points()
    c = pc.region_d().center
    coordinate = pc.geometric_augmenter(zero_leaf=c, dh="sensitivity").with_steps(32)
    along = GeometricAugmenter(pc.codistribution(), c, settings=GeometricSettings(steps=32, dh="sensitivity"),
                               direction=E4)
    assert along.direction is not None and coordinate.direction is None
    assert np.max(np.abs(along.value(X) - coordinate.value(X))) <= 1e-12
    assert np.max(np.abs(along.differential(X) - coordinate.differential(X))) <= 1e-10


def test_directed_forms_annihilate_the_jacobian_and_are_normalised():
    X = middle_points()
    v = tilted()
    cod = DirectedCodistribution(pc.codistribution(), v)
    W = cod.value(X)[:, 0]
    assert np.allclose(W @ v, 1.0, atol=1e-12)
    J = pc.jacobian(X)  # the closed-form task Jacobian (Eq. 25), not the forms' own code
    assert np.max(np.abs(np.einsum("nij,nj->ni", J, W))) <= 1e-10 * np.max(np.abs(W))


def test_directed_forms_jacobian_against_differences():
    X = middle_points(3)
    cod = DirectedCodistribution(pc.codistribution(), tilted(2))
    step = 1e-6
    fd = np.stack([(cod.value(X + step * e) - cod.value(X - step * e)) / (2 * step) for e in np.eye(7)], axis=-1)
    assert np.max(np.abs(cod.jacobian(X) - fd)) <= 1e-6


@pytest.mark.parametrize("dh", ["fd", "sensitivity"])
def test_directed_dh_agrees_with_differences_of_h(dh):
    X = middle_points()
    aug = GeometricAugmenter(pc.codistribution(), pc.region_d().center, settings=GeometricSettings(steps=32, dh=dh),
                             direction=tilted())
    assert np.max(np.abs(aug.differential(X) - differences_of_h(aug, X))) <= 1e-6


def test_zero_leaf_loses_its_component_along_the_direction():
    v = tilted()
    c = pc.region_d().center
    aug = GeometricAugmenter(pc.codistribution(), c, direction=v)
    assert abs(aug.zero_leaf @ v) <= 1e-14
    # on the zero-leaf h is the coordinate along the leaf: z(0) = z(1) when X̃ = 0
    p = aug.zero_leaf + 0.7 * v
    assert abs(aug.value(p)[0] - 0.7) <= 1e-14


@pytest.fixture(scope="module")
def ur5():
    with backend.use("python"):
        robot = extjac.load_robot("ur5")
        return FrameTaskMap(robot, "tool0", "position")


def test_three_plane_leaves_on_a_position_only_ur5(ur5):
    with backend.use("python"):
        leaf = TaskCodistribution(ur5).leaf
        V = np.eye(ur5.n)[:, list(leaf)] + 0.05 * np.random.default_rng(4).standard_normal((ur5.n, 3))
        aug = GeometricAugmenter(ur5, ur5.reference, direction=V, settings=GeometricSettings(dh="sensitivity"))
        assert aug.direction.shape == (6, 3) and np.allclose(aug.direction.T @ aug.direction, np.eye(3), atol=1e-14)
        X = ur5.reference + np.random.default_rng(5).uniform(-0.2, 0.2, size=(5, ur5.n))
        assert np.max(np.abs(aug.differential(X) - differences_of_h(aug, X))) <= 1e-6
        inv = ExtendedJacobian(aug)
        for x in X:
            J = ur5.jacobian(x)
            Je = inv.matrix(x, J)
            assert np.max(np.abs(J @ Je - np.eye(3))) <= 1e-9
            assert np.max(np.abs(aug.differential(x) @ Je)) <= 1e-9


@pytest.mark.parametrize(
    ("direction", "match"),
    [
        (np.zeros(7), "span"),
        (np.full(7, np.nan), "finite"),
        (np.ones(6), "length 7"),
        ("x4", "length 7"),
    ],
)
def test_bad_directions(direction, match):
    with pytest.raises(AugmenterError, match=match):
        GeometricAugmenter(pc.codistribution(), pc.region_d().center, direction=direction)


def test_leaf_directions_orthonormalises_and_keeps_the_sense():
    V = leaf_directions([[2.0, 0.0], [1.0, 1.0], [0.0, 0.0]], 3, 2)
    assert np.allclose(V.T @ V, np.eye(2), atol=1e-14)
    assert V[0, 0] > 0 and np.allclose(V[:, 0], [2, 1, 0] / np.sqrt(5))
    with pytest.raises(AugmenterError, match="span 2"):
        leaf_directions([[1.0, 2.0], [1.0, 2.0], [0.0, 0.0]], 3, 2)


def test_directed_codistribution_refuses_non_orthonormal_directions():
    with pytest.raises(CodistributionError, match="orthonormal"):
        DirectedCodistribution(pc.codistribution(), 2 * E4)
    with pytest.raises(CodistributionError, match="length 7"):
        DirectedCodistribution(pc.codistribution(), np.ones(3))


def test_a_direction_across_the_null_space_is_singular():
    x = middle_points(1)[0]
    w = pc.omega(x)
    v = np.cross(np.r_[w[:3]], [0.0, 0.0, 1.0])  # ⟂ to ω's first three entries, so ω·v = 0
    v = np.r_[v, 0.0, 0.0, 0.0, 0.0] / np.linalg.norm(v)
    cod = DirectedCodistribution(pc.codistribution(), v)
    with pytest.raises(CodistributionError, match="leaf direction"):
        cod.value(x)


def test_directed_designs_refuse_collocation_and_k():
    with pytest.raises(AugmenterError, match="along a direction"):
        GeometricAugmenter(pc.codistribution(), pc.region_d().center,
                           settings=GeometricSettings(integrator="collocation"), direction=tilted())
    aug = GeometricAugmenter(pc.codistribution(), pc.region_d().center, direction=tilted())
    with pytest.raises(AugmenterError, match="direction"):
        _ = aug.k
    assert "direction" in repr(aug) and aug.core_augmenter() is None


def test_with_steps_keeps_the_direction():
    aug = GeometricAugmenter(pc.codistribution(), pc.region_d().center, direction=tilted())
    again = aug.with_steps(32)
    assert np.array_equal(again.direction, aug.direction) and not again.direction.flags.writeable
    assert np.allclose(again.zero_leaf, aug.zero_leaf, rtol=0.0, atol=1e-15)  # P (P c) = P c up to rounding
