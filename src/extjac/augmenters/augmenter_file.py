"""The augmenter file format: what a saved augmenter's JSON document holds, and reading one.

A document holds the format name and version, the augmenter type, the basis by name, the
coefficients, and what the map was designed for (robot, frame, chart, n, r).
:func:`read_document` reads a file within :data:`MAX_AUGMENTER_BYTES` and checks its
header; :func:`polynomial_fields` checks the whole document (types, ranges, consistency,
the fitted region) and turns it into the plain values a
:class:`~extjac.augmenters.polynomial.PolynomialAugmenter` is made of, so a bad file fails
at once with one line naming the file and the field. The map's own metadata checks
(:func:`checked_metadata`) live here too: the constructor refuses what a file could not hold.

This module knows nothing of the map classes (they import it):
:func:`~extjac.augmenters.polynomial.load_augmenter`, beside the class it builds, reads
a document with :func:`read_document` and builds the map its ``type`` names.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._io import MAX_INPUT_BYTES, read_input_text, to_jsonable
from .._validation import describe
from ..errors import AugmenterError, InputFileError
from .base import DesignInfo
from .monomials import MAX_BASIS_SIZE, MAX_COORDINATES, MonomialBasis

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_AUGMENTER_BYTES",
    "MAX_JSON_DEPTH",
    "MAX_TEXT_LENGTH",
    "PolynomialFields",
    "polynomial_fields",
    "read_document",
]

#: The "format" field of augmenter JSON files, and the version this code writes.
FORMAT_NAME = "extjac-augmenter"
FORMAT_VERSION = 1

#: The largest augmenter file read (bytes); the biggest map the limits allow
#: (r = n = 256 functions of 8192 monomials) takes about 40 MB.
MAX_AUGMENTER_BYTES = MAX_INPUT_BYTES
#: The deepest nesting of arrays and objects in an augmenter file (the format itself
#: needs 3 levels; the rest is room for free-form metadata).
MAX_JSON_DEPTH = 64
#: The longest text field (label, robot, frame, chart) read from a file.
MAX_TEXT_LENGTH = 1024


class PolynomialFields(NamedTuple):
    """The checked fields of a polynomial augmenter document, as the constructor takes them."""

    basis: MonomialBasis
    coefficients: np.ndarray
    info: DesignInfo
    label: str
    metadata: dict[str, Any] | None


def read_document(path: str | os.PathLike) -> tuple[Mapping[str, Any], str]:
    """Read an augmenter file: its JSON document, with the header checked, and the
    ``source`` that names the file in messages (``"augmenter file PATH"``).

    The file must be a regular file of at most :data:`MAX_AUGMENTER_BYTES` bytes of
    UTF-8 JSON nesting at most :data:`MAX_JSON_DEPTH` levels, of this format and version.

    Raises:
        AugmenterError: ``path`` is not a path, the file is missing, unreadable, not
            a regular file (a FIFO, a device), too large, not UTF-8, not JSON (e.g.
            truncated), nested too deeply, or of another format or version.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise AugmenterError(f"augmenter file: expected a path (str or os.PathLike), got {type(path).__name__}")
    path = Path(path)
    source = f"augmenter file {path}"
    try:
        text = read_input_text(path, MAX_AUGMENTER_BYTES)
    except InputFileError as exc:
        raise AugmenterError(f"augmenter file {exc.path}: {exc.reason}") from None
    try:
        doc = json.loads(text, parse_constant=_refuse_constant)
    except json.JSONDecodeError as exc:
        raise AugmenterError(f"{source} is not valid JSON (truncated?): {exc}") from None
    except ValueError as exc:  # NaN, Infinity, an integer of thousands of digits
        raise AugmenterError(f"{source} is not valid JSON: {exc}") from None
    except RecursionError:
        raise AugmenterError(f"{source} nests too deeply (more than {MAX_JSON_DEPTH} levels of "
                             "arrays and objects)") from None
    if _depth(doc) > MAX_JSON_DEPTH:
        raise AugmenterError(f"{source} nests too deeply (more than {MAX_JSON_DEPTH} levels of "
                             "arrays and objects)")
    check_header(doc, source)
    return doc, source


