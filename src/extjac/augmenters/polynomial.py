r"""Polynomial augmenting maps over a named monomial basis.

.. math::  h_i(x) = \sum_k f_{ik}\, \varphi_k(x),\qquad
           \varphi_k(x) = \prod_j x_j^{e_{kj}},\qquad
           \frac{\partial \varphi_k}{\partial x_j} = e_{kj}\, x_j^{e_{kj}-1}\prod_{l\ne j} x_l^{e_{kl}}.

Monomials are named ``x1``, ``x1^2``, ``x1*x2``, ``x1^2*x3`` (1-based display names,
factors in increasing order), ``1`` for the constant; the Python API indexes
coordinates from 0 (``x1`` is coordinate 0). The paper's Eq. 28 is one
instance (:func:`extjac.paper.polycrank.eq28_augmenter`); :func:`random_polynomial_augmenter`
is its "non-optimal" algorithm with random coefficients; the variational design
fits the coefficients.

Augmenters are saved as JSON: the format name and version, the basis by name, the
coefficients, and what the map was designed for (robot, frame, chart, n, r).
:func:`load_augmenter` reads a file within :data:`MAX_AUGMENTER_BYTES` and checks the
whole document (types, ranges, consistency, the fitted region) before building
anything, so a bad file fails at once with one line naming the file and the field.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._io import MAX_INPUT_BYTES, read_input_text, to_jsonable, write_json_atomic
from .._validation import as_points, integer, positive
from ..errors import AugmenterError, InputFileError, InvalidValueError
from ..task_maps import TaskMap
from .base import Augmenter, DesignInfo
from .monomials import MAX_BASIS_SIZE, MAX_COORDINATES, MonomialBasis

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MonomialBasis",
    "PolynomialAugmenter",
    "load_augmenter",
    "nonoptimal_augmenter",
    "random_polynomial_augmenter",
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

def _affine_differential(E: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """For a map of degree ≤ 2, (b, S) with Dh(x) = b + (S x).reshape(r, n), else None.

    A linear monomial x_j contributes its coefficient to b[:, j]; x_i x_j (i ≠ j)
    contributes c x_j to ∂_i and c x_i to ∂_j; x_i² contributes 2 c x_i to ∂_i.
    """
    degrees = E.sum(axis=1)
    if degrees.max() > 2:
        return None
    r, n = F.shape[0], E.shape[1]
    b = np.zeros((r, n))
    S = np.zeros((r, n, n))
    for k, e in enumerate(E):
        if degrees[k] == 1:
            b[:, int(np.argmax(e))] += F[:, k]
        elif degrees[k] == 2:
            idx = [int(i) for i in np.flatnonzero(e)]
            if len(idx) == 1:  # x_i²
                S[:, idx[0], idx[0]] += 2 * F[:, k]
            else:  # x_i x_j
                i, j = idx
                S[:, i, j] += F[:, k]
                S[:, j, i] += F[:, k]
    return b, S.reshape(r * n, n)


class PolynomialAugmenter(Augmenter):
    """h(x) = F φ(x) with F of shape (r, K) over a :class:`MonomialBasis`.

    Args:
        basis: The monomials.
        coefficients: Shape (r, K), or (K,) for r = 1, with 1 ≤ r ≤ n.
        info: What the map was designed for (robot, frame, chart); n and r are
            taken from the basis and the coefficients.
        label: A short name for reports (e.g. ``"eq28"``).
        metadata: Free-form JSON-serialisable notes saved with the map (e.g. how a
            fit was made). ``metadata["region"]``, if given, is the box the map was
            fitted on: ``{"lower": [n numbers], "upper": [n numbers]}``, lower < upper.

    Raises:
        AugmenterError: A basis that is not a :class:`MonomialBasis`, coefficients of
            the wrong shape or not finite, metadata that is not a JSON object of finite
            values, or a malformed region.
    """

    def __init__(
        self,
        basis: MonomialBasis,
        coefficients: ArrayLike,
        info: DesignInfo | None = None,
        label: str = "polynomial",
        metadata: dict[str, Any] | None = None,
    ):
        if not isinstance(basis, MonomialBasis):
            raise AugmenterError(f"basis must be a MonomialBasis, got {type(basis).__name__}")
        if info is not None and not isinstance(info, DesignInfo):
            raise AugmenterError(f"info must be a DesignInfo or None, got {type(info).__name__}")
        if not isinstance(label, str):
            raise AugmenterError(f"label must be a string, got {type(label).__name__}")
        F = _coefficient_matrix(coefficients, basis)
        self.basis = basis
        self.coefficients = F
        base = info or DesignInfo()
        self.info = DesignInfo(base.robot, base.frame, base.chart, basis.n, F.shape[0])
        self.label = label
        self.metadata, self._fitted_region = _checked_metadata(metadata, basis.n)

    @property
    def name(self) -> str:
        return self.label

    def __repr__(self) -> str:
        return (
            f"PolynomialAugmenter(label={self.label!r}, n={self.n}, r={self.r}, K={len(self.basis)}, "
            f"robot={self.info.robot!r}, frame={self.info.frame!r})"
        )

    def value(self, x: ArrayLike) -> np.ndarray:
        pts, single = as_points(x, self.n, "x")
        h = self.basis._value(pts) @ self.coefficients.T  # pts checked above
        return h[0] if single else h

    def differential(self, x: ArrayLike) -> np.ndarray:
        pts, single = as_points(x, self.n, "x")
        D = np.einsum("rk,nkj->nrj", self.coefficients, self.basis._gradient(pts))  # pts checked above
        return D[0] if single else D

    def differential_one(self, x: np.ndarray) -> np.ndarray:
        # Degree ≤ 2 (Eq. 28 and the default fits): Dh(x) = b + S x, one product,
        # much cheaper than the batched monomial gradient for a single point.
        affine = self._affine
        if affine is None:
            return self.differential(x)
        b, S = affine
        return b + (S @ x).reshape(b.shape)

    @cached_property
    def _affine(self) -> tuple[np.ndarray, np.ndarray] | None:
        # built on first use, not in __init__: S has r·n² entries, and a map loaded only
        # to be refused for another task (check_compatible) should not pay for it
        return _affine_differential(self.basis.exponents, self.coefficients)

    @property
    def fitted_region(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The box a fit recorded in the metadata (``region``), or None (checked when
        the map was made, so reading it never fails)."""
        if self._fitted_region is None:
            return None
        lower, upper = self._fitted_region
        return lower.copy(), upper.copy()

    def coefficients_by_name(self) -> dict[str, float | list[float]]:
        """The coefficients keyed by monomial name (a list of r values when r > 1)."""
        F = self.coefficients
        return {
            name: (float(F[0, k]) if self.r == 1 else [float(v) for v in F[:, k]])
            for k, name in enumerate(self.basis.names)
        }

    # ------------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """The JSON document of this map (see :func:`load_augmenter`)."""
        return {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "type": "polynomial",
            "label": self.label,
            "robot": self.info.robot,
            "frame": self.info.frame,
            "chart": self.info.chart,
            "n": self.n,
            "r": self.r,
            "basis": self.basis.names,
            "coefficients": self.coefficients.tolist(),
            "metadata": self.metadata,
        }

    def save(self, path: str | os.PathLike) -> Path:
        """Write the JSON document to ``path`` atomically (no half-written file)."""
        return write_json_atomic(path, self.to_dict())

    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], source: str = "augmenter") -> PolynomialAugmenter:
        """Rebuild a map from its JSON document, validating the whole document first.

        The fields: ``format`` and ``version`` (see :data:`FORMAT_NAME`,
        :data:`FORMAT_VERSION`), ``type`` ``"polynomial"``, ``n`` (an integer in
        1..:data:`MAX_COORDINATES`), ``basis`` (1..:data:`MAX_BASIS_SIZE` distinct
        monomial names), ``coefficients`` (r lists of one finite number per
        monomial, 1 ≤ r ≤ n; one flat list for r = 1), optionally ``r`` (must match
        the coefficients), ``label``, ``robot``, ``frame``, ``chart`` (strings of at
        most :data:`MAX_TEXT_LENGTH` characters) and ``metadata`` (an object; its
        ``region`` as in :class:`PolynomialAugmenter`).

        Raises:
            AugmenterError: One line naming ``source``, the field and what is valid.
        """
        _check_header(doc, source)
        if doc.get("type", "polynomial") != "polynomial":
            raise AugmenterError(f"{source}: unknown augmenter type {_short(doc.get('type'))}; known types: polynomial")
        n = _field_int(doc, "n", 1, MAX_COORDINATES, source)
        r = None if "r" not in doc else _field_int(doc, "r", 1, n, source)
        basis = _field_basis(doc, n, source)
        F = _field_coefficients(doc, len(basis), n, source)
        if r is not None and r != F.shape[0]:
            raise AugmenterError(f"{source}: r = {r} but the coefficients have {F.shape[0]} rows")
        info = DesignInfo(_field_text(doc, "robot", source), _field_text(doc, "frame", source),
                          _field_text(doc, "chart", source))
        label = _field_text(doc, "label", source) if "label" in doc else "polynomial"
        metadata = doc.get("metadata")
        if metadata is not None and not isinstance(metadata, dict):
            raise AugmenterError(f'{source}: field "metadata" must be an object, got {_json_text(metadata)}')
        _region_bounds((metadata or {}).get("region"), n, "metadata.region", source)
        try:
            return cls(basis, F, info, label=label, metadata=metadata)
        except AugmenterError as exc:  # a check the fields above do not cover
            raise AugmenterError(f"{source}: {exc}") from None


