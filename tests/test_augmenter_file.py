"""The augmenter file format: reading files within bounds, the schema checks of a document."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from extjac import polycrank as pc
from extjac.augmenters import MonomialBasis, PolynomialAugmenter, load_augmenter
from extjac.errors import AugmenterError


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


def test_load_augmenter_refuses_what_is_not_a_path():
    for value, kind in ((None, "NoneType"), (3, "int"), (["h.json"], "list")):
        with pytest.raises(AugmenterError, match=f"expected a path \\(str or os.PathLike\\), got {kind}"):
            load_augmenter(value)


def test_from_dict_checks_the_document_it_is_given():
    doc = pc.eq28_augmenter().to_dict()
    assert PolynomialAugmenter.from_dict(doc).to_dict() == doc
    with pytest.raises(AugmenterError, match=r'augmenter: field "n" must be an integer in \[1, 256\], got 7.0'):
        PolynomialAugmenter.from_dict({**doc, "n": 7.0})
    with pytest.raises(AugmenterError, match="augmenter: expected a JSON object, got list"):
        PolynomialAugmenter.from_dict([doc])
    with pytest.raises(AugmenterError, match="missing field 'n'"):
        PolynomialAugmenter.from_dict({k: v for k, v in doc.items() if k != "n"})
    flat = {**doc, "coefficients": doc["coefficients"][0]}  # one flat row: r = 1
    assert np.array_equal(PolynomialAugmenter.from_dict(flat).coefficients, pc.eq28_augmenter().coefficients)


@pytest.mark.parametrize("region, fragment", [
    ({"lower": [0.0], "upper": [1.0, 1.0]}, "metadata.region.lower must be a list of 2 finite numbers, got [0.0]"),
    ({"lower": [0.0, 0.0], "upper": [1.0, np.inf]}, "metadata.region.upper must be a list of 2 finite numbers"),
    ({"lower": [0.0, True], "upper": [1.0, 2.0]}, "metadata.region.lower must be a list of 2 finite numbers"),
    ({"lower": [0.0, 1.0]}, "metadata.region.upper must be a list of 2 finite numbers, got null"),
    ({"lower": [0.0, 1.0], "upper": [1.0, 1.0]}, "lower must be below upper in every coordinate, got x2 in [1, 1]"),
    ("D", 'metadata.region must be an object {"lower": [...], "upper": [...]}, got "D"'),
])
def test_a_malformed_region_is_refused_when_the_map_is_made(region, fragment):
    with pytest.raises(AugmenterError, match=re.escape(fragment)):
        PolynomialAugmenter(MonomialBasis.full(2, 1), [1.0, 2.0], metadata={"region": region})
