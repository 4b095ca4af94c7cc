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
from extjac.errors import AugmenterError, OutputError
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


def _saved(tmp_path, **changes):
    doc = pc.eq28_augmenter().to_dict()
    doc.update(changes)
    path = tmp_path / "h.json"
    path.write_text(json.dumps(doc))
    return path


def test_bad_augmenter_files(tmp_path):
    with pytest.raises(AugmenterError, match="not found"):
        load_augmenter(tmp_path / "none.json")
    good = pc.eq28_augmenter().save(tmp_path / "good.json").read_text()
    (tmp_path / "cut.json").write_text(good[: len(good) // 2])
    with pytest.raises(AugmenterError, match="not valid JSON"):
        load_augmenter(tmp_path / "cut.json")
    with pytest.raises(AugmenterError, match="format version 99 is not supported"):
        load_augmenter(_saved(tmp_path, version=99))
    with pytest.raises(AugmenterError, match="not an extjac augmenter"):
        load_augmenter(_saved(tmp_path, format="something"))
    with pytest.raises(AugmenterError, match="unknown augmenter type 'neural'"):
        load_augmenter(_saved(tmp_path, type="neural"))
    with pytest.raises(AugmenterError, match=r"expected shape \(r, 16\)"):
        load_augmenter(_saved(tmp_path, coefficients=[[1.0, 2.0]]))
    with pytest.raises(AugmenterError, match=r"coordinate x7 is not in x1..x6"):
        load_augmenter(_saved(tmp_path, n=6, basis=["x7"] * 16))
    with pytest.raises(AugmenterError, match="r = 2 but"):
        load_augmenter(_saved(tmp_path, r=2))
    doc = pc.eq28_augmenter().to_dict()
    del doc["basis"]
    (tmp_path / "nobasis.json").write_text(json.dumps(doc))
    with pytest.raises(AugmenterError, match="missing field 'basis'"):
        load_augmenter(tmp_path / "nobasis.json")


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
