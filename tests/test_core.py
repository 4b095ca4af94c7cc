r"""The compiled core (``extjac._core``) against the Python reference, quantity by quantity.

Every test runs the same call under ``backend.use("core")`` and ``backend.use("python")``
and first asserts that the core path is really taken (else it would compare the
reference with itself).

Tolerances. One-point kinematics (k, J, placements) are the same arithmetic in both
(Pinocchio's C++ under both, the chart's closed forms in double): 1e-12 absolute.
A right inverse solves a linear system; both solvers are backward stable, so their
answers differ by a forward error of order ε κ ‖dx‖ (κ the condition number of the
inverted matrix, computed here independently by numpy's SVD): the bound is
``max(1e-12, 64 ε κ) ‖dx‖``, 64 covering the dimension-dependent constants of QR/LU
(n ≤ 7) with room. An exact (SVD) condition number of either side agrees to
``64 ε κ`` relative for the same reason (σ_min is known to ε σ_max absolutely).
The regulation compounds a handful of Newton steps: x to 1e-9.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

import extjac
from extjac import backend
from extjac.augmenters.geometric_settings import GeometricSettings
from extjac.augmenters.polynomial import random_polynomial_augmenter
from extjac.batch import regulate_many
from extjac.errors import ChartError, ExtjacWarning
from extjac.inverses import ExtendedJacobian, PseudoInverse, RightInverse
from extjac.regulation import RegulateOptions, regulate
from extjac.solver.step import one_step
from extjac.status import Status
from helpers import regular_polycrank_configurations

if not backend.available():
    if os.environ.get("EXTJAC_REQUIRE_CORE") == "1":
        pytest.fail(f"EXTJAC_REQUIRE_CORE=1 but the core is unavailable: {backend.unavailable_reason()}",
                    pytrace=False)
    pytest.skip(f"no compiled core: {backend.unavailable_reason()}", allow_module_level=True)

EPS = float(np.finfo(float).eps)
N_POINTS = 50  # random configurations per robot and chart
ATOL = 1e-12  # one-point kinematics
SOLVE_C = 64.0  # constant of the ε κ forward-error bound of a backward-stable solve
SCREEN = 3000.0  # the core's kScreen: its conditions are the 2-norm ones within this factor of cond_max


def both(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, Any]:
    """fn(*args, **kwargs) on the core, then on the Python reference."""
    with backend.use("core"):
        core = fn(*args, **kwargs)
    with backend.use("python"):
        ref = fn(*args, **kwargs)
    return core, ref


def assert_close(a: Any, b: Any, atol: float = ATOL, what: str = "") -> None:
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, what
    err = float(np.max(np.abs(a - b))) if a.size else 0.0
    assert err <= atol, f"{what}: max |core - python| = {err:.3e} > {atol:.1e}"


# ------------------------------------------------------------------------- robots and points

@pytest.fixture(scope="module")
def robots(polycrank_robot: extjac.Robot, panda_robot: extjac.Robot) -> dict[str, extjac.Robot]:
    return {
        "polycrank": polycrank_robot,
        "panda": panda_robot,
        "ur5": extjac.load_robot("ur5"),
        "kinova": extjac.load_robot("kinova"),  # three unbounded joints stored as (cos, sin)
    }


#: (robot, frame, chart) of every task compared; frame None: the robot's default.
CASES = [
    ("polycrank", "tool", "zxz"),
    ("polycrank", "tool", "log"),
    ("panda", "panda_hand", "log"),
    ("panda", "panda_hand", "zxz"),
    ("panda", "panda_hand", "zyx"),
    ("panda", "panda_hand", "position"),
    ("ur5", None, "position"),
    ("kinova", None, "log"),
    ("kinova", None, "zyx"),
    ("kinova", None, "position"),
]
CASE_IDS = [f"{r}-{c}" for r, _, c in CASES]


def configurations(robot: extjac.Robot, name: str, count: int, seed: int) -> np.ndarray:
    """Seeded random configurations: POLYCRANK's away from its singularities and the ZXZ
    lock, else uniform in the joint limits (±2.5 rad where a joint is unbounded)."""
    if name == "polycrank":
        return regular_polycrank_configurations(count, seed)
    limits = robot.joint_limits
    lo = np.where(np.isfinite(limits.lower), limits.lower, -2.5)
    hi = np.where(np.isfinite(limits.upper), limits.upper, 2.5)
    return np.random.default_rng(seed).uniform(lo, hi, size=(count, robot.nx))


def task_of(robots: dict[str, extjac.Robot], case: tuple[str, str | None, str]) -> extjac.FrameTaskMap:
    name, frame, chart = case
    task = extjac.FrameTaskMap(robots[name], frame, chart)
    with backend.use("core"):
        assert task.core_task() is not None, "the core does not hold this task: nothing would be compared"
    return task


def reference_near(k: np.ndarray, chart: str, rng: np.random.Generator) -> np.ndarray:
    """A reference near k: its angles moved a little and, for an Euler chart, by whole
    turns too (so the branch choice matters)."""
    ref = k + rng.normal(0.0, 0.05, size=k.shape)
    if chart not in ("log", "position"):
        ref[3:] += 2 * np.pi * rng.integers(-1, 2, size=3)
    return ref


def test_the_special_joint_maps_are_covered(robots: dict[str, extjac.Robot]) -> None:
    """POLYCRANK's absolute angles are not the identity map; Kinova's q is not affine in x."""
    assert not robots["polycrank"].joint_map.is_identity
    assert not robots["kinova"].q_is_affine_in_x
    assert robots["panda"].nx == 7


# ------------------------------------------------------------------------- task map

@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_value_and_jacobian_one(robots: dict[str, extjac.Robot], case: tuple[str, str | None, str]) -> None:
    task = task_of(robots, case)
    X = configurations(task.robot, case[0], N_POINTS, seed=11)
    rng = np.random.default_rng(12)
    for x in X:
        (kc, Jc), (kp, Jp) = both(task.value_and_jacobian_one, x)
        assert_close(kc, kp, what="k")
        assert_close(Jc, Jp, what="J")
        ref = reference_near(kp, case[2], rng)
        (kc, Jc), (kp, Jp) = both(task.value_and_jacobian_one, x, ref)
        assert_close(kc, kp, what="k with a reference")
        assert_close(Jc, Jp, what="J with a reference")


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_batched_kinematics_and_spatial_jacobian(robots: dict[str, extjac.Robot],
                                                 case: tuple[str, str | None, str]) -> None:
    task = task_of(robots, case)
    X = configurations(task.robot, case[0], N_POINTS, seed=21)
    core, ref = both(task.kinematics, X)
    for field in ("position", "rotation", "linear", "angular"):
        assert_close(getattr(core, field), getattr(ref, field), what=field)
    core, ref = both(task.spatial_jacobian, X)
    assert_close(core, ref, what="spatial_jacobian (batch)")
    core, ref = both(task.spatial_jacobian, X[0])
    assert core.shape == (task.m if task.chart.n_angles == 0 else 6, task.n)
    assert_close(core, ref, what="spatial_jacobian (one point)")


# ------------------------------------------------------------------------- right inverses

def inverted_matrix(inverse: RightInverse, x: np.ndarray, J: np.ndarray) -> np.ndarray:
    """The square matrix whose condition the inverse reports (numpy, independent of both)."""
    if isinstance(inverse, ExtendedJacobian):
        return np.vstack([J, inverse.augmenter.differential(x)])
    assert isinstance(inverse, PseudoInverse)
    return J if inverse.damping == 0 else J @ J.T + inverse.damping**2 * np.eye(J.shape[0])


def exact_condition(inverse: RightInverse, x: np.ndarray, J: np.ndarray) -> float:
    kappa = float(np.linalg.cond(inverted_matrix(inverse, x, J)))
    return kappa if not (isinstance(inverse, PseudoInverse) and inverse.damping) else float(np.sqrt(kappa))


def assert_same_step(inverse: RightInverse, x: np.ndarray, J: np.ndarray, v: np.ndarray) -> float:
    """apply_one on both backends: dx, condition, sign (see the module docstring);
    returns ‖dx_core − dx_python‖ / (ε κ ‖dx‖), the measured constant."""
    (dxc, cc, sc), (dxp, cp, sp) = both(inverse.apply_one, x, J, v)
    kappa = exact_condition(inverse, x, J)
    scale = float(np.linalg.norm(dxp))
    diff = float(np.linalg.norm(dxc - dxp))
    assert diff <= max(1e-12, SOLVE_C * EPS * kappa) * scale, (diff, scale, kappa)
    assert sc == sp
    if isinstance(inverse, ExtendedJacobian):
        assert sc == np.sign(np.linalg.det(inverted_matrix(inverse, x, J)))
    else:
        assert sc is None
    threshold = inverse.cond_max / SCREEN
    assert abs(cp - kappa) <= SOLVE_C * EPS * kappa * kappa, (cp, kappa)  # the reference's: always the 2-norm one
    if cc > threshold:  # the core's is the 2-norm one too
        assert abs(cc - cp) <= SOLVE_C * EPS * kappa * kappa, (cc, cp)
        assert abs(cc - kappa) <= SOLVE_C * EPS * kappa * kappa, (cc, kappa)
    else:  # the core's exact κ₁ only says "far from singular": κ₂ ≤ n κ₁ keeps the verdict
        assert cp <= J.shape[1] * cc * (1 + 1e-10) < inverse.cond_max, (cp, cc)
        assert cc >= kappa / J.shape[1] * (1 - 1e-10), (cc, kappa)  # κ₂ ≤ n κ₁
    # J J# v = v (not damped); Dh J# v = 0 (extended): residuals of a backward-stable solve
    A = inverted_matrix(inverse, x, J) if isinstance(inverse, ExtendedJacobian) else J
    if not (isinstance(inverse, PseudoInverse) and inverse.damping):
        rhs = np.concatenate([v, np.zeros(A.shape[0] - v.shape[0])])
        residual = float(np.linalg.norm(A @ dxc - rhs))
        assert residual <= SOLVE_C * EPS * (np.linalg.norm(A, 2) * np.linalg.norm(dxc) + np.linalg.norm(v))
    return diff / (EPS * kappa * scale) if scale else 0.0


def inverses_for(task: extjac.FrameTaskMap, seed: int) -> list[RightInverse]:
    r = task.n - task.m
    out: list[RightInverse] = [PseudoInverse(), PseudoInverse(damping=0.1), PseudoInverse(cond_max=10.0)]
    for degree in (2, 3):
        augmenter = random_polynomial_augmenter(task.n, degree, seed=seed + degree, scale=0.5, r=r)
        out.append(ExtendedJacobian(augmenter))
        out.append(ExtendedJacobian(augmenter, cond_max=10.0))  # every condition exact
    with backend.use("core"):
        for inverse in out:
            assert inverse.core_inverse() is not None
    return out


#: The tasks with redundancy whose inverses are compared (one per robot and chart kind).
INVERSE_CASES = [CASES[i] for i in (0, 1, 2, 3, 5, 6, 9)]


@pytest.mark.parametrize("case", INVERSE_CASES, ids=[f"{r}-{c}" for r, _, c in INVERSE_CASES])
def test_right_inverses_apply_one(robots: dict[str, extjac.Robot], case: tuple[str, str | None, str]) -> None:
    task = task_of(robots, case)
    X = configurations(task.robot, case[0], N_POINTS, seed=31)
    inverses = inverses_for(task, seed=7)
    rng = np.random.default_rng(32)
    for x in X:
        with backend.use("python"):
            _, J = task.value_and_jacobian_one(x)
        v = rng.normal(size=task.m)
        for inverse in inverses:
            assert_same_step(inverse, x, J, v)


def test_right_inverses_near_a_kinematic_singularity(robots: dict[str, extjac.Robot]) -> None:
    """POLYCRANK with sin x5 → 0: κ from 1e3 to beyond cond_max, the exact branch of the
    default cond_max on both backends, and the same verdict (≤ cond_max or not)."""
    task = task_of(robots, ("polycrank", "tool", "zxz"))
    inverses = inverses_for(task, seed=3)
    x0 = regular_polycrank_configurations(1, seed=41)[0]
    v = np.random.default_rng(42).normal(size=task.m)
    for offset in np.logspace(-2, -9, 8):
        x = x0.copy()
        x[4] = offset
        with backend.use("python"):
            _, J = task.value_and_jacobian_one(x)
        for inverse in inverses:
            (_, cc, _), (_, cp, _) = both(inverse.apply_one, x, J, v)
            assert (cc <= inverse.cond_max) == (cp <= inverse.cond_max), (offset, cc, cp)
            if exact_condition(inverse, x, J) < 1e10:  # beyond, dx carries no digits to compare
                assert_same_step(inverse, x, J, v)


def test_an_exactly_singular_matrix_is_not_a_step() -> None:
    """A zero row: no step on either backend (infinite condition, NaN dx), never a number."""
    J = np.zeros((3, 7))
    J[0, 0], J[1, 1] = 1.0, 1.0
    x, v = np.zeros(7), np.ones(3)
    for inverse in (PseudoInverse(), ExtendedJacobian(random_polynomial_augmenter(7, 2, seed=1, r=4))):
        (dxc, cc, _), (dxp, cp, _) = both(inverse.apply_one, x, J, v)
        assert cc == cp == np.inf
        assert not np.all(np.isfinite(dxc)) and not np.all(np.isfinite(dxp))


# ------------------------------------------------------------------------- chart errors

def chart_errors(fn: Callable[[], Any]) -> tuple[str, str]:
    """The ChartError messages of fn() on the core and on the reference."""
    messages = []
    for name in ("core", "python"):
        with backend.use(name), pytest.raises(ChartError) as info:
            fn()
        messages.append(str(info.value))
    return messages[0], messages[1]


def test_euler_gimbal_lock_raises_the_same_chart_error(robots: dict[str, extjac.Robot]) -> None:
    """POLYCRANK's ZXZ β is x6: at x6 = 0 the chart is singular."""
    task = task_of(robots, ("polycrank", "tool", "zxz"))
    x = regular_polycrank_configurations(1, seed=51)[0]
    x[5] = 0.0
    with backend.use("python"), pytest.warns(ExtjacWarning, match="gimbal lock"):
        assert abs(task.value(x)[4]) < 1e-12  # β = 0 indeed (the batch path warns of the lock)
    core, ref = chart_errors(lambda: task.value_and_jacobian_one(x))
    assert core == ref and "gimbal lock" in ref
    core, ref = chart_errors(lambda: task.value_and_jacobian_one(x, np.zeros(task.m)))
    assert core == ref


