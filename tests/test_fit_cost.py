"""The cost model of a variational fit: memory, chunk size, refusal over the budget."""

from __future__ import annotations

import pytest

from extjac.augmenters.fit_cost import DEFAULT_FIT_MEMORY, MIN_FIT_CHUNK, fit_cost, matrix_flop_rate
from extjac.errors import FitError


def test_the_chunk_fills_the_budget_and_no_more():
    """Memory 8 (3K² + A r n) + 8 c (2A + 4n²) ≤ budget with c as large as that allows
    (a 100-joint chain); the chunk asked for where it fits (POLYCRANK's fit)."""
    small = fit_cost(basis_size=35, factors=21, forms=1, coordinates=7, dependent=5, points=4_700_000)
    assert small.chunk_size == 1 << 16 and small.chunks == -(-4_700_000 // (1 << 16))
    budget = 1 << 30
    cost = fit_cost(basis_size=5150, factors=99, forms=94, coordinates=100, dependent=100, points=1 << 20,
                    memory=budget)
    fixed, per_point = 8 * (3 * 5150**2 + 99 * 94 * 100), 8 * (2 * 99 + 4 * 100 * 100)
    assert MIN_FIT_CHUNK <= cost.chunk_size < 1 << 16
    assert fixed + cost.chunk_size * per_point <= budget < fixed + (cost.chunk_size + 1) * per_point
    assert cost.total_bytes == fixed + cost.chunk_size * per_point and cost.memory == budget


def test_a_fit_over_the_budget_is_refused_with_what_to_change():
    with pytest.raises(FitError) as err:
        fit_cost(basis_size=38760, factors=8000, forms=2, coordinates=14, dependent=14, points=1 << 20)
    text = str(err.value)
    assert "M is K x K with K = 38760 basis functions: 11.2 GiB, three times over with its factor" in text
    assert f"above the memory budget of {DEFAULT_FIT_MEMORY >> 20} MiB" in text
    assert "lower --degree, use fewer --basis-coordinates, or raise --memory" in text


def test_flops_and_estimates_follow_the_formula():
    """flops = P (2/3 m³ + 2 m² n + A d + 2 A r n) + 2 K² n + K³/3; the time on w workers
    shares the points and adds M's solve at the measured rate."""
    cost = fit_cost(basis_size=119, factors=84, forms=1, coordinates=7, dependent=7, points=10_000)
    m = 6
    per = 2 / 3 * m**3 + 2 * m * m * 7 + 84 * 7 + 2 * 84 * 1 * 7
    assert cost.flops == pytest.approx(10_000 * per + 2 * 119**2 * 7 + 119**3 / 3, rel=1e-12)
    assert cost.seconds(1) is None
    timed = cost.measured(1e-5, 1e9)
    solve = (2 * 119**2 * 7 + 119**3 / 3) / 1e9
    assert timed.seconds(1) == pytest.approx(0.1 + solve, rel=1e-12)
    assert timed.seconds(4) == pytest.approx(0.025 + solve, rel=1e-12)
    assert set(timed.to_dict((1, 2))["seconds"]) == {"1", "2"}
    assert matrix_flop_rate(64, 1) > 0


@pytest.mark.parametrize(("robot", "degree", "polynomials", "budget"),
                         [("panda", 5, "legendre", 24 << 20), ("panda", 4, "monomial", 20 << 20),
                          ("baxter", 3, "legendre", 64 << 20)])
def test_a_fit_stays_within_its_modelled_memory(robot, degree, polynomials, budget):
    """The arrays a whole fit allocates (numpy's, as tracemalloc sees them), at their peak,
    stay within the plan's working set, plus 16 MiB for the rest of the process's objects."""
    import tracemalloc

    from extjac import FrameTaskMap, load_robot
    from extjac.augmenters import FitOptions, MonomialBasis, fit_variational
    from extjac.augmenters.region_check import regular_codistribution
    from extjac.augmenters.ritz import plan_ritz
    from extjac.quadrature import Region, SobolRule
    from extjac.task_maps import MultiFrameTaskMap

    if robot == "panda":
        arm = load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
        task = FrameTaskMap(arm, "panda_hand", "log")
    else:
        arm = load_robot("baxter", tip=["left_gripper", "right_gripper"])
        task = MultiFrameTaskMap(arm, ["left_gripper", "right_gripper"], "log")
    region = Region.around(task.reference, 0.4, arm.lower_limits, arm.upper_limits)
    chosen = regular_codistribution(task, region, None)
    basis, rule = MonomialBasis.full(task.n, degree), SobolRule(1 << 13)
    options = FitOptions(memory=budget, polynomials=polynomials)
    plan = plan_ritz(chosen, region, basis, rule, options)
    assert plan.cost.chunks > 1  # the budget, not the rule, sizes the chunks
    tracemalloc.start()
    try:
        fit_variational(task, region, basis, rule, codistribution=chosen, options=options)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak <= plan.cost.total_bytes + (16 << 20), (peak / 2**20, plan.cost.total_bytes / 2**20)
