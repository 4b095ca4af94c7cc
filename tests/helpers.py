"""Test helpers: random configurations, finite differences, angle wrapping."""

from __future__ import annotations

import os
import signal

import numpy as np

#: A one-triangle STL mesh, for URDFs whose meshes must exist.
BOX_STL = """solid box
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 0.05 0 0
vertex 0 0.05 0
endloop
endfacet
endsolid box
"""

#: The Panda's finger joints, locked wherever the tests use the Panda's hand (n = 7).
PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


def regular_polycrank_configurations(n: int, seed: int, margin: float = 0.05) -> np.ndarray:
    """Random absolute angles away from POLYCRANK's singularities and the ZXZ gimbal lock.

    Kinematic singularities: sin x5 = 0 or sin(x2 - x1) = 0; the ZXZ chart is singular
    where sin x6 = 0. Each of these sines is kept above ``margin`` in magnitude.
    """
    rng = np.random.default_rng(seed)
    out = np.empty((0, 7))
    while out.shape[0] < n:
        x = rng.uniform(-np.pi, np.pi, size=(2 * n, 7))
        ok = (
            (np.abs(np.sin(x[:, 4])) > margin)
            & (np.abs(np.sin(x[:, 1] - x[:, 0])) > margin)
            & (np.abs(np.sin(x[:, 5])) > margin)
        )
        out = np.vstack([out, x[ok]])
    return out[:n]


def central_difference(f, x: np.ndarray, step: float = 1e-6) -> np.ndarray:
    """Central finite-difference Jacobian of f: R^n -> R^m at one point, shape (m, n)."""
    cols = []
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = step
        cols.append((f(x + e) - f(x - e)) / (2 * step))
    return np.stack(cols, axis=1)


def wrap_angle(a):
    """Angles in (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(a), 2 * np.pi)


def loop_points(start: np.ndarray, k: int = 7) -> np.ndarray:
    """k task points of a tilted ellipse around a 6-D task point ``start``, not closed."""
    phi = 2 * np.pi * np.arange(k) / k
    pts = np.repeat(np.asarray(start, dtype=float)[None], k, axis=0)
    pts[:, 0] += 0.05 * np.cos(phi)
    pts[:, 1] += 0.03 * np.sin(phi)
    pts[:, 2] += 0.01 * np.sin(phi)
    pts[:, 5] += 0.1 * np.cos(phi)
    return pts


def differences_of_h(aug, X: np.ndarray, step: float = 1e-4) -> np.ndarray:
    """Central differences of an augmenter's h, one coordinate at a time (another step and
    other batches than a design's own), shape (N, r, n); truncation error ~ step² |third derivative of h| / 6."""
    D = np.empty((X.shape[0], aug.r, aug.n))
    for j in range(aug.n):
        e = np.zeros(aug.n)
        e[j] = step
        D[:, :, j] = (aug.value(X + e) - aug.value(X - e)) / (2 * step)
    return D


def terminal_signals() -> None:
    """In a child before it runs: SIGINT and SIGHUP back to their default dispositions,
    as a terminal gives them. A test run started in the background (``cmd &``) or under
    ``nohup`` passes these signals down ignored, and the child would never see the
    signal its test sends."""
    for sig in (signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


def require_core_or_skip_module() -> None:
    """At a test module's top: skip the module without the compiled core, or fail it where
    EXTJAC_REQUIRE_CORE=1 says the core must be there."""
    import pytest

    from extjac import backend

    if backend.available():
        return
    if os.environ.get("EXTJAC_REQUIRE_CORE") == "1":
        pytest.fail(f"EXTJAC_REQUIRE_CORE=1 but the core is unavailable: {backend.unavailable_reason()}",
                    pytrace=False)
    pytest.skip(f"no compiled core: {backend.unavailable_reason()}", allow_module_level=True)