def polynomial_fields(doc: Mapping[str, Any], source: str) -> PolynomialFields:
    """Check a whole polynomial augmenter document (the fields are listed in
    :meth:`~extjac.augmenters.polynomial.PolynomialAugmenter.from_dict`) and return its values.

    Raises:
        AugmenterError: One line naming ``source``, the field and what is valid.
    """
    check_header(doc, source)
    if doc.get("type", "polynomial") != "polynomial":
        raise AugmenterError(f"{source}: unknown augmenter type {describe(doc.get('type'))}; "
                             "known types: polynomial, geometric")
    n = field_int(doc, "n", 1, MAX_COORDINATES, source)
    r = None if "r" not in doc else field_int(doc, "r", 1, n, source)
    basis = _field_basis(doc, n, source)
    F = _field_coefficients(doc, len(basis), n, source)
    if r is not None and r != F.shape[0]:
        raise AugmenterError(f"{source}: r = {r} but the coefficients have {F.shape[0]} rows")
    info = DesignInfo(field_text(doc, "robot", source), field_text(doc, "frame", source),
                      field_text(doc, "chart", source))
    label = field_text(doc, "label", source) if "label" in doc else "polynomial"
    metadata = doc.get("metadata")
    if metadata is not None and not isinstance(metadata, dict):
        raise AugmenterError(f'{source}: field "metadata" must be an object, got {json_text(metadata)}')
    _region_bounds((metadata or {}).get("region"), n, "metadata.region", source)
    return PolynomialFields(basis, F, info, label, metadata)