def _json_text(value: Any, limit: int = 60) -> str:
    """A JSON value as it is written in the file, cut to ``limit`` characters."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError, RecursionError):
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters for one-line messages."""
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


def _field_int(doc: Mapping[str, Any], key: str, minimum: int, maximum: int, source: str) -> int:
    """An integer field in [minimum, maximum] (not a bool, not a float)."""
    if key not in doc:
        raise _missing(key, source)
    value = doc[key]
    if not _is_int(value) or not minimum <= value <= maximum:
        raise AugmenterError(
            f'{source}: field "{key}" must be an integer in [{minimum}, {maximum}], got {_json_text(value)}'
        )
    return int(value)


def _field_text(doc: Mapping[str, Any], key: str, source: str) -> str:
    """An optional string field ("" when absent) of at most MAX_TEXT_LENGTH characters."""
    value = doc.get(key, "")
    if not isinstance(value, str) or len(value) > MAX_TEXT_LENGTH:
        raise AugmenterError(
            f'{source}: field "{key}" must be a string of at most {MAX_TEXT_LENGTH} characters, '
            f"got {_json_text(value)}"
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
            f"got {_json_text(names)}"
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
        raise AugmenterError(f'{source}: field "coefficients": {shape}, got {_json_text(value)}')
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != K:
            got = f"{len(row)} values" if isinstance(row, list) else _json_text(row)
            raise AugmenterError(f'{source}: field "coefficients": {shape}, got {got} in row {i + 1}')
        bad = next((k for k, v in enumerate(row) if not _finite(v)), None)
        if bad is not None:
            raise AugmenterError(
                f'{source}: field "coefficients" must hold finite numbers, got {_json_text(row[bad])} '
                f"in row {i + 1}, entry {bad + 1}"
            )
    return np.array(rows, dtype=float)


def _coefficient_matrix(coefficients: ArrayLike, basis: MonomialBasis) -> np.ndarray:
    """The coefficients as a read-only float array (r, K), 1 ≤ r ≤ n, finite."""
    K = len(basis)
    try:
        raw = np.asarray(coefficients)
        if raw.dtype.kind not in "iufO":  # strings, booleans, complex numbers, dates
            raise TypeError(f"got dtype {raw.dtype}")
        F = np.array(raw, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise AugmenterError(f"coefficients: expected an (r, {K}) array of real numbers ({exc})") from None
    if F.ndim == 1:
        F = F[None, :]
    if F.ndim != 2 or F.shape[1] != K or not 1 <= F.shape[0] <= basis.n:
        raise AugmenterError(
            f"coefficients: expected shape (r, {K}) with 1 ≤ r ≤ {basis.n} for a basis of {K} monomials "
            f"in {basis.n} coordinates, got {np.shape(coefficients)}"
        )
    if not np.all(np.isfinite(F)):
        raise AugmenterError("coefficients must be finite")
    F.setflags(write=False)
    return F


def _checked_metadata(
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
        raise AugmenterError(f'{where} must be an object {{"lower": [...], "upper": [...]}}, got {_json_text(region)}')
    bounds = []
    for side in ("lower", "upper"):
        value = region.get(side)
        if not isinstance(value, (list, tuple)) or len(value) != n or not all(_finite(v) for v in value):
            raise AugmenterError(f"{where}.{side} must be a list of {n} finite numbers, got {_json_text(value)}")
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


def _check_header(doc: Any, source: str) -> None:
    if not isinstance(doc, Mapping):
        raise AugmenterError(f"{source}: expected a JSON object, got {type(doc).__name__}")
    if doc.get("format") != FORMAT_NAME or not isinstance(doc.get("format"), str):
        raise AugmenterError(
            f"{source}: not an extjac augmenter (format {_short(doc.get('format'))}, expected {FORMAT_NAME!r})"
        )
    version = doc.get("version")
    if not _is_int(version):
        raise AugmenterError(f'{source}: field "version" must be the integer {FORMAT_VERSION}, '
                             f"got {_json_text(version)}")
    if version != FORMAT_VERSION:
        raise AugmenterError(
            f"{source}: format version {version!r} is not supported "
            f"(this extjac reads version {FORMAT_VERSION})"
        )


def _refuse_constant(name: str) -> Any:
    """``parse_constant`` for :func:`json.loads`: NaN and Infinity are not JSON."""
    raise ValueError(f"{name} is not a JSON number")


def load_augmenter(path: str | os.PathLike) -> Augmenter:
    """Load an augmenter from a JSON file written by :meth:`PolynomialAugmenter.save`.

    The file must be a regular file of at most :data:`MAX_AUGMENTER_BYTES` bytes of
    UTF-8 JSON nesting at most :data:`MAX_JSON_DEPTH` levels; the whole document is
    checked (see :meth:`PolynomialAugmenter.from_dict`) before the map is built.

    Raises:
        AugmenterError: ``path`` is not a path, the file is missing, unreadable, not
            a regular file (a FIFO, a device), too large, not UTF-8, not JSON (e.g.
            truncated), nested too deeply, of another format or version, or malformed;
            one line naming the file and the field.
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
    _check_header(doc, source)
    kind = doc.get("type")
    if kind == "polynomial":
        return PolynomialAugmenter.from_dict(doc, source)
    raise AugmenterError(f"{source}: unknown augmenter type {_short(kind)}; known types: polynomial")


def random_polynomial_augmenter(
    n: int,
    degree: int = 2,
    seed: int = 0,
    scale: float = 1.0,
    r: int = 1,
    info: DesignInfo | None = None,
) -> PolynomialAugmenter:
    """A seeded random polynomial map: the paper's "non-optimal" extended Jacobian.

    Coefficients are independent normal draws of standard deviation ``scale`` over
    the full basis of degree 1..``degree`` in all n coordinates.

    Raises:
        AugmenterError: ``n`` or ``degree`` out of the basis limits (see
            :meth:`MonomialBasis.full`), or ``info`` not a :class:`DesignInfo`.
        InvalidValueError: ``seed`` not an integer ≥ 0, ``scale`` not positive and
            finite, ``r`` not an integer in 1..n.
    """
    basis = MonomialBasis.full(n, degree)
    seed = integer(seed, "seed", minimum=0)
    scale = positive(scale, "scale")
    r = integer(r, "r", minimum=1, maximum=basis.n)
    F = np.random.default_rng(seed).normal(0.0, scale, size=(r, len(basis)))
    return PolynomialAugmenter(basis, F, info, label=f"nonoptimal(seed={seed})", metadata={"seed": seed})


def nonoptimal_augmenter(task_map: TaskMap, seed: int) -> PolynomialAugmenter:
    """The paper's "non-optimal" map for a task: a seeded random quadratic map with one
    function per redundant coordinate, designed for (and checked against) ``task_map``.

    Raises:
        InvalidValueError: ``task_map`` is not a :class:`~extjac.task_maps.TaskMap`, it has
            no redundancy, or ``seed`` is not an integer ≥ 0.
    """
    if not isinstance(task_map, TaskMap):
        raise InvalidValueError(f"task_map must be a TaskMap, got {type(task_map).__name__}")
    if task_map.redundancy < 1:
        raise InvalidValueError(f"the task has no redundancy (n = {task_map.n}, task dimension {task_map.m}): "
                                "there is nothing to augment")
    return random_polynomial_augmenter(task_map.n, 2, seed=seed, r=task_map.redundancy,
                                       info=DesignInfo.of_task(task_map))
