"""The geometric design's file: its foliation and settings, not ω (ω comes from the task).

A document of ``type`` ``"geometric"`` holds the header of every augmenter file
(:mod:`~extjac.augmenters.augmenter_file`), what the design was made for (robot, frame,
chart, n, r), the leaf coordinates normalising ω (1-based, r of them), optionally the
leaf ``direction`` (r lists of n numbers, orthonormal), the ``zero_leaf`` (n numbers),
the RK4 ``steps``, the ``dh`` method and free-form ``metadata`` (e.g. E(h) before and
after an optimisation). Loading needs the task the design serves, because ω is computed
from its Jacobian (or Eq. 26 in closed form on POLYCRANK): see
:func:`extjac.methods.load_design`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._io import to_jsonable, write_json_atomic
from ..errors import AugmenterError
from .augmenter_file import (
    FORMAT_NAME,
    FORMAT_VERSION,
    check_header,
    checked_metadata,
    field_int,
    field_text,
    json_text,
)
from .base import DesignInfo
from .geometric import GeometricAugmenter
from .geometric_settings import DH_CHOICES, MAX_RK4_STEPS
from .monomials import MAX_COORDINATES

__all__ = ["GeometricFields", "geometric_document", "geometric_fields", "save_design"]


class GeometricFields(NamedTuple):
    """The checked fields of a geometric design document."""

    info: DesignInfo
    leaf: tuple[int, ...]
    direction: np.ndarray | None
    zero_leaf: np.ndarray
    steps: int
    dh: str
    metadata: dict[str, Any]


def geometric_document(design: GeometricAugmenter, metadata: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The JSON document of a geometric design (module docstring).

    Raises:
        AugmenterError: ``metadata`` holds what JSON cannot (see
            :func:`~extjac.augmenters.augmenter_file.checked_metadata`).
    """
    plain, _ = checked_metadata(metadata, design.n)
    doc: dict[str, Any] = {
        "format": FORMAT_NAME, "version": FORMAT_VERSION, "type": "geometric", "label": "geometric",
        "robot": design.info.robot, "frame": design.info.frame, "chart": design.info.chart,
        "n": design.n, "r": design.r, "leaf": [j + 1 for j in design.leaf],
        "zero_leaf": design.zero_leaf.tolist(), "steps": design.settings.steps, "dh": design.settings.dh,
        "metadata": plain,
    }
    if design.direction is not None:
        doc["direction"] = design.direction.T.tolist()
    return to_jsonable(doc)


def save_design(design: GeometricAugmenter, path: str | os.PathLike, metadata: Mapping[str, Any] | None = None) -> Path:
    """Write the design's document to ``path`` atomically (no half-written file)."""
    return write_json_atomic(path, geometric_document(design, metadata))


def geometric_fields(doc: Mapping[str, Any], source: str) -> GeometricFields:
    """Check a whole geometric design document and return its values.

    Raises:
        AugmenterError: One line naming ``source``, the field and what is valid.
    """
    check_header(doc, source)
    n = field_int(doc, "n", 1, MAX_COORDINATES, source)
    r = field_int(doc, "r", 1, n, source)
    info = DesignInfo(field_text(doc, "robot", source), field_text(doc, "frame", source),
                      field_text(doc, "chart", source), n, r)
    leaf = _leaf(doc.get("leaf"), n, r, source)
    # the design's constructor checks the rest (directions that span r dimensions, the
    # zero-leaf's bound); load_design names the file in its message
    direction = None if "direction" not in doc else _numbers(doc["direction"], (r, n), "direction", source).T
    zero_leaf = _numbers(doc.get("zero_leaf"), (n,), "zero_leaf", source)
    steps = field_int(doc, "steps", 1, MAX_RK4_STEPS, source)
    dh = doc.get("dh", "auto")
    if dh not in DH_CHOICES:
        raise AugmenterError(f'{source}: field "dh" must be one of {", ".join(DH_CHOICES)}, got {json_text(dh)}')
    metadata = doc.get("metadata", {})
    if metadata is None:
        metadata = {}
    if not isinstance(metadata, dict):
        raise AugmenterError(f'{source}: field "metadata" must be an object, got {json_text(metadata)}')
    return GeometricFields(info, leaf, direction, zero_leaf, steps, str(dh), dict(metadata))


def _leaf(value: Any, n: int, r: int, source: str) -> tuple[int, ...]:
    """The 1-based leaf coordinates of the file as 0-based ones."""
    ok = isinstance(value, list) and len(value) == r and all(
        isinstance(j, int) and not isinstance(j, bool) and 1 <= j <= n for j in value) and len(set(value)) == r
    if not ok:
        raise AugmenterError(f'{source}: field "leaf" must be {r} distinct coordinates in 1..{n} (1-based), '
                             f"got {json_text(value)}")
    return tuple(j - 1 for j in value)


def _numbers(value: Any, shape: tuple[int, ...], name: str, source: str) -> np.ndarray:
    """A field of finite numbers of the given shape."""
    try:
        arr = np.array(value, dtype=float)
        good = arr.shape == shape and bool(np.all(np.isfinite(arr)))
    except (TypeError, ValueError):
        good = False
    if not good or _has_text(value):
        what = " x ".join(str(s) for s in shape)
        raise AugmenterError(f'{source}: field "{name}" must be {what} finite numbers, got {json_text(value)}')
    return arr


def _has_text(value: Any) -> bool:
    """Whether a nested list holds strings or booleans (numpy would convert them)."""
    if isinstance(value, list):
        return any(_has_text(v) for v in value)
    return isinstance(value, (str, bool))
