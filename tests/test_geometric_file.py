"""The geometric design's file: save_design → load_design round trips (POLYCRANK's Eq. 26, a
directed design, an r = 3 position-only UR5), refusals for another task, and every bad field.

Expected values are the original design's own h and Dh (the file holds the foliation, and
load_design rebuilds ω from the task), so a field lost or changed in the file shows up in h.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.augmenters.geometric import GeometricAugmenter
from extjac.augmenters.geometric_file import geometric_document, save_design
from extjac.augmenters.geometric_settings import MAX_RK4_STEPS, GeometricSettings
from extjac.augmenters.polynomial import load_augmenter
from extjac.errors import AugmenterError
from extjac.inverses import ExtendedJacobian
from extjac.methods import load_design, make_inverse
from extjac.task_maps import FrameTaskMap

#: h and Dh of a loaded design against the original's: the same arithmetic on the same inputs.
TOL = 1e-14


@pytest.fixture(scope="module")
def polycrank_task() -> FrameTaskMap:
    return FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")


@pytest.fixture(scope="module")
def ur5_task() -> FrameTaskMap:
    return FrameTaskMap(extjac.load_robot("ur5"), "tool0", "position")


@pytest.fixture(scope="module")
def ur5_design(ur5_task: FrameTaskMap) -> GeometricAugmenter:
    return GeometricAugmenter(ur5_task, ur5_task.reference)


def middle_points(count: int = 5, seed: int = 7) -> np.ndarray:
    """Seeded configurations in the middle half of POLYCRANK's D, shape (count, 7)."""
    D = pc.region_d()
    return D.lower + D.widths * (0.25 + 0.5 * np.random.default_rng(seed).random((count, 7)))


def near(x: np.ndarray, count: int = 5, size: float = 0.1, seed: int = 8) -> np.ndarray:
    """Seeded configurations within ±size of x, shape (count, n)."""
    return x + size * (2 * np.random.default_rng(seed).random((count, x.size)) - 1)


def assert_same_map(loaded: Any, original: GeometricAugmenter, X: np.ndarray) -> None:
    """h and Dh of the loaded design equal the original's at X."""
    assert np.max(np.abs(loaded.value(X) - original.value(X))) <= TOL
    assert np.max(np.abs(loaded.differential(X) - original.differential(X))) <= TOL


def write(path: Path, doc: Any) -> Path:
    """Write a hand-made document (JSON text) to path."""
    path.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
    return path


# ------------------------------------------------------------------ round trips
def test_polycrank_round_trip_is_the_same_design(tmp_path, polycrank_task):
    original = pc.geometric_augmenter(zero_leaf=pc.region_d().center)
    path = save_design(original, tmp_path / "g.json")
    loaded = load_design(path, polycrank_task)
    assert isinstance(loaded, GeometricAugmenter)
    assert loaded.leaf == original.leaf == (pc.LEAF_COORDINATE,)
    assert np.array_equal(loaded.zero_leaf, original.zero_leaf)  # exact: JSON keeps doubles
    assert (loaded.settings, loaded.direction) == (original.settings, None)
    assert type(loaded.codistribution).__name__ == "FunctionCodistribution"  # Eq. 26 in closed form
    assert (loaded.info.robot, loaded.info.frame, loaded.info.n, loaded.info.r) == ("polycrank", "tool", 7, 1)
    assert_same_map(loaded, original, middle_points())


def test_non_default_steps_and_dh_survive(tmp_path, polycrank_task):
    original = pc.geometric_augmenter(steps=24, dh="sensitivity")
    loaded = load_design(save_design(original, tmp_path / "g.json"), polycrank_task)
    assert (loaded.settings.steps, loaded.settings.dh) == (24, "sensitivity")
    assert_same_map(loaded, original, middle_points(3))


def test_directed_design_round_trip(tmp_path, polycrank_task):
    """The file holds the projected zero-leaf P c, which the load projects again: P (P c) may
    differ from P c by an ulp (measured 2.2e-16), so c and the differences of h (step 1e-5,
    dividing h's ulps by 2e-5: measured 1.1e-11) are compared to their arithmetic; the
    sensitivity's Dh, h and the direction to TOL."""
    v = np.eye(7)[3] + 0.05 * np.random.default_rng(1).standard_normal(7)
    original = GeometricAugmenter(pc.codistribution(), pc.region_d().center, None, GeometricSettings(24, "sensitivity"),
                                  direction=v / np.linalg.norm(v))
    path = save_design(original, tmp_path / "d.json")
    assert len(json.loads(path.read_text())["direction"]) == 1  # r lists of n numbers
    loaded = load_design(path, polycrank_task)
    assert loaded.direction is not None and loaded.settings.dh == "sensitivity"
    assert np.max(np.abs(loaded.direction - original.direction)) <= TOL
    assert np.max(np.abs(loaded.zero_leaf - original.zero_leaf)) <= 4 * np.finfo(float).eps
    X = middle_points()
    assert_same_map(loaded, original, X)
    fd_loaded, fd_original = loaded.with_dh("fd"), original.with_dh("fd")
    assert np.max(np.abs(fd_loaded.differential(X) - fd_original.differential(X))) <= 1e-9


def test_ur5_position_r3_round_trip(tmp_path, ur5_task, ur5_design):
    assert ur5_design.r == 3 and ur5_design.n == 6
    path = save_design(ur5_design, tmp_path / "u.json", {"note": "r = 3"})
    doc = json.loads(path.read_text())
    assert doc["leaf"] == [j + 1 for j in ur5_design.leaf] and doc["metadata"] == {"note": "r = 3"}
    loaded = load_design(path, ur5_task)
    assert loaded.leaf == ur5_design.leaf and np.array_equal(loaded.zero_leaf, ur5_design.zero_leaf)
    assert_same_map(loaded, ur5_design, near(ur5_task.reference))


