"""The cost model of a variational fit: memory, chunk size, refusal over the budget, and
the structure of the time and peak-memory estimate (no timing is asserted)."""

from __future__ import annotations

import math

import pytest

from extjac.augmenters.fit_cost import DEFAULT_FIT_MEMORY, MIN_FIT_CHUNK, fit_cost
from extjac.augmenters.fit_timing import EXIT_FRACTION, K_SECONDS, MONOMIAL_STIFFNESS_SECONDS, FitTimes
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
    """flops = P (2/3 m³ + 2 m² n + A d + 2 A r n) + 2 K² n + K³/3; the fit on w workers
    takes t_set-up + (⌈P/c⌉ t_chunk + P t_point) / w + α K² + β K³ + γ K; the command
    t_so_far (1 + ε) + the fit on 1; the peak the larger of the peak so far and the
    resident set with M's working set and a chunk at the measured bytes a point."""
    cost = fit_cost(basis_size=119, factors=84, forms=1, coordinates=7, dependent=7, points=10_000,
                    chunk_size=4096)
    m = 6
    per = 2 / 3 * m**3 + 2 * m * m * 7 + 84 * 7 + 2 * 84 * 1 * 7
    assert cost.flops == pytest.approx(10_000 * per + 2 * 119**2 * 7 + 119**3 / 3, rel=1e-12)
    assert cost.seconds(1) is None and cost.command_seconds is None and cost.peak_bytes is None
    times = FitTimes(1e-5, 2e-3, 0.05, 500.0, 2.0, 200 << 20, 250 << 20)
    timed = cost.measured(times)
    alpha, beta, gamma = K_SECONDS
    k_side = alpha * 119**2 + beta * 119**3 + gamma * 119
    assert cost.chunks == 3 and timed.k_seconds == pytest.approx(k_side, rel=1e-12)
    assert timed.seconds(1) == pytest.approx(0.05 + 3 * 2e-3 + 0.1 + k_side, rel=1e-12)
    assert timed.seconds(4) == pytest.approx(0.05 + (3 * 2e-3 + 0.1) / 4 + k_side, rel=1e-12)
    assert timed.command_seconds == pytest.approx(2.0 * (1 + EXIT_FRACTION) + timed.seconds(1), rel=1e-12)
    during = (200 << 20) + 8 * (3 * 119**2 + 84 * 7) + 4096 * 500
    assert timed.peak_bytes == max(during, 250 << 20) == 250 << 20
    assert timed.measured(times._replace(peak_resident_bytes=1 << 20)).peak_bytes == during
    out = timed.to_dict((1, 2))
    assert set(out["seconds"]) == {"1", "2"} and out["times"]["seconds_per_point"] == 1e-5
    assert out["command_seconds"] == timed.command_seconds and out["peak_rss_bytes"] == timed.peak_bytes


def test_the_estimate_grows_with_points_chunks_and_basis_as_its_terms_say():
    """Twice the points add P t_point and the extra chunks' t_chunk, shared by the workers;
    a larger basis adds only to t_K, which rises with K; the monomial assembly adds σ S;
    without the time so far (another system) there is no command estimate."""
    times = FitTimes(3e-6, 1e-3, 0.01, None, None, 100 << 20, None)

    def seconds(points: int, K: int, workers: int = 1, elements: int = 0) -> float:
        cost = fit_cost(basis_size=K, factors=20, forms=2, coordinates=14, dependent=10, points=points,
                        chunk_size=1 << 14)
        value = cost._replace(monomial_elements=elements).measured(times).seconds(workers)
        assert value is not None
        return value

    P = 100_000
    more = (math.ceil(2 * P / 2**14) - math.ceil(P / 2**14)) * 1e-3 + P * 3e-6
    assert seconds(2 * P, 119) - seconds(P, 119) == pytest.approx(more, rel=1e-9)
    assert seconds(2 * P, 119, 2) - seconds(P, 119, 2) == pytest.approx(more / 2, rel=1e-9)
    ks = [seconds(P, K) for K in (35, 119, 679, 3059)]
    assert ks == sorted(ks) and len(set(ks)) == 4
    assert seconds(P, 679) - seconds(P, 119) == pytest.approx(
        fit_cost(basis_size=679, factors=1, forms=1, coordinates=2, dependent=1, points=1).k_seconds
        - fit_cost(basis_size=119, factors=1, forms=1, coordinates=2, dependent=1, points=1).k_seconds, rel=1e-9)
    assert seconds(P, 119, elements=10**6) - seconds(P, 119) == pytest.approx(MONOMIAL_STIFFNESS_SECONDS * 1e6,
                                                                              rel=1e-9)
    cost = fit_cost(basis_size=35, factors=6, forms=1, coordinates=7, dependent=5, points=7776).measured(times)
    assert cost.command_seconds is None and cost.peak_bytes == (100 << 20) + cost.fixed_bytes + cost.chunk_bytes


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


