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

Augmenters are saved as JSON in the format of :mod:`extjac.augmenters.augmenter_file`
(the basis by name, the coefficients, what the map was designed for), which reads and
checks a document; :func:`load_augmenter` builds the map a file describes.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import backend
from .._io import write_json_atomic
from .._validation import as_points, describe, integer, positive
from ..errors import AugmenterError, InvalidValueError
from ..task_maps import TaskMap
from .augmenter_file import FORMAT_NAME, FORMAT_VERSION, checked_metadata, polynomial_fields, read_document
from .base import Augmenter, DesignInfo
from .monomials import MonomialBasis

__all__ = [
    "NONOPTIMAL_SEED",
    "MonomialBasis",
    "PolynomialAugmenter",
    "load_augmenter",
    "nonoptimal_augmenter",
    "random_polynomial_augmenter",
]

#: Default seed of the "non-optimal" random map. The paper's random map is not
#: published; with this seed the map's extended Jacobian stays regular along both of
#: the paper's POLYCRANK problems (several seeds in 0..7 run into algorithmic singularities).
NONOPTIMAL_SEED = 6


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

    basis: MonomialBasis
    coefficients: np.ndarray  #: (r, K), read-only
    label: str
    metadata: dict[str, Any]
    _fitted_region: tuple[np.ndarray, np.ndarray] | None
    _core: Any | None  #: the compiled twin (``extjac._core.Polynomial``), or None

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
        F = _coefficient_matrix(coefficients, basis)  # read-only: the differentials (Python, core) are built from it
        base = info or DesignInfo()
        checked, region = checked_metadata(metadata, basis.n)
        self._set(basis=basis, coefficients=F, info=DesignInfo(base.robot, base.frame, base.chart, basis.n, F.shape[0]),
                  label=label, metadata=checked, _fitted_region=region, _core=_core_polynomial(basis, F))

    def __reduce__(self) -> tuple[type[PolynomialAugmenter], tuple[Any, ...]]:
        """Pickled as its basis, coefficients, info, label and metadata: the compiled twin
        is built again where it is unpickled (a Dask worker)."""
        return (PolynomialAugmenter, (self.basis, self.coefficients, self.info, self.label, self.metadata))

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

    def core_augmenter(self) -> Any | None:
        """The core's ``Polynomial`` for h = F φ, built when the map was made; None with
        the Python backend (chosen at every call, :func:`extjac.backend.use`)."""
        if self._core is None or backend.core() is None:
            return None
        return self._core

    def differential_one(self, x: np.ndarray) -> np.ndarray:
        core = self.core_augmenter()
        if core is not None:
            return core.differential(x)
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

        The fields (checked by :func:`~extjac.augmenters.augmenter_file.polynomial_fields`):
        ``format`` and ``version`` (see :data:`~extjac.augmenters.augmenter_file.FORMAT_NAME`,
        :data:`~extjac.augmenters.augmenter_file.FORMAT_VERSION`), ``type`` ``"polynomial"``,
        ``n`` (an integer in 1..:data:`~extjac.augmenters.monomials.MAX_COORDINATES`),
        ``basis`` (1..:data:`~extjac.augmenters.monomials.MAX_BASIS_SIZE` distinct
        monomial names), ``coefficients`` (r lists of one finite number per
        monomial, 1 ≤ r ≤ n; one flat list for r = 1), optionally ``r`` (must match
        the coefficients), ``label``, ``robot``, ``frame``, ``chart`` (strings of at
        most :data:`~extjac.augmenters.augmenter_file.MAX_TEXT_LENGTH` characters) and
        ``metadata`` (an object; its ``region`` as in :class:`PolynomialAugmenter`).

        Raises:
            AugmenterError: One line naming ``source``, the field and what is valid.
        """
        basis, F, info, label, metadata = polynomial_fields(doc, source)
        try:
            return cls(basis, F, info, label=label, metadata=metadata)
        except AugmenterError as exc:  # a check polynomial_fields does not cover
            raise AugmenterError(f"{source}: {exc}") from None


def _core_polynomial(basis: MonomialBasis, F: np.ndarray) -> Any | None:
    """The compiled twin of h = F φ, or None where the core is not the backend in use."""
    module = backend.core()
    if module is None:
        return None
    return module.Polynomial(np.ascontiguousarray(basis.exponents, dtype=np.int32), np.array(F))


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


def load_augmenter(path: str | os.PathLike) -> Augmenter:
    """Load an augmenter from a JSON file written by :meth:`PolynomialAugmenter.save`.

    The file must be a regular file of at most
    :data:`~extjac.augmenters.augmenter_file.MAX_AUGMENTER_BYTES` bytes of UTF-8 JSON
    nesting at most :data:`~extjac.augmenters.augmenter_file.MAX_JSON_DEPTH` levels
    (read by :func:`~extjac.augmenters.augmenter_file.read_document`); the whole document
    is checked (see :meth:`PolynomialAugmenter.from_dict`) before the map is built.

    Raises:
        AugmenterError: ``path`` is not a path, the file is missing, unreadable, not
            a regular file (a FIFO, a device), too large, not UTF-8, not JSON (e.g.
            truncated), nested too deeply, of another format or version, or malformed;
            one line naming the file and the field.
    """
    doc, source = read_document(path)
    return augmenter_from_document(doc, source)


def augmenter_from_document(doc: Mapping[str, Any], source: str) -> Augmenter:
    """The map a checked document's ``type`` names (the one dispatch on it; a geometric
    design, which needs its task, is refused with where to load it).

    Raises:
        AugmenterError: Another or no type, or a malformed document (naming ``source``).
    """
    kind = doc.get("type")
    if kind == "polynomial":
        return PolynomialAugmenter.from_dict(doc, source)
    if kind == "geometric":
        raise AugmenterError(f"{source}: a geometric design computes omega from its task: load it with "
                             "extjac.methods.load_design(path, task_map), or give it as --method with its robot")
    raise AugmenterError(f"{source}: unknown augmenter type {describe(kind)}; known types: polynomial, geometric")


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