def test_make_inverse_takes_the_file(tmp_path, polycrank_task):
    path = save_design(pc.geometric_augmenter(), tmp_path / "g.json")
    inverse = make_inverse(str(path), polycrank_task)
    assert isinstance(inverse, ExtendedJacobian)
    assert isinstance(inverse.augmenter, GeometricAugmenter)
    assert np.array_equal(inverse.augmenter.zero_leaf, pc.geometric_augmenter().zero_leaf)


# ------------------------------------------------------------------ refusals
def test_a_design_for_another_task_is_refused(tmp_path, ur5_task):
    path = save_design(pc.geometric_augmenter(), tmp_path / "g.json")
    with pytest.raises(AugmenterError, match=r"n = 7, r = 1.*n = 6, r = 3") as err:
        load_design(path, ur5_task)
    assert str(path) in str(err.value)


def test_load_augmenter_points_to_load_design(tmp_path):
    path = save_design(pc.geometric_augmenter(), tmp_path / "g.json")
    with pytest.raises(AugmenterError, match="load_design") as err:
        load_augmenter(path)
    assert str(path) in str(err.value)


def _valid() -> dict[str, Any]:
    """A valid POLYCRANK document (made by the code under test, checked to load below)."""
    v = np.eye(7)[3] + 0.05 * np.random.default_rng(1).standard_normal(7)
    design = GeometricAugmenter(pc.codistribution(), pc.region_d().center, direction=v / np.linalg.norm(v))
    return geometric_document(design)


def _changed(**fields: Any) -> dict[str, Any]:
    doc = _valid()
    doc.update(fields)
    return doc


def _without(key: str) -> dict[str, Any]:
    doc = _valid()
    del doc[key]
    return doc


def test_the_valid_document_loads(tmp_path, polycrank_task):
    """The base of the bad documents below is itself good, so each refusal is its one field's."""
    assert isinstance(load_design(write(tmp_path / "ok.json", _valid()), polycrank_task), GeometricAugmenter)


BAD_DOCUMENTS = {
    "leaf out of range": (_changed(leaf=[8]), "leaf"),
    "leaf zero": (_changed(leaf=[0]), "leaf"),
    "leaf repeated": (_changed(leaf=[4, 4], r=2), "leaf"),
    "leaf wrong count": (_changed(leaf=[3, 4]), "leaf"),
    "leaf as strings": (_changed(leaf=["4"]), "leaf"),
    "zero_leaf wrong length": (_changed(zero_leaf=[0.1] * 6), "zero_leaf"),
    "zero_leaf infinite": (None, "zero_leaf"),  # written by hand below: 1e309 parses as inf
    "zero_leaf with a string": (_changed(zero_leaf=["0.1"] + [0.1] * 6), "zero_leaf"),
    "zero_leaf beyond the bound": (_changed(zero_leaf=[2e3] + [0.1] * 6), "zero_leaf"),
    "direction not spanning": (_changed(direction=[[0, 0, 0, 0, 0, 0, 0]]), "direction"),
    "direction wrong shape": (_changed(direction=[0, 0, 0, 1.0, 0, 0, 0]), "direction"),
    "steps 0": (_changed(steps=0), "steps"),
    "steps too many": (_changed(steps=MAX_RK4_STEPS + 1), "steps"),
    "steps as a float": (_changed(steps=16.0), "steps"),
    "dh bogus": (_changed(dh="bogus"), "dh"),
    "metadata a list": (_changed(metadata=[1, 2]), "metadata"),
    "missing n": (_without("n"), "n"),
    "missing zero_leaf": (_without("zero_leaf"), "zero_leaf"),
}


@pytest.mark.parametrize("case", list(BAD_DOCUMENTS), ids=list(BAD_DOCUMENTS))
def test_a_bad_document_names_the_file_and_the_field(tmp_path, polycrank_task, case):
    doc, field = BAD_DOCUMENTS[case]
    path = tmp_path / "bad.json"
    if doc is None:
        text = json.dumps(_valid())
        good = json.dumps(_valid()["zero_leaf"])
        assert good in text
        write(path, text.replace(good, "[1e309" + good[good.index(","):], 1))
        assert json.loads(path.read_text())["zero_leaf"][0] == np.inf  # the premise: inf, not a JSON error
    else:
        write(path, doc)
    with pytest.raises(AugmenterError) as err:
        load_design(path, polycrank_task)
    message = str(err.value)
    assert str(path) in message
    assert field in message, message  # as "field" from the file's checks, bare from the design's own
    assert "\n" not in message


@pytest.mark.parametrize("metadata", [0, False, "", []], ids=["zero", "false", "empty-string", "empty-list"])
def test_falsy_metadata_that_is_not_an_object_is_refused(tmp_path, polycrank_task, metadata):
    path = write(tmp_path / "bad.json", _changed(metadata=metadata))
    with pytest.raises(AugmenterError, match='"metadata"'):
        load_design(path, polycrank_task)


def test_a_direction_that_is_not_unit_is_normalised_on_load(tmp_path, polycrank_task):
    """A hand-written direction of length 2 along x4 is the coordinate-x4 direction."""
    path = write(tmp_path / "two.json", _changed(direction=[[0, 0, 0, 2.0, 0, 0, 0]]))
    design = load_design(path, polycrank_task)
    assert np.array_equal(design.direction[:, 0], np.eye(7)[3])
