r"""The two implementations agree: the compiled core and the Python reference, on
POLYCRANK, the Panda and a random serial chain.

For each robot, at seeded configurations: the task map's value and Jacobian, both
right inverses' step and condition number, one step of the solvers and a regulation
run, each once under ``backend.use("core")`` and once under ``backend.use("python")``.

Tolerance: 1e-12 relative, norm-wise, ``‖a − b‖∞ ≤ 1e-12 ‖b‖∞ + FLOOR``. The kinematics
are Pinocchio's C++ on both paths and the charts closed forms in double, so only
round-off separates them. The solves are both backward stable, with forward errors
below 64 ε κ (κ the condition number of the inverted matrix): only configurations
with κ ≤ :data:`KAPPA_MAX` are compared, where that bound is under 1e-12. Their
conditions are compared with ``cond_max`` = :data:`COND_MAX`, under the core's
screen of 3000, so that the core reports its exact 2-norm condition number too (far
below its screen it reports κ₁, which says only "far from singular").

FLOOR = 1e-14 is the absolute part: a quantity whose exact value is 0 (a position on
an axis, a Jacobian column of a joint that does not move an angle, a converged task
error) comes out of either path as round-off, of order ε times the robot's size in m
(below 1e-15 for these arms, under 2 m), compounded over a few dozen operations;
relative to itself it would not compare.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import extjac
from extjac import backend
from extjac.augmenters.polynomial import random_polynomial_augmenter
from extjac.inverses import ExtendedJacobian, PseudoInverse, RightInverse
from extjac.regulation import RegulateOptions, regulate
from extjac.solver.step import one_step
from extjac.status import Status
from helpers import regular_polycrank_configurations, require_core_or_skip_module

require_core_or_skip_module()

RTOL = 1e-12
FLOOR = 1e-14
#: 64 ε κ ≤ 64 · 2.2e-16 · 50 = 7e-13 < RTOL: the solves' forward errors stay under the tolerance.
KAPPA_MAX = 50.0
#: Below the core's screen (3000): every condition number the core reports is the 2-norm one.
COND_MAX = 1e3
N_POINTS = 40


def both(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[Any, Any]:
    """fn(*args, **kwargs) through the core, then through the Python reference."""
    with backend.use("core"):
        core = fn(*args, **kwargs)
    with backend.use("python"):
        reference = fn(*args, **kwargs)
    return core, reference


def assert_agree(core: Any, reference: Any, what: str) -> None:
    a, b = np.asarray(core, dtype=float), np.asarray(reference, dtype=float)
    assert a.shape == b.shape, what
    err, scale = float(np.max(np.abs(a - b))), float(np.max(np.abs(b)))
    assert err <= RTOL * scale + FLOOR, f"{what}: |core - python| = {err:.3e}, |python| = {scale:.3e}"


def random_chain_urdf(path: Path, n: int, seed: int) -> Path:
    """A serial chain of n joints with seeded random axes, link offsets and orientations,
    one of them prismatic, and a ``tool`` frame past the last."""
    rng = np.random.default_rng(seed)
    parts = ['<robot name="random_chain">', '  <link name="base"/>']
    parent = "base"
    for i in range(1, n + 1):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        xyz, rpy = rng.uniform(-0.15, 0.15, 3) + [0.0, 0.0, 0.1], rng.uniform(-np.pi, np.pi, 3)
        kind, (lower, upper) = ("prismatic", (-0.2, 0.2)) if i == 4 else ("revolute", (-2.5, 2.5))
        parts.append(f'  <link name="link{i}"/>')
        parts.append(
            f'  <joint name="j{i}" type="{kind}"><parent link="{parent}"/><child link="link{i}"/>'
            f'<origin xyz="{" ".join(map(str, xyz))}" rpy="{" ".join(map(str, rpy))}"/>'
            f'<axis xyz="{" ".join(map(str, axis))}"/>'
            f'<limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/></joint>'
        )
        parent = f"link{i}"
    parts += ['  <link name="tool"/>', f'  <joint name="tool_joint" type="fixed"><parent link="{parent}"/>'
              '<child link="tool"/><origin xyz="0 0 0.05" rpy="0 0 0"/></joint>', "</robot>"]
    path.write_text("\n".join(parts) + "\n")
    return path


@pytest.fixture(scope="module")
def tasks(polycrank_robot: extjac.Robot, panda_robot: extjac.Robot,
          tmp_path_factory: pytest.TempPathFactory) -> dict[str, extjac.FrameTaskMap]:
    chain = extjac.load_robot(str(random_chain_urdf(tmp_path_factory.mktemp("chain") / "chain.urdf", 8, seed=5)))
    out = {
        "polycrank": extjac.FrameTaskMap(polycrank_robot, "tool", "zxz"),
        "panda": extjac.FrameTaskMap(panda_robot, "panda_hand", "log"),
        "chain": extjac.FrameTaskMap(chain, "tool", "zyx"),
    }
    with backend.use("core"):
        assert all(task.core_task() is not None for task in out.values()), "nothing would be compared"
    return out


ROBOTS = ["polycrank", "panda", "chain"]


def configurations(task: extjac.FrameTaskMap, name: str, count: int, seed: int) -> np.ndarray:
    """Seeded configurations: POLYCRANK's away from its singularities and the ZXZ lock,
    else uniform within 0.3 of the reference configuration (inside the limits)."""
    if name == "polycrank":
        return regular_polycrank_configurations(count, seed)
    rng = np.random.default_rng(seed)
    return task.joint_limits.clamp(task.reference + rng.uniform(-0.3, 0.3, size=(count, task.n)))


def inverses(task: extjac.FrameTaskMap) -> list[RightInverse]:
    augmenter = random_polynomial_augmenter(task.n, 2, seed=3, scale=0.5, r=task.redundancy)
    out: list[RightInverse] = [PseudoInverse(COND_MAX), PseudoInverse(COND_MAX, damping=0.1),
                               ExtendedJacobian(augmenter, COND_MAX)]
    with backend.use("core"):
        assert all(inverse.core_inverse() is not None for inverse in out), "nothing would be compared"
    return out


def inverted(inverse: RightInverse, x: np.ndarray, J: np.ndarray) -> np.ndarray:
    """The matrix whose condition number bounds the solve's forward error (numpy's, independent of both)."""
    if isinstance(inverse, ExtendedJacobian):
        return np.vstack([J, inverse.augmenter.differential(x)])
    assert isinstance(inverse, PseudoInverse)
    return J if inverse.damping == 0 else J @ J.T + inverse.damping**2 * np.eye(J.shape[0])


@pytest.mark.parametrize("name", ROBOTS)
def test_the_task_map_agrees(tasks: dict[str, extjac.FrameTaskMap], name: str) -> None:
    task = tasks[name]
    rng = np.random.default_rng(1)
    for x in configurations(task, name, N_POINTS, seed=2):
        (kc, Jc), (kp, Jp) = both(task.value_and_jacobian_one, x)
        assert_agree(kc, kp, "k")
        assert_agree(Jc, Jp, "J")
        reference = kp + rng.normal(0.0, 0.05, size=task.m)
        (kc, Jc), (kp, Jp) = both(task.value_and_jacobian_one, x, reference)
        assert_agree(kc, kp, "k on a reference's branch")
        assert_agree(Jc, Jp, "J on a reference's branch")


@pytest.mark.parametrize("name", ROBOTS)
def test_the_inverses_agree(tasks: dict[str, extjac.FrameTaskMap], name: str) -> None:
    task = tasks[name]
    rng = np.random.default_rng(3)
    compared = 0
    for x in configurations(task, name, N_POINTS, seed=4):
        with backend.use("python"):
            _, J = task.value_and_jacobian_one(x)
        v = rng.normal(size=task.m)
        for inverse in inverses(task):
            if np.linalg.cond(inverted(inverse, x, J)) > KAPPA_MAX:
                continue
            compared += 1
            (dxc, cc, sc), (dxp, cp, sp) = both(inverse.apply_one, x, J, v)
            assert_agree(dxc, dxp, f"{inverse.name}: dx")
            assert_agree(cc, cp, f"{inverse.name}: condition")
            assert sc == sp
    assert compared >= N_POINTS, compared  # most configurations are compared, not skipped


@pytest.mark.parametrize("name", ROBOTS)
def test_a_step_and_a_regulation_agree(tasks: dict[str, extjac.FrameTaskMap], name: str) -> None:
    task = tasks[name]
    rng = np.random.default_rng(5)
    converged = 0
    for x0 in configurations(task, name, 10, seed=6):
        with backend.use("python"):  # a target in Newton's reach: runs far from it wander and amplify round-off
            target = task.value(x0 + rng.uniform(-0.2, 0.2, size=task.n))
        for inverse in inverses(task)[::2]:  # the pseudo-inverse and the extended Jacobian
            (step_c, J_c, e_c), (step_p, J_p, e_p) = both(one_step, task, inverse, x0, target, rng.normal(size=task.m))
            assert_agree(J_c, J_p, "J of the step")
            assert_agree(e_c, e_p, "task error of the step")
            if np.linalg.cond(inverted(inverse, x0, J_p)) <= KAPPA_MAX:
                assert_agree(step_c.dx, step_p.dx, "dx of the step")
            core, ref = both(regulate, task, inverse, x0, target, RegulateOptions(limits="ignore"))
            assert core.status is ref.status and core.iterations == ref.iterations
            if ref.status is Status.CONVERGED:
                converged += 1
                assert_agree(core.x, ref.x, "x where the regulation ends")
    assert converged >= 10, converged
