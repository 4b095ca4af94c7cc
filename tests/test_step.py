"""One step of the solvers (extjac.solver.step.one_step): the task map, its chart and the
right inverse in one call, dx = J#(x)(dy − γ (k(x) − y)), on either backend."""

from __future__ import annotations

import numpy as np
import pytest

import extjac
from extjac import backend
from extjac import polycrank as pc
from extjac.errors import ChartError
from extjac.inverses import OneStep, PseudoInverse, RightInverse
from extjac.solver.step import one_step

BACKENDS = ["python"] + (["core"] if backend.available() else [])


@pytest.fixture(scope="module")
def task():
    return extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")


@pytest.mark.parametrize("which", BACKENDS)
def test_the_step_solves_the_task_rows(task, which):
    """J dx = dy − γ e (the pseudo-inverse is a right inverse), e = k(x) − y."""
    x, y = np.array(pc.PROBLEM_1.x0), np.array(pc.PROBLEM_1.target)
    dy = np.array([0.1, -0.2, 0.05, 0.0, 0.3, -0.1])
    with backend.use(which):
        step, J, e = one_step(task, PseudoInverse(), x, y, dy, gamma=2.0)
    assert np.allclose(e, task.value(x, reference=y) - y, atol=1e-14)
    assert np.allclose(J, pc.jacobian(x), atol=1e-12)  # Eq. 24's Jacobian, independent of Pinocchio
    assert np.allclose(J @ step.dx, dy - 2.0 * e, atol=1e-12)
    assert step.sign is None and 1 <= step.condition < 1e8


@pytest.mark.parametrize("which", BACKENDS)
def test_no_dy_is_a_regulation_step(task, which):
    x, y = np.array(pc.PROBLEM_1.x0), np.array(pc.PROBLEM_1.target)
    with backend.use(which):
        plain = one_step(task, PseudoInverse(), x, y)[0].dx
        zero = one_step(task, PseudoInverse(), x, y, np.zeros(6))[0].dx
    assert np.array_equal(plain, zero)


@pytest.mark.parametrize("which", BACKENDS)
def test_a_singular_chart_is_a_chart_error(task, which):
    x = np.array(pc.PROBLEM_1.x0)
    x[5] = 0.0  # ZXZ: β = x6 = 0 is its gimbal lock
    with backend.use(which), pytest.raises(ChartError, match="gimbal lock"):
        one_step(task, PseudoInverse(), x, np.array(pc.PROBLEM_1.target))


class _Failing(RightInverse):
    """An inverse of the user's own whose LAPACK call fails."""

    name = "failing"

    def apply(self, x, J, v):
        raise np.linalg.LinAlgError("Singular matrix")

    def matrix(self, x, J):
        raise np.linalg.LinAlgError("Singular matrix")

    def condition(self, x, J):
        return np.inf

    def apply_one(self, x, J, v):
        raise np.linalg.LinAlgError("Singular matrix")


def test_an_inverse_that_raises_linalgerror_is_no_step(task):
    """Not a crash: an infinite condition and a NaN dx, which the solvers read as a singularity."""
    x, y = np.array(pc.PROBLEM_1.x0), np.array(pc.PROBLEM_1.target)
    step, _, _ = one_step(task, _Failing(), x, y)
    assert isinstance(step, OneStep) and step.condition == np.inf and np.all(np.isnan(step.dx))