def test_log_chart_at_pi_raises_the_same_chart_error(robots: dict[str, extjac.Robot]) -> None:
    """A reference whose rotation is a half turn from the frame's: Log is singular there."""
    task = task_of(robots, ("panda", "panda_hand", "log"))
    x = configurations(task.robot, "panda", 1, seed=61)[0]
    with backend.use("python"):
        kin = task.kinematics(x)
    R = kin.rotation[0]
    half_turn = pin.exp3(np.pi * np.array([0.0, 0.6, 0.8]))
    reference = np.concatenate([kin.position[0], pin.log3(R @ half_turn)])
    core, ref = chart_errors(lambda: task.value_and_jacobian_one(x, reference))
    assert core == ref and "about pi" in ref
    inverse = PseudoInverse()  # the step of the solvers raises it too
    core, ref = chart_errors(lambda: one_step(task, inverse, x, reference))
    assert core == ref


# ------------------------------------------------------------------------- regulate

@pytest.fixture(scope="module")
def panda_log(robots: dict[str, extjac.Robot]) -> extjac.FrameTaskMap:
    return task_of(robots, ("panda", "panda_hand", "log"))


def regulation_inverses(task: extjac.FrameTaskMap) -> list[RightInverse]:
    return [PseudoInverse(), ExtendedJacobian(random_polynomial_augmenter(task.n, 2, seed=5, scale=0.5,
                                                                           r=task.n - task.m))]


