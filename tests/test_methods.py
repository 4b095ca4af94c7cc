"""Method names → right inverses."""

from __future__ import annotations

import pytest

import extjac
from extjac import polycrank as pc
from extjac.errors import AugmenterError, InvalidValueError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.methods import MethodOptions, make_inverse
from extjac.paper.polycrank import NONOPTIMAL_SEED


def test_named_methods(polycrank_task):
    assert isinstance(make_inverse("pinv", polycrank_task), PseudoInverse)
    eq28 = make_inverse("eq28", polycrank_task)
    assert isinstance(eq28, ExtendedJacobian) and eq28.name == "eq28"
    non = make_inverse("nonoptimal", polycrank_task)
    assert non.name == "nonoptimal" and non.augmenter.metadata["seed"] == NONOPTIMAL_SEED
    assert make_inverse("nonoptimal", polycrank_task, MethodOptions(seed=3)).augmenter.metadata["seed"] == 3


def test_augmenter_file(polycrank_task, tmp_path):
    path = pc.eq28_augmenter().save(tmp_path / "h.json")
    inv = make_inverse(str(path), polycrank_task, MethodOptions(cond_max=1e6))
    assert inv.augmenter.coefficients_by_name() == pc.EQ28_COEFFICIENTS and inv.cond_max == 1e6


def test_nonoptimal_serves_any_robot(panda_robot):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    inv = make_inverse("nonoptimal", task)
    assert inv.augmenter.r == 4


def test_unknown_method(polycrank_task):
    with pytest.raises(InvalidValueError, match="unknown method 'pinvv': expected one of pinv, eq28, nonoptimal"):
        make_inverse("pinvv", polycrank_task)


def test_eq28_is_for_polycrank_only(panda_robot):
    with pytest.raises(AugmenterError, match="made for robot 'polycrank'"):
        make_inverse("eq28", extjac.FrameTaskMap(panda_robot, "panda_hand"))


def test_missing_augmenter_file(polycrank_task, tmp_path):
    with pytest.raises(AugmenterError, match="not found"):
        make_inverse(str(tmp_path / "missing.json"), polycrank_task)
