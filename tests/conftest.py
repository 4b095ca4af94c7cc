"""Shared fixtures: real robots loaded once per test session."""

from __future__ import annotations

import numpy as np
import pytest

import extjac

PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")


@pytest.fixture(scope="session")
def polycrank_robot():
    return extjac.load_robot("polycrank")


@pytest.fixture(scope="session")
def polycrank_task(polycrank_robot):
    return extjac.FrameTaskMap(polycrank_robot, "tool", "zxz")


@pytest.fixture(scope="session")
def panda_robot():
    return extjac.load_robot("panda", lock_joints=PANDA_FINGERS)