def problems(task: extjac.FrameTaskMap, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(start, target): start within ±0.5 rad of x_reference, target k at another such point."""
    rng = np.random.default_rng(seed)
    x_ref = task.robot.x_reference
    out = []
    with backend.use("python"):
        for _ in range(count):
            x0 = x_ref + rng.uniform(-0.5, 0.5, size=task.n)
            target = task.value(x_ref + rng.uniform(-0.5, 0.5, size=task.n))
            out.append((x0, target))
    return out


def assert_same_regulation(core: Any, ref: Any, x_tol: float = 1e-9) -> None:
    assert core.status is ref.status
    assert core.iterations == ref.iterations
    assert_close(core.x, ref.x, atol=x_tol, what="x")
    if ref.status in (Status.CONVERGED, Status.OUTSIDE_LIMITS):
        assert core.position_error <= 1e-6 and core.orientation_error <= 1e-6
    if ref.limit_violation is None:
        assert core.limit_violation is None
    else:
        a, b = core.limit_violation, ref.limit_violation
        assert (a.joint, a.coordinate, a.theta, a.bound) == (b.joint, b.coordinate, b.theta, b.bound)
        assert abs(a.value - b.value) <= 1e-9 and abs(a.by - b.by) <= 1e-9


#: Runs longer than this are not in Newton's regime: they wander (orientation errors of 2 to 3 rad,
#: iterates tens of rad away) and amplify a roundoff difference about 5-fold a step (measured: 1e-15
#: after one step, 1e2 after 21, iteration counts 27 and 31), so only their first steps are compared.
NEWTON_ITERATIONS = 10
WANDER_PREFIX = 5  # steps of a long run compared (measured difference there ≤ 2e-12)


def test_regulate_random_problems(panda_log: extjac.FrameTaskMap) -> None:
    """Converged runs (3 to 9 Newton steps) agree to 1e-14 (measured); a run stopped by an
    algorithmic singularity took its last steps at κ up to cond_max, whose forward error
    ε κ ‖dx‖ bounds the tolerance on x there."""
    classes = {"newton": 0, "singular": 0, "long": 0}
    for inverse in regulation_inverses(panda_log):
        for x0, target in problems(panda_log, 200, seed=71):
            core, ref = both(regulate, panda_log, inverse, x0, target)
            if ref.iterations > NEWTON_ITERATIONS:
                classes["long"] += 1
                prefix = RegulateOptions(max_iterations=WANDER_PREFIX)
                core, ref = both(regulate, panda_log, inverse, x0, target, prefix)
                assert core.status is ref.status is Status.NOT_CONVERGED
                assert_close(core.x, ref.x, atol=1e-9, what="x after the first steps")
            elif ref.status in (Status.ALGORITHMIC_SINGULARITY, Status.KINEMATIC_SINGULARITY):
                classes["singular"] += 1
                tol = SOLVE_C * EPS * inverse.cond_max * max(1.0, float(np.max(np.abs(ref.x))))
                assert_same_regulation(core, ref, x_tol=tol)
            else:
                classes["newton"] += 1
                assert_same_regulation(core, ref)
    assert classes["newton"] >= 300 and classes["long"] <= 20, classes  # mostly a comparison of solutions


def outside_problems(task: extjac.FrameTaskMap, count: int, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Targets k(x_t) at x_t past one joint's limit by 0.1..0.3 rad, starts 0.05 rad from x_t:
    Newton converges near x_t, outside the limits."""
    rng = np.random.default_rng(seed)
    limits, out = task.joint_limits, []
    with backend.use("python"):
        for _ in range(count):
            x_t = task.robot.x_reference + rng.uniform(-0.3, 0.3, size=task.n)
            j = int(rng.integers(task.n))
            x_t[j] = limits.upper[j] + rng.uniform(0.1, 0.3) if rng.random() < 0.5 else \
                limits.lower[j] - rng.uniform(0.1, 0.3)
            out.append((x_t + rng.uniform(-0.05, 0.05, size=task.n), task.value(x_t)))
    return out


@pytest.mark.parametrize("limits", ["report", "clamp", "ignore"])
def test_regulate_limit_modes(panda_log: extjac.FrameTaskMap, limits: str) -> None:
    seen = set()
    for inverse in regulation_inverses(panda_log):
        for x0, target in outside_problems(panda_log, 20, seed=81):
            x0 = x0 if limits != "clamp" else panda_log.joint_limits.clamp(x0)
            core, ref = both(regulate, panda_log, inverse, x0, target, RegulateOptions(limits=limits))
            assert_same_regulation(core, ref)
            seen.add(ref.status)
            if limits == "clamp":
                assert panda_log.joint_limits.contains(core.x)
    expected = {"report": Status.OUTSIDE_LIMITS, "clamp": Status.NOT_CONVERGED, "ignore": Status.CONVERGED}[limits]
    assert expected in seen, seen


def test_regulate_clamps_through_a_joint_map(robots: dict[str, extjac.Robot]) -> None:
    """POLYCRANK clamps in v (relative angles) while x is absolute: the box is not x's."""
    task = task_of(robots, ("polycrank", "tool", "zxz"))
    inverse = PseudoInverse()
    rng = np.random.default_rng(91)
    X = regular_polycrank_configurations(40, seed=92)
    for a in range(20):
        target = task.value(X[2 * a + 1])
        core, ref = both(regulate, task, inverse, X[2 * a], target,
                         RegulateOptions(limits="clamp", max_iterations=int(rng.integers(5, 40))))
        assert_same_regulation(core, ref)


def test_regulate_from_a_kinematic_singularity(panda_log: extjac.FrameTaskMap) -> None:
    """The Panda at its zero configuration: joints 1, 3, 5 and 7 line up (rank J < 6)."""
    x0 = np.zeros(panda_log.n)
    with backend.use("python"):
        assert np.linalg.cond(panda_log.spatial_jacobian(x0)) > 1e12
    target = problems(panda_log, 1, seed=101)[0][1]
    for inverse in regulation_inverses(panda_log):
        core, ref = both(regulate, panda_log, inverse, x0, target, RegulateOptions(limits="ignore"))
        assert ref.status is Status.KINEMATIC_SINGULARITY
        assert_same_regulation(core, ref)


def test_regulate_toward_a_half_turn_is_a_chart_singularity(panda_log: extjac.FrameTaskMap) -> None:
    x0 = panda_log.robot.x_reference
    with backend.use("python"):
        kin = panda_log.kinematics(x0)
    target = np.concatenate([kin.position[0], pin.log3(kin.rotation[0] @ pin.exp3(np.array([0.0, 0.0, np.pi])))])
    for inverse in regulation_inverses(panda_log):
        core, ref = both(regulate, panda_log, inverse, x0, target)
        assert ref.status is Status.CHART_SINGULARITY
        assert_same_regulation(core, ref)
        assert abs(core.orientation_error - ref.orientation_error) <= 1e-9


# ------------------------------------------------------------------------- one_step

def step_by_pieces(task: extjac.FrameTaskMap, inverse: RightInverse, x: np.ndarray, y: np.ndarray,
                   dy: np.ndarray | None, gamma: float) -> tuple[Any, np.ndarray, np.ndarray]:
    """What one_step computes, through value_and_jacobian_one and apply_one."""
    k, J = task.value_and_jacobian_one(x, y)
    e = k - y
    return inverse.apply_one(x, J, -gamma * e if dy is None else dy - gamma * e), J, e


@pytest.mark.parametrize("case", [CASES[i] for i in (0, 2, 6, 9)], ids=[CASE_IDS[i] for i in (0, 2, 6, 9)])
def test_one_step_equals_the_pieces(robots: dict[str, extjac.Robot], case: tuple[str, str | None, str]) -> None:
    task = task_of(robots, case)
    X = configurations(task.robot, case[0], 10, seed=111)
    rng = np.random.default_rng(112)
    for inverse in inverses_for(task, seed=9)[::2]:  # pinv, pinv cond_max 10, degree 2 and 3 (cond_max 1e8)
        for x in X:
            with backend.use("python"):
                y = task.value(x + rng.normal(0.0, 0.05, size=task.n))
            dy = rng.normal(size=task.m)
            for args in ((None, 1.0), (dy, 0.7)):
                whole = both(one_step, task, inverse, x, y, *args)
                parts = both(step_by_pieces, task, inverse, x, y, *args)
                for (step, J, e), (step_p, J_p, e_p) in zip(whole, parts, strict=True):
                    assert_close(J, J_p, what="J")
                    assert_close(e, e_p, what="e")
                    assert_close(step.dx, step_p.dx, atol=1e-12 * max(1.0, float(np.linalg.norm(step_p.dx))))
                    assert step.condition == pytest.approx(step_p.condition, rel=1e-12)
                    assert step.sign == step_p.sign
                (step_c, J_c, e_c), (step_p, J_p, e_p) = whole
                assert_close(J_c, J_p, what="J core vs python")
                assert_close(e_c, e_p, what="e core vs python")
                kappa = exact_condition(inverse, x, J_p)
                tol = max(1e-12, SOLVE_C * EPS * kappa) * float(np.linalg.norm(step_p.dx))
                assert float(np.linalg.norm(step_c.dx - step_p.dx)) <= tol
                assert step_c.sign == step_p.sign


# ------------------------------------------------------------------ threads, deadlines, caches
def test_python_threads_sharing_a_task_get_the_serial_answers(panda_robot):
    """The core's objects keep buffers between calls: calls from several Python threads
    are serialised inside the core, so each answer is the one a single thread gets."""
    import threading

    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "log")
    inverse = PseudoInverse()
    rng = np.random.default_rng(7)
    goals = panda_robot.x_reference + rng.uniform(-0.5, 0.5, (60, 7))
    X0, Y = goals + rng.uniform(-0.3, 0.3, goals.shape), task.value(goals)
    serial = [regulate(task, inverse, X0[i], Y[i]).x for i in range(60)]
    batch = regulate_many(task, inverse, X0, Y, threads=2).x
    found: dict[tuple[int, int], np.ndarray] = {}

    def work(worker: int) -> None:
        for i in range(60):
            found[(worker, i)] = regulate(task, inverse, X0[i], Y[i]).x if worker % 2 else \
                regulate_many(task, inverse, X0[i:i + 1], Y[i:i + 1], threads=2).x[0]

    threads = [threading.Thread(target=work, args=(w,)) for w in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert np.array_equal(batch, serial)
    assert all(np.array_equal(x, serial[i]) for (_, i), x in found.items()) and len(found) == 240


def test_the_deadline_is_the_callers_own(panda_robot):
    """A deadline in force in one thread does not stop the core's work for another."""
    import threading
    import time

    from extjac._deadline import deadline
    from extjac.augmenters.geometric import GeometricAugmenter
    from extjac.errors import OutOfTime

    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "log")
    geo = GeometricAugmenter(task, panda_robot.x_reference, settings=GeometricSettings(dh="sensitivity", steps=20_000))
    x = panda_robot.x_reference + 0.1
    inside = threading.Event()
    result: dict[str, object] = {}

    def expired() -> None:
        with deadline(time.monotonic() - 1.0):
            inside.set()
            try:
                geo.differential_one(x)
            except OutOfTime:
                result["expired"] = "OutOfTime"
            time.sleep(0.2)

    t = threading.Thread(target=expired)
    t.start()
    inside.wait()
    free = GeometricAugmenter(task, panda_robot.x_reference, settings=GeometricSettings(dh="sensitivity"))
    result["free"] = free.differential_one(x)
    t.join()
    assert result["expired"] == "OutOfTime" and np.all(np.isfinite(result["free"]))


