"""The chunks of a fit's moments: made from the rule and the index alone, summed in order."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import qmc

from extjac.augmenters import MonomialBasis
from extjac.augmenters.fit_options import FitOptions
from extjac.augmenters.ritz import plan_ritz
from extjac.augmenters.ritz_moments import ChunkSums, MomentJob, monomial_values
from extjac.cluster import InProcess
from extjac.paper import polycrank
from extjac.quadrature import GaussRule, Region, SobolRule


def test_monomial_values_without_the_large_intermediate():
    """The chunk's monomial values, one coordinate at a time (powers by repeated
    products), are the products numpy's prod of powers forms, to rounding."""
    rng = np.random.default_rng(3)
    pts = rng.uniform(-3, 3, size=(500, 5))
    alphas = rng.integers(0, 4, size=(40, 5))
    expected = np.prod(pts[:, None, :] ** alphas[None, :, :], axis=2)
    assert np.allclose(monomial_values(pts, alphas), expected, rtol=1e-14, atol=0)
    assert np.array_equal(monomial_values(pts, np.zeros((3, 5), dtype=int)), np.ones((500, 3)))


def test_a_sobol_chunk_made_alone_is_that_part_of_the_sequence():
    """Chunk i of a Sobol rule, made on its own (as a worker does), holds points
    i·step … of scipy's scrambled sequence drawn in one go."""
    region = Region([0.0, -1.0, 2.0], [1.0, 1.0, 3.0])
    rule = SobolRule(1 << 10, seed=5)
    reference = qmc.Sobol(d=2, scramble=True, seed=5).random(1 << 10)
    lo, hi = region.lower[[0, 2]], region.upper[[0, 2]]
    assert rule.chunk_count(region, [0, 2], 300) == 4  # chunks of 256, the power of two below 300
    for i in (3, 1):
        pts, w = rule.chunk(region, [0, 2], 300, i)
        assert np.array_equal(pts, lo + (hi - lo) * reference[256 * i: 256 * (i + 1)])
        assert np.allclose(w, 1.0 / (1 << 10))


def test_a_gauss_chunk_made_alone_matches_the_whole_rule():
    region = Region([0.0, -1.0, 2.0], [1.0, 1.0, 3.0])
    rule = GaussRule(5)
    axes = [rule.one_dimensional(region, j) for j in range(3)]  # the whole tensor rule, row-major
    grid = np.stack([g.ravel() for g in np.meshgrid(*(a[0] for a in axes), indexing="ij")], axis=1)
    weights = np.prod(np.stack([g.ravel() for g in np.meshgrid(*(a[1] for a in axes), indexing="ij")]), axis=0)
    pts, w = rule.chunk(region, [0, 1, 2], 17, 4)
    assert np.array_equal(pts, grid[68:85]) and np.allclose(w, weights[68:85], rtol=1e-15, atol=0)
    assert rule.chunk_count(region, [0, 1, 2], 17) == -(-125 // 17)


def _polycrank_job(chunk_size: int) -> MomentJob:
    plan = plan_ritz(polycrank.codistribution(), polycrank.region_d(), MonomialBasis.full(7, 2), SobolRule(1 << 12),
                     FitOptions(chunk_size=chunk_size, polynomials="monomial"))
    return plan.job


def test_sums_do_not_depend_on_the_chunking():
    """POLYCRANK's moments over 4096 Sobol points: one chunk against 16 (to rounding),
    and the same 16 chunks in any order of computation give the same sums in index order."""
    whole = InProcess().run(_polycrank_job(1 << 12))
    job = _polycrank_job(1 << 8)
    assert job.chunks == 16
    split = InProcess().run(job)
    assert split.points == whole.points == 1 << 12
    assert np.allclose(split.moments, whole.moments, rtol=1e-12, atol=1e-12 * np.abs(whole.moments).max())
    assert split.omega_norm_sq == pytest.approx(whole.omega_norm_sq, rel=1e-12)
    parts = {i: job.chunk(i) for i in reversed(range(job.chunks))}
    total = job.empty()
    for i in range(job.chunks):
        total = total.plus(parts[i])
    assert np.array_equal(total.moments, split.moments) and total.omega_norm_sq == split.omega_norm_sq


def test_chunk_sums_add():
    a = ChunkSums(np.ones((2, 1, 3)), 1.5, 10)
    b = ChunkSums(np.full((2, 1, 3), 2.0), 0.5, 5)
    c = a.plus(b)
    assert np.array_equal(c.moments, np.full((2, 1, 3), 3.0)) and c.omega_norm_sq == 2.0 and c.points == 15
