"""Shared fixtures: real robots loaded once per test session."""

from __future__ import annotations

import pytest

import extjac
from helpers import PANDA_FINGERS


@pytest.fixture(scope="session")
def polycrank_robot():
    return extjac.load_robot("polycrank")


@pytest.fixture(scope="session")
def polycrank_task(polycrank_robot):
    return extjac.FrameTaskMap(polycrank_robot, "tool", "zxz")


@pytest.fixture(scope="session")
def panda_robot():
    return extjac.load_robot("panda", lock_joints=PANDA_FINGERS)


@pytest.fixture(scope="session")
def problem1_trajectories(polycrank_task):
    """Problem 1 solved with the pseudo-inverse and the printed Eq. 28 (201 samples)."""
    from extjac import polycrank as pc
    from extjac.inverses import ExtendedJacobian, PseudoInverse
    from extjac.solver import SolveOptions, solve

    p = pc.PROBLEM_1
    return {
        "pinv": solve(polycrank_task, PseudoInverse(), p.x0, p.target, SolveOptions(n_samples=201)),
        "eq28": solve(polycrank_task, ExtendedJacobian(pc.eq28_augmenter()), p.x0, p.target,
                      SolveOptions(n_samples=201)),
    }