def json_text(value: Any, limit: int = 60) -> str:
    """A JSON value as it is written in the file, cut to ``limit`` characters."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError, RecursionError):
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _finite(value: Any) -> bool:
    """Whether a JSON number is finite (a huge integer overflows: not finite)."""
    try:
        return _is_number(value) and math.isfinite(float(value))
    except OverflowError:
        return False


def _missing(key: str, source: str) -> AugmenterError:
    return AugmenterError(f"{source}: missing field {key!r}")


def field_int(doc: Mapping[str, Any], key: str, minimum: int, maximum: int, source: str) -> int:
    """An integer field in [minimum, maximum] (not a bool, not a float)."""
    if key not in doc:
        raise _missing(key, source)
    value = doc[key]
    if not _is_int(value) or not minimum <= value <= maximum:
        raise AugmenterError(
            f'{source}: field "{key}" must be an integer in [{minimum}, {maximum}], got {json_text(value)}'
        )
    return int(value)


def field_text(doc: Mapping[str, Any], key: str, source: str) -> str:
    """An optional string field ("" when absent) of at most MAX_TEXT_LENGTH characters."""
    value = doc.get(key, "")
    if not isinstance(value, str) or len(value) > MAX_TEXT_LENGTH:
        raise AugmenterError(
            f'{source}: field "{key}" must be a string of at most {MAX_TEXT_LENGTH} characters, '
            f"got {json_text(value)}"
        )
    return value


def _field_basis(doc: Mapping[str, Any], n: int, source: str) -> MonomialBasis:
    """The basis field: a list of distinct monomial names in x1..xn."""
    if "basis" not in doc:
        raise _missing("basis", source)
    names = doc["basis"]
    if not isinstance(names, list) or not 1 <= len(names) <= MAX_BASIS_SIZE:
        raise AugmenterError(
            f'{source}: field "basis" must be a list of 1 to {MAX_BASIS_SIZE} monomial names, '
            f"got {json_text(names)}"
        )
    try:
        basis = MonomialBasis.from_names(names, n)
    except AugmenterError as exc:
        raise AugmenterError(f'{source}: field "basis": {exc}') from None
    first: dict[tuple[int, ...], int] = {}
    for k, row in enumerate(basis.exponents.tolist()):
        j = first.setdefault(tuple(row), k)
        if j != k:
            raise AugmenterError(
                f'{source}: field "basis" has the monomial {basis.names[k]!r} twice '
                f"(entries {j + 1} and {k + 1}: {names[j]!r}, {names[k]!r}); each monomial must appear once"
            )
    return basis


def _field_coefficients(doc: Mapping[str, Any], K: int, n: int, source: str) -> np.ndarray:
    """The coefficients field: r ≤ n rows of K finite numbers (one flat row for r = 1)."""
    if "coefficients" not in doc:
        raise _missing("coefficients", source)
    value = doc["coefficients"]
    shape = f'expected shape (r, {K}) with 1 ≤ r ≤ {n}: r lists of {K} finite numbers, one per monomial of "basis"'
    rows = [value] if isinstance(value, list) and value and not isinstance(value[0], list) else value
    if not isinstance(rows, list) or not 1 <= len(rows) <= n:
        raise AugmenterError(f'{source}: field "coefficients": {shape}, got {json_text(value)}')
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != K:
            got = f"{len(row)} values" if isinstance(row, list) else json_text(row)
            raise AugmenterError(f'{source}: field "coefficients": {shape}, got {got} in row {i + 1}')
        bad = next((k for k, v in enumerate(row) if not _finite(v)), None)
        if bad is not None:
            raise AugmenterError(
                f'{source}: field "coefficients" must hold finite numbers, got {json_text(row[bad])} '
                f"in row {i + 1}, entry {bad + 1}"
            )
    return np.array(rows, dtype=float)


def checked_metadata(
    metadata: Mapping[str, Any] | None, n: int
) -> tuple[dict[str, Any], tuple[np.ndarray, np.ndarray] | None]:
    """A copy of ``metadata`` as plain JSON values, refusing what a file could not hold,
    and the bounds of its ``region`` (None without one)."""
    if metadata is None:
        return {}, None
    if not isinstance(metadata, Mapping):
        raise AugmenterError(f"metadata must be a dict (a JSON object) or None, got {type(metadata).__name__}")
    region = _region_bounds(metadata.get("region"), n, "metadata.region", "")
    plain = to_jsonable(dict(metadata))
    try:
        json.dumps(plain, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise AugmenterError(f"metadata must hold finite JSON values only ({exc})") from None
    except RecursionError:
        raise AugmenterError("metadata nests too deeply to be saved as JSON") from None
    if _depth(plain) > MAX_JSON_DEPTH - 1:
        raise AugmenterError(f"metadata nests deeper than {MAX_JSON_DEPTH - 1} levels of lists and dicts")
    return dict(plain), region


def _region_bounds(region: Any, n: int, field: str, source: str) -> tuple[np.ndarray, np.ndarray] | None:
    """The (lower, upper) bounds of a recorded region, or None when there is none.

    Raises:
        AugmenterError: Not ``{"lower": [n finite numbers], "upper": [n finite numbers]}``
            with lower < upper in every coordinate.
    """
    if region is None:
        return None
    where = f'{source}: field "{field}"' if source else field
    if not isinstance(region, Mapping):
        raise AugmenterError(f'{where} must be an object {{"lower": [...], "upper": [...]}}, got {json_text(region)}')
    bounds = []
    for side in ("lower", "upper"):
        value = region.get(side)
        if not isinstance(value, (list, tuple)) or len(value) != n or not all(_finite(v) for v in value):
            raise AugmenterError(f"{where}.{side} must be a list of {n} finite numbers, got {json_text(value)}")
        bounds.append(np.array(value, dtype=float))
    lower, upper = bounds
    if not np.all(lower < upper):
        j = int(np.argmax(~(lower < upper)))
        raise AugmenterError(f"{where}: lower must be below upper in every coordinate, "
                             f"got x{j + 1} in [{lower[j]:g}, {upper[j]:g}]")
    lower.setflags(write=False)
    upper.setflags(write=False)
    return lower, upper


def _depth(doc: Any) -> int:
    """How deeply lists and dicts nest in a JSON value (0 for a number), without recursion."""
    deepest, stack = 0, [(doc, 1)]
    while stack:
        value, level = stack.pop()
        if isinstance(value, dict):
            children = list(value.values())
        elif isinstance(value, list):
            children = value
        else:
            continue
        deepest = max(deepest, level)
        if level > MAX_JSON_DEPTH:
            break  # deep enough to refuse; no need to walk the rest
        stack.extend((child, level + 1) for child in children)
    return deepest


def check_header(doc: Any, source: str) -> None:
    """Refuse a document that is not a JSON object of this format and version."""
    if not isinstance(doc, Mapping):
        raise AugmenterError(f"{source}: expected a JSON object, got {type(doc).__name__}")
    if doc.get("format") != FORMAT_NAME or not isinstance(doc.get("format"), str):
        raise AugmenterError(
            f"{source}: not an extjac augmenter (format {describe(doc.get('format'))}, expected {FORMAT_NAME!r})"
        )
    version = doc.get("version")
    if not _is_int(version):
        raise AugmenterError(f'{source}: field "version" must be the integer {FORMAT_VERSION}, '
                             f"got {json_text(version)}")
    if version != FORMAT_VERSION:
        raise AugmenterError(
            f"{source}: format version {version!r} is not supported "
            f"(this extjac reads version {FORMAT_VERSION})"
        )


def _refuse_constant(name: str) -> Any:
    """``parse_constant`` for :func:`json.loads`: NaN and Infinity are not JSON."""
    raise ValueError(f"{name} is not a JSON number")