def test_a_changed_parameter_rebuilds_the_core_object(panda_robot):
    """The core copies what it needs; a caller changing a chart's tolerance (a new task
    map: the map is frozen), a design's steps or a map's coefficients gets the same
    answer as the reference, not a stale one."""
    from dataclasses import FrozenInstanceError

    from extjac.augmenters.geometric import GeometricAugmenter
    from extjac.augmenters.polynomial import PolynomialAugmenter
    from extjac.charts import EulerChart

    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    x = np.array([0.8, 2.356194, 1.570796, 0.0, 0.0, 0.523599, 1.570796])
    y = task.value(x + 0.05)
    task.value_and_jacobian_one(x, y)  # regular with the default tolerance
    strict = EulerChart("zxz", singular_tol=10.0)  # every rotation is "singular"
    with pytest.raises(FrozenInstanceError):
        task.chart = strict
    task = extjac.FrameTaskMap(task.robot, "tool", strict)
    for which in ("core", "python"):
        with backend.use(which), pytest.raises(ChartError):
            task.value_and_jacobian_one(x, y)
    geo = GeometricAugmenter(extjac.FrameTaskMap(panda_robot, "panda_hand", "log"), panda_robot.x_reference)
    xp = panda_robot.x_reference + 0.1
    geo.value(xp)
    with pytest.raises(AttributeError, match="frozen"):  # a changed setting is a new design, with its own core twin
        geo.steps = 1
    one_step = geo.with_settings(steps=1)
    with backend.use("python"):
        one_step_h = one_step.value(xp)
    assert np.allclose(one_step.value(xp), one_step_h, rtol=0, atol=1e-12)
    poly = random_polynomial_augmenter(7, 3, seed=2, scale=0.1)
    assert isinstance(poly, PolynomialAugmenter)
    poly.differential_one(xp)
    with pytest.raises(ValueError):
        poly.coefficients[0, 0] = 5.0  # read-only: the cached differentials stay right
    with pytest.raises(AttributeError, match="frozen"):
        poly.coefficients = np.zeros_like(poly.coefficients)
