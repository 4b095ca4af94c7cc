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
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._io import write_json_atomic
from .._validation import as_points
from ..errors import AugmenterError
from .base import Augmenter, DesignInfo
from .monomials import MonomialBasis

if TYPE_CHECKING:
    from ..task_maps import TaskMap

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
        coefficients: Shape (r, K), or (K,) for r = 1.
        info: What the map was designed for (robot, frame, chart); n and r are
            taken from the basis and the coefficients.
        label: A short name for reports (e.g. ``"eq28"``).
        metadata: Free-form JSON-serialisable notes saved with the map (e.g. how a
            fit was made).

    Raises:
        AugmenterError: Coefficients of the wrong shape or not finite.
    """

    def __init__(
        self,
        basis: MonomialBasis,
        coefficients: ArrayLike,
        info: DesignInfo | None = None,
        label: str = "polynomial",
        metadata: dict[str, Any] | None = None,
    ):
        F = np.array(coefficients, dtype=float)
        if F.ndim == 1:
            F = F[None, :]
        if F.ndim != 2 or F.shape[1] != len(basis):
            raise AugmenterError(
                f"coefficients: expected shape (r, {len(basis)}) for a basis of {len(basis)} monomials, "
                f"got {np.shape(coefficients)}"
            )
        if not np.all(np.isfinite(F)):
            raise AugmenterError("coefficients must be finite")
        F.setflags(write=False)
        self.basis = basis
        self.coefficients = F
        base = info or DesignInfo()
        self.info = DesignInfo(base.robot, base.frame, base.chart, basis.n, F.shape[0])
        self.label = label
        self.metadata = dict(metadata or {})
        self._affine_differential = _affine_differential(basis.exponents, F)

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
        h = self.basis.value(pts) @ self.coefficients.T
        return h[0] if single else h

    def differential(self, x: ArrayLike) -> np.ndarray:
        pts, single = as_points(x, self.n, "x")
        D = np.einsum("rk,nkj->nrj", self.coefficients, self.basis.gradient(pts))
        return D[0] if single else D

    def differential_one(self, x: np.ndarray) -> np.ndarray:
        # Degree ≤ 2 (Eq. 28 and the default fits): Dh(x) = b + S x, one product,
        # much cheaper than the batched monomial gradient for a single point.
        if self._affine_differential is None:
            return self.differential(x)
        b, S = self._affine_differential
        return b + (S @ x).reshape(b.shape)

    @property
    def fitted_region(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The box a fit recorded in the metadata (``region``), or None."""
        region = self.metadata.get("region")
        if not region:
            return None
        return np.asarray(region["lower"], dtype=float), np.asarray(region["upper"], dtype=float)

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
    def from_dict(cls, doc: dict[str, Any], source: str = "augmenter") -> PolynomialAugmenter:
        """Rebuild a map from its JSON document, validating every field."""
        _check_header(doc, source)
        try:
            n = int(doc["n"])
            names = list(doc["basis"])
            F = np.array(doc["coefficients"], dtype=float)
            info = DesignInfo(str(doc.get("robot", "")), str(doc.get("frame", "")), str(doc.get("chart", "")))
        except KeyError as exc:
            raise AugmenterError(f"{source}: missing field {exc.args[0]!r}") from None
        except (TypeError, ValueError) as exc:
            raise AugmenterError(f"{source}: malformed field ({exc})") from None
        basis = MonomialBasis.from_names(names, n)
        aug = cls(basis, F, info, label=str(doc.get("label", "polynomial")), metadata=doc.get("metadata") or {})
        if "r" in doc and int(doc["r"]) != aug.r:
            raise AugmenterError(f"{source}: r = {doc['r']} but the coefficients have {aug.r} rows")
        return aug


def _check_header(doc: Any, source: str) -> None:
    if not isinstance(doc, dict):
        raise AugmenterError(f"{source}: expected a JSON object, got {type(doc).__name__}")
    if doc.get("format") != FORMAT_NAME:
        raise AugmenterError(
            f"{source}: not an extjac augmenter (format {doc.get('format')!r}, expected {FORMAT_NAME!r})"
        )
    if doc.get("version") != FORMAT_VERSION:
        raise AugmenterError(
            f"{source}: format version {doc.get('version')!r} is not supported "
            f"(this extjac reads version {FORMAT_VERSION})"
        )


def load_augmenter(path: str | os.PathLike) -> Augmenter:
    """Load an augmenter from a JSON file written by :meth:`PolynomialAugmenter.save`.

    Raises:
        AugmenterError: The file is missing, not JSON (e.g. truncated), of another
            format or version, or malformed.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise AugmenterError(f"augmenter file {path} not found") from None
    except OSError as exc:
        raise AugmenterError(f"cannot read augmenter file {path}: {exc.strerror or exc}") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise AugmenterError(f"augmenter file {path} is not valid JSON (truncated?): {exc}") from None
    source = f"augmenter file {path}"
    _check_header(doc, source)
    kind = doc.get("type")
    if kind == "polynomial":
        return PolynomialAugmenter.from_dict(doc, source)
    raise AugmenterError(f"{source}: unknown augmenter type {kind!r}; known types: polynomial")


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
    """
    basis = MonomialBasis.full(n, degree)
    F = np.random.default_rng(seed).normal(0.0, scale, size=(r, len(basis)))
    return PolynomialAugmenter(basis, F, info, label=f"nonoptimal(seed={seed})", metadata={"seed": seed})


def nonoptimal_augmenter(task_map: TaskMap, seed: int) -> PolynomialAugmenter:
    """The paper's "non-optimal" map for a task: a seeded random quadratic map with one
    function per redundant coordinate, designed for (and checked against) ``task_map``."""
    return random_polynomial_augmenter(task_map.n, 2, seed=seed, r=task_map.redundancy,
                                       info=DesignInfo.of_task(task_map))