@pytest.mark.parametrize(("n", "degree"), [(7, 2), (9, 3), (14, 4)])
def test_the_monomial_assembly_counts_its_pair_elements(n, degree):
    """S = n Σ_j |k_j|², |k_j| = C(n + d, d) − C(n − 1 + d, d) monomials of a full basis
    containing x_j (all of degree ≤ d but those in the other n − 1 coordinates)."""
    from extjac.augmenters import MonomialBasis
    from extjac.augmenters.fit_timing import stiffness_elements

    containing = math.comb(n + degree, degree) - math.comb(n - 1 + degree, degree)
    assert stiffness_elements(MonomialBasis.full(n, degree).exponents) == n * n * containing**2


def test_the_sample_line_goes_through_the_larger_sample_with_its_intercept_in_range():
    """Two samples on a line give it back; a negative intercept (a point costing more in
    the larger chunk) is 0, one above the small sample or above half the larger is
    capped there, and the line still goes through the larger sample; one size is its
    time a point."""
    from extjac.augmenters.fit_timing import sample_line

    chunk, point = sample_line(0.002 + 512 * 3e-6, 512, 0.002 + 4096 * 3e-6, 4096)
    assert chunk == pytest.approx(0.002, rel=1e-9) and point == pytest.approx(3e-6, rel=1e-9)
    assert sample_line(1e-3, 512, 1e-2, 4096) == (0.0, pytest.approx(1e-2 / 4096, rel=1e-12))
    assert sample_line(9e-3, 512, 8e-3, 4096) == (4e-3, pytest.approx(4e-3 / 4096, rel=1e-12))  # the larger faster
    assert sample_line(3e-3, 512, 5e-3, 4096) == (2.5e-3, pytest.approx(2.5e-3 / 4096, rel=1e-12))  # mostly overhead
    assert sample_line(5e-3, 1000, 4e-3, 1000) == (0.0, pytest.approx(4e-6, rel=1e-12))


def test_the_sample_chunks_measure_a_point_s_memory_which_grows_with_joints_and_frames():
    """On the Panda's hand (n = 7, one frame) and Baxter's two (n = 14, two frames): the
    samples' times are positive, a point's arrays hold at least its coordinates, its
    dependent coordinates and ω (8 (n + d + r n) bytes), Baxter's more than the Panda's,
    and this process's age and resident set are read (Linux)."""
    import sys

    from extjac import FrameTaskMap, load_robot
    from extjac.augmenters import MonomialBasis
    from extjac.augmenters.fit_timing import measure_times
    from extjac.augmenters.region_check import regular_codistribution
    from extjac.augmenters.ritz import plan_ritz
    from extjac.quadrature import Region, SobolRule
    from extjac.task_maps import MultiFrameTaskMap

    panda = load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    baxter = load_robot("baxter", tip=["left_gripper", "right_gripper"])
    per_point = {}
    for task in (FrameTaskMap(panda, "panda_hand", "log"), MultiFrameTaskMap(baxter, ["left_gripper", "right_gripper"],
                                                                               "log")):
        region = Region.around(task.reference, 0.3, task.robot.lower_limits, task.robot.upper_limits)
        plan = plan_ritz(regular_codistribution(task, region, None), region, MonomialBasis.full(task.n, 2),
                         SobolRule(1 << 13))
        times = measure_times(plan.job, plan.cost.chunk_size)
        assert times.seconds_per_point > 0 and times.seconds_per_chunk >= 0 and times.setup_seconds >= 0
        n, r, d = task.n, plan.cost.forms, plan.cost.dependent
        assert times.bytes_per_point is not None and times.bytes_per_point >= 8 * (n + d + r * n)
        per_point[n] = times.bytes_per_point
        if sys.platform == "linux":
            assert times.so_far_seconds is not None and times.so_far_seconds > 0
            assert times.resident_bytes is not None and times.peak_resident_bytes is not None
            assert 0 < times.resident_bytes <= 1.05 * times.peak_resident_bytes
    assert per_point[14] > per_point[7]


@pytest.mark.skipif(not __import__("sys").platform.startswith("linux"), reason="/proc is Linux's")
def test_the_process_age_counts_the_start_up_and_the_resident_set_an_array():
    """A process that sleeps 0.3 s before asking is at least that old (to the 10 ms ticks);
    64 MiB written raise its resident set by about as much, and the peak follows."""
    import subprocess
    import sys

    code = ("import time; time.sleep(0.3)\n"
            "from extjac._process import process_seconds, resident_bytes\n"
            "import numpy as np\n"
            "age = process_seconds(); before, _ = resident_bytes()\n"
            "x = np.ones(8 << 20); now, peak = resident_bytes()\n"
            "print(age, before, now, peak)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    age, before, now, peak = (float(v) for v in done.stdout.split())
    assert age >= 0.28
    assert now - before >= 60 * 2**20 and peak >= now - 2**20
