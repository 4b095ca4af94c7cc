"""Bad-input cases: augmenter, path and description files (bounded reads, schema checks).

Every augmenter case starts from a valid saved map (the paper's Eq. 28,
``eq28_augmenter().to_dict()``) and changes one thing, so the case fails for that one
reason; each goes through ``make_inverse(path, task)`` and ``extjac solve --method PATH``.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from corpus import Case, task
from extjac import errors
from extjac import polycrank as pc
from extjac.augmenters import MonomialBasis
from extjac.methods import make_inverse

Doc = dict[str, Any]


def _eq28() -> Doc:
    return pc.eq28_augmenter().to_dict()


def _with(**changes: Any) -> Callable[[Doc], Doc]:
    def change(doc: Doc) -> Doc:
        doc.update(changes)
        return doc
    return change


def _with_metadata(**changes: Any) -> Callable[[Doc], Doc]:
    def change(doc: Doc) -> Doc:
        doc["metadata"] = {**doc["metadata"], **changes}
        return doc
    return change


def _with_basis(k: int, name: str) -> Callable[[Doc], Doc]:
    def change(doc: Doc) -> Doc:
        doc["basis"][k] = name
        return doc
    return change


def _with_coefficient(k: int, value: Any) -> Callable[[Doc], Doc]:
    def change(doc: Doc) -> Doc:
        doc["coefficients"][0][k] = value
        return doc
    return change


def _nested(depth: int) -> Callable[[Doc], Doc]:
    def change(doc: Doc) -> Doc:
        value: Any = 0
        for _ in range(depth):
            value = [value]
        doc["metadata"] = {"notes": value}
        return doc
    return change


REGION = {"lower": [-1.0] * 7, "upper": [1.0] * 7}

#: file name -> how the valid document is changed
MUTATIONS: dict[str, Callable[[Doc], Doc]] = {
    "n_huge.json": _with(n=10_000_000),
    "n_negative.json": _with(n=-1),
    "n_fraction.json": _with(n=7.9),
    "n_bool.json": _with(n=True),
    "version_bool.json": _with(version=True),
    "duplicate.json": _with_basis(4, "x2*x1"),  # entry 4 is x1*x2 already
    "duplicate_power.json": _with_basis(4, "x1^2"),
    "metadata_list.json": _with(metadata=[1, 2]),
    "metadata_text.json": _with(metadata="fitted"),
    "r_text.json": _with(r="abc"),
    "r_above_n.json": _with(r=8),
    "exponent_huge.json": _with_basis(1, "x1^99999999999999999999999"),
    "index_huge.json": _with_basis(0, "x99999999999999999999999"),
    "name_number.json": _with_basis(0, 1),
    "basis_text.json": _with(basis="x1"),
    "basis_huge.json": _with(basis=["x1"] * 9000),
    "coefficient_bool.json": _with_coefficient(2, True),
    "coefficient_text.json": _with_coefficient(2, "1.5"),
    "coefficient_overflow.json": _with_coefficient(2, 10**400),
    "coefficient_rows.json": _with(coefficients=[[0.0] * 16] * 8),
    "label_number.json": _with(label=28),
    "robot_null.json": _with(robot=None),
    "region_short.json": _with_metadata(region={"lower": [-1.0] * 6, "upper": [1.0] * 7}),
    "region_text.json": _with_metadata(region="D"),
    "region_inverted.json": _with_metadata(region={**REGION, "lower": [-1.0] * 6 + [2.0]}),
    "region_nonnumber.json": _with_metadata(region={**REGION, "upper": [1.0] * 6 + ["1"]}),
    "metadata_deep.json": _nested(500),
}

#: file name -> the exact bytes written (for what json.dumps cannot produce)
RAW: dict[str, Callable[[], bytes]] = {
    "latin1.json": lambda: json.dumps(_with(label="Eq. 28 réplica")(_eq28()), ensure_ascii=False).encode("latin-1"),
    "deep.json": lambda: b"[" * 100_000 + b"]" * 100_000,
    "nan.json": lambda: json.dumps(_eq28()).replace("0.860096", "NaN").encode(),
    "digits.json": lambda: json.dumps(_eq28()).replace('"n": 7', '"n": ' + "7" * 5000).encode(),
    "array.json": lambda: json.dumps([_eq28()]).encode(),
}


def _write_inputs(tmp: Path) -> None:
    """Every bad file of the cases below, in ``tmp``."""
    for name, change in MUTATIONS.items():
        (tmp / name).write_text(json.dumps(change(_eq28())))
    for name, make in RAW.items():
        (tmp / name).write_bytes(make())
    os.symlink("/dev/zero", tmp / "zero.json")
    os.mkfifo(tmp / "fifo.json")
    (tmp / "folder.json").mkdir()


def _file(name: str, fragment: str, description: str) -> Case:
    """A case: the file ``name`` given as the method, refused with ``fragment``."""
    return Case(
        description, errors.AugmenterError, fragment,
        api=lambda t: make_inverse(str(t / name), task()),
        cli=lambda t: ["solve", "--method", str(t / name)],
        inputs=_write_inputs,
    )


CASES: list[Case] = [
    _file("zero.json", "zero.json: is a character device; expected a regular file",
          "augmenter file that is a symlink to /dev/zero"),
    _file("fifo.json", "fifo.json: is a FIFO (named pipe); expected a regular file", "augmenter file that is a FIFO"),
    _file("folder.json", "folder.json: is a directory; expected a regular file", "augmenter file that is a directory"),
    _file("latin1.json", "latin1.json: is not UTF-8 text", "augmenter file that is not UTF-8"),
    _file("deep.json", "deep.json nests too deeply (more than 64 levels", "augmenter JSON nested 100000 deep"),
    _file("metadata_deep.json", "metadata_deep.json nests too deeply (more than 64 levels",
          "augmenter metadata nested 500 deep"),
    _file("nan.json", "nan.json is not valid JSON: NaN is not a JSON number", "augmenter file with a NaN literal"),
    _file("digits.json", "digits.json is not valid JSON: Exceeds the limit (4300 digits)",
          "augmenter file with a 5000-digit integer"),
    _file("array.json", "array.json: expected a JSON object, got list", "augmenter file that is a JSON array"),
    _file("n_huge.json", 'n_huge.json: field "n" must be an integer in [1, 256], got 10000000',
          "augmenter with n = 10000000"),
    _file("n_negative.json", 'field "n" must be an integer in [1, 256], got -1', "augmenter with n = -1"),
    _file("n_fraction.json", 'n_fraction.json: field "n" must be an integer in [1, 256], got 7.9',
          "augmenter with n = 7.9"),
    _file("n_bool.json", 'field "n" must be an integer in [1, 256], got true', "augmenter with n = true"),
    _file("version_bool.json", 'field "version" must be the integer 1, got true', "augmenter with version = true"),
    _file("duplicate.json", "field \"basis\" has the monomial 'x1*x2' twice (entries 4 and 5: 'x1*x2', 'x2*x1')",
          "augmenter with a monomial written twice in two orders"),
    _file("duplicate_power.json", "field \"basis\" has the monomial 'x1^2' twice (entries 2 and 5",
          "augmenter with a repeated monomial"),
    _file("metadata_list.json", 'field "metadata" must be an object, got [1, 2]', "augmenter metadata that is a list"),
    _file("metadata_text.json", 'field "metadata" must be an object, got "fitted"',
          "augmenter metadata that is a string"),
    _file("r_text.json", 'field "r" must be an integer in [1, 7], got "abc"', "augmenter with r = 'abc'"),
    _file("r_above_n.json", 'field "r" must be an integer in [1, 7], got 8', "augmenter with r > n"),
    _file("exponent_huge.json", "exponents must be 1..64 and the total degree at most 64",
          "augmenter monomial with a 23-digit exponent"),
    _file("index_huge.json", "coordinate x99999999999999999999999 is not in x1..x7",
          "augmenter monomial with a 23-digit coordinate index"),
    _file("name_number.json", 'field "basis": monomial names must be strings, got 1',
          "augmenter monomial name that is a number"),
    _file("basis_text.json", 'field "basis" must be a list of 1 to 8192 monomial names, got "x1"',
          "augmenter basis that is one string"),
    _file("basis_huge.json", 'field "basis" must be a list of 1 to 8192 monomial names, got ["x1"',
          "augmenter basis of 9000 monomials"),
    _file("coefficient_bool.json", 'field "coefficients" must hold finite numbers, got true in row 1, entry 3',
          "augmenter coefficient that is a boolean"),
    _file("coefficient_text.json", 'field "coefficients" must hold finite numbers, got "1.5" in row 1, entry 3',
          "augmenter coefficient that is a string"),
    _file("coefficient_overflow.json", 'field "coefficients" must hold finite numbers, got 1000',
          "augmenter coefficient too large for a float"),
    _file("coefficient_rows.json", 'field "coefficients": expected shape (r, 16) with 1 ≤ r ≤ 7',
          "augmenter with more coefficient rows than coordinates"),
    _file("label_number.json", 'field "label" must be a string of at most 1024 characters, got 28',
          "augmenter label that is a number"),
    _file("robot_null.json", 'field "robot" must be a string of at most 1024 characters, got null',
          "augmenter robot that is null"),
    _file("region_short.json", 'field "metadata.region".lower must be a list of 7 finite numbers, got [-1.0',
          "augmenter region with 6 lower bounds"),
    _file("region_text.json", 'field "metadata.region" must be an object {"lower": [...], "upper": [...]}, got "D"',
          "augmenter region that is a string"),
    _file("region_inverted.json", 'field "metadata.region": lower must be below upper in every coordinate, '
          "got x7 in [2, 1]", "augmenter region inverted in x7"),
    _file("region_nonnumber.json", 'field "metadata.region".upper must be a list of 7 finite numbers',
          "augmenter region bound that is a string"),
    Case("full basis of degree 30", errors.AugmenterError,
         "a full basis of degree 1..30 in 7 coordinates has 10295471 monomials, above the limit of 8192 "
         "(MAX_BASIS_SIZE); lower the degree or use fewer coordinates",
         api=lambda t: MonomialBasis.full(7, 30),
         cli=lambda t: ["fit", "--degree", "30", "--out", str(t / "h.json")]),
]
