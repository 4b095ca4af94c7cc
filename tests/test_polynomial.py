"""Polynomial augmenters: monomial bases, differentials, JSON, compatibility."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import extjac
from extjac import polycrank as pc
from extjac.augmenters import (
    FORMAT_VERSION,
    DesignInfo,
    MonomialBasis,
    PolynomialAugmenter,
    load_augmenter,
    random_polynomial_augmenter,
)
from extjac.errors import AugmenterError, InvalidValueError, OutputError
from extjac.methods import make_inverse
from helpers import central_difference


def eq28_by_hand(x):
    """Eq. 28 typed in from the paper, independently of the basis machinery."""
    x1, x2, x3, x4, x5 = x[:5]
    return (0.860096 * x1 - 0.293629 * x1**2 - 8.55278 * x2 - 0.475787 * x1 * x2 + 0.485924 * x2**2
            - 3.26389 * x3 - 1.04843 * x1 * x3 + 1.73457 * x2 * x3 + 3.1366 * x4 + 0.354132 * x1 * x4
            + 0.584715 * x2 * x4 + 11.1985 * x5 + 1.34538 * x1 * x5 + 2.22106 * x2 * x5
            - 1.60976 * x4 * x5 - 4.09794 * x5**2)


def test_eq28_matches_the_printed_formula():
    aug = pc.eq28_augmenter()
    X = np.random.default_rng(0).uniform(-2, 2, size=(50, 7))
    assert np.allclose(aug.value(X)[:, 0], [eq28_by_hand(x) for x in X], rtol=1e-14, atol=1e-12)
    assert aug.value(X[0]).shape == (1,) and aug.differential(X[0]).shape == (1, 7)
    assert aug.coefficients_by_name() == pc.EQ28_COEFFICIENTS


@settings(max_examples=60, deadline=None)
@given(x=st.lists(st.floats(-2, 2), min_size=7, max_size=7).map(np.array), seed=st.integers(0, 1000))
def test_differential_matches_finite_differences(x, seed):
    aug = random_polynomial_augmenter(7, 3, seed=seed, r=2)
    D = aug.differential(x)
    D_fd = central_difference(aug.value, x, step=1e-5)
    assert np.allclose(D, D_fd, atol=1e-6 * (1 + np.abs(D).max()))


def test_json_round_trip_is_exact(tmp_path):
    aug = random_polynomial_augmenter(7, 2, seed=4, r=3, info=DesignInfo("panda", "panda_hand", "zyx"))
    path = aug.save(tmp_path / "h.json")
    back = load_augmenter(path)
    assert back.basis == aug.basis and np.array_equal(back.coefficients, aug.coefficients)
    assert back.info == aug.info and back.label == aug.label and back.metadata == {"seed": 4}
    doc = json.loads(path.read_text())
    assert doc["format"] == "extjac-augmenter" and doc["version"] == FORMAT_VERSION
    assert doc["robot"] == "panda" and doc["frame"] == "panda_hand" and doc["n"] == 7 and doc["r"] == 3
    assert [p.name for p in tmp_path.iterdir()] == ["h.json"]  # no temporary left behind


def test_save_into_a_missing_directory(tmp_path):
    with pytest.raises(OutputError, match="does not exist"):
        pc.eq28_augmenter().save(tmp_path / "no" / "h.json")


def test_compatibility_with_the_task(polycrank_task, panda_robot):
    aug = pc.eq28_augmenter()
    aug.check_compatible(polycrank_task)
    other_chart = extjac.FrameTaskMap(polycrank_task.robot, "tool", "zyx")
    aug.check_compatible(other_chart)  # h does not depend on the chart
    with pytest.raises(AugmenterError,
                       match=r"made for robot 'polycrank', frame 'tool'.*robot 'panda'.*robot, frame differ"):
        aug.check_compatible(extjac.FrameTaskMap(panda_robot, "panda_hand"))
    with pytest.raises(AugmenterError, match="frame differ"):
        aug.check_compatible(extjac.FrameTaskMap(polycrank_task.robot, "link7"))
    with pytest.raises(AugmenterError, match="redundancy differ"):
        aug.check_compatible(extjac.FrameTaskMap(polycrank_task.robot, "tool", "position"))
    six = random_polynomial_augmenter(6, 2)
    with pytest.raises(AugmenterError, match="joint count"):
        six.check_compatible(polycrank_task)


def test_random_augmenter_is_seeded():
    a, b = random_polynomial_augmenter(7, seed=1), random_polynomial_augmenter(7, seed=1)
    assert np.array_equal(a.coefficients, b.coefficients)
    assert not np.array_equal(a.coefficients, random_polynomial_augmenter(7, seed=2).coefficients)


def test_bad_coefficients():
    basis = MonomialBasis.full(2, 1)
    with pytest.raises(AugmenterError, match="must be finite"):
        PolynomialAugmenter(basis, [1.0, np.nan])
    with pytest.raises(AugmenterError, match="expected shape"):
        PolynomialAugmenter(basis, [1.0, 2.0, 3.0])


@pytest.mark.parametrize("degree", [1, 2, 3])
def test_one_point_differential_equals_the_batched_one(degree):
    aug = random_polynomial_augmenter(7, degree, seed=3, r=2)
    rng = np.random.default_rng(2)
    for x in rng.uniform(-2, 2, size=(30, 7)):
        assert np.allclose(aug.differential_one(x), aug.differential(x), rtol=1e-12, atol=1e-12)


def test_nonoptimal_augmenter_is_the_seeded_quadratic_map_of_the_task(polycrank_task):
    from extjac.augmenters import nonoptimal_augmenter

    aug = nonoptimal_augmenter(polycrank_task, seed=5)
    assert np.array_equal(aug.coefficients, random_polynomial_augmenter(7, 2, seed=5).coefficients)
    assert (aug.info.robot, aug.info.frame, aug.info.chart, aug.n, aug.r) == ("polycrank", "tool", "zxz", 7, 1)
    assert aug.basis.degree == 2 and aug.metadata["seed"] == 5


def _with_region(aug, lower, upper, **extra):
    return PolynomialAugmenter(aug.basis, aug.coefficients, aug.info, aug.label,
                               {"region": {"lower": lower, "upper": upper}, **extra})


def test_a_valid_file_round_trips_exactly(tmp_path, polycrank_task):
    lower, upper = [-1.0, 0.5, -2.0, 0.1, 0.2, -3.0, -0.25], [1.0, 2.5, 2.0, 3.0, 3.0, 3.0, 0.25]
    aug = _with_region(pc.eq28_augmenter(), lower, upper, design="variational", leaf=[4], error=0.125)
    first = aug.save(tmp_path / "h.json")
    back = load_augmenter(first)
    assert back.to_dict() == aug.to_dict() == json.loads(first.read_text())
    second = back.save(tmp_path / "again.json")
    assert second.read_bytes() == first.read_bytes()
    lo, hi = back.fitted_region
    assert lo.tolist() == lower and hi.tolist() == upper
    inverse = make_inverse(str(first), polycrank_task)
    assert inverse.fitted_region[0].tolist() == lower


def test_the_constructor_validates_its_arguments():
    basis = MonomialBasis.full(2, 1)
    with pytest.raises(AugmenterError, match="basis must be a MonomialBasis, got list"):
        PolynomialAugmenter(["x1", "x2"], [1.0, 2.0])
    with pytest.raises(AugmenterError, match="coefficients: expected an \\(r, 2\\) array of real numbers"):
        PolynomialAugmenter(basis, ["1.0", "2.0"])
    with pytest.raises(AugmenterError, match="coefficients: expected an \\(r, 2\\) array of real numbers"):
        PolynomialAugmenter(basis, [1.0 + 1j, 2.0])
    with pytest.raises(AugmenterError, match=r"expected shape \(r, 2\) with 1 ≤ r ≤ 2 .* got \(3, 2\)"):
        PolynomialAugmenter(basis, np.ones((3, 2)))
    with pytest.raises(AugmenterError, match="info must be a DesignInfo or None, got str"):
        PolynomialAugmenter(basis, [1.0, 2.0], "panda")
    with pytest.raises(AugmenterError, match="label must be a string, got int"):
        PolynomialAugmenter(basis, [1.0, 2.0], label=3)
    with pytest.raises(AugmenterError, match="metadata must be a dict"):
        PolynomialAugmenter(basis, [1.0, 2.0], metadata=[("seed", 1)])
    with pytest.raises(AugmenterError, match="metadata must hold finite JSON values only"):
        PolynomialAugmenter(basis, [1.0, 2.0], metadata={"error": float("nan")})
    with pytest.raises(AugmenterError, match="metadata must hold finite JSON values only"):
        PolynomialAugmenter(basis, [1.0, 2.0], metadata={"when": object()})
    aug = PolynomialAugmenter(basis, [1.0, 2.0], metadata={"points": np.int64(5), "w": np.array([0.5, 1.5])})
    assert aug.metadata == {"points": 5, "w": [0.5, 1.5]} and type(aug.metadata["points"]) is int


def test_the_fitted_region_cannot_be_changed_through_its_arrays():
    aug = _with_region(random_polynomial_augmenter(2, 1), [0.0, 0.0], [1.0, 1.0])
    aug.fitted_region[0][0] = 5.0
    assert aug.fitted_region[0].tolist() == [0.0, 0.0]
    assert random_polynomial_augmenter(2, 1).fitted_region is None


def test_random_augmenter_arguments(polycrank_task):
    from extjac.augmenters import nonoptimal_augmenter

    with pytest.raises(InvalidValueError, match="seed must be an integer ≥ 0, got -1"):
        random_polynomial_augmenter(7, seed=-1)
    with pytest.raises(InvalidValueError, match="scale must be positive and finite, got 0"):
        random_polynomial_augmenter(7, scale=0)
    with pytest.raises(InvalidValueError, match=r"r must be an integer in \[1, 7\], got 8"):
        random_polynomial_augmenter(7, r=8)
    with pytest.raises(AugmenterError, match="above the limit of 8192"):
        random_polynomial_augmenter(7, degree=30)
    with pytest.raises(InvalidValueError, match="task_map must be a TaskMap, got str"):
        nonoptimal_augmenter("polycrank", seed=1)
    with pytest.raises(InvalidValueError, match="seed must be an integer ≥ 0, got 1.5"):
        nonoptimal_augmenter(polycrank_task, seed=1.5)


def test_the_builtin_joint_map_is_read_within_bounds():
    from extjac.robot.descriptions import builtin_joint_map

    T = builtin_joint_map("polycrank").matrix
    # the paper's absolute angles: x2 = v1 + v2, x3 = v1 + v2 + v3, x5 = v4 + v5, x6 = v4 + v5 + v6
    expected = np.eye(7)
    expected[1, 0] = expected[2, 0] = expected[2, 1] = 1
    expected[4, 3] = expected[5, 3] = expected[5, 4] = 1
    assert np.array_equal(T, expected)
    for name in ("../polycrank", "panda", None):
        with pytest.raises(InvalidValueError, match="built-in robots are: polycrank"):
            builtin_joint_map(name)


def test_a_map_is_frozen_and_pickles_with_its_compiled_twin_made_again():
    """A changed setting is a new map: assignment raises. Pickled (as for a Dask worker), the
    map is rebuilt from its fields, its compiled twin (where the core runs) made anew."""
    import dataclasses
    import pickle

    aug = pc.eq28_augmenter()
    with pytest.raises(dataclasses.FrozenInstanceError, match="frozen"):
        aug.label = "other"
    with pytest.raises(dataclasses.FrozenInstanceError):
        del aug.metadata
    back = pickle.loads(pickle.dumps(aug))
    x = np.array(pc.PROBLEM_1.x0)
    assert np.array_equal(back.coefficients, aug.coefficients) and back.info == aug.info
    assert back.label == aug.label and back.metadata == aug.metadata
    assert np.array_equal(back.differential_one(x), aug.differential_one(x))
    assert (back.core_augmenter() is None) == (aug.core_augmenter() is None)
