r"""POLYCRANK's parameters and the data of Section 5: link lengths, the joint map x = T q,
Problems 1 and 2, the region D (Section 5.2) and the zero-leaf (Section 5.1).

Coordinates: ``x`` are the paper's absolute joint angles (rad). A serial chain with
relative joint angles ``q`` realises Eq. 24 with ``x = T q`` (:data:`T`), where
x1 = q1, x2 = q1+q2, x3 = q1+q2+q3, x4 = q4, x5 = q4+q5, x6 = q4+q5+q6, x7 = q7.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...known_tasks import Problem
from ...quadrature import Region

__all__ = [
    "L1", "L2", "L3", "L4", "L5", "L6", "LEAF_COORDINATE", "N_JOINTS", "PROBLEMS", "PROBLEM_1", "PROBLEM_2",
    "REDUNDANCY", "REGION_D_LOWER", "REGION_D_UPPER", "ROBOT_NAME", "TASK_DIM", "TOOL_FRAME", "ZERO_LEAF_A",
    "ZERO_LEAF_B", "ZERO_LEAF_C", "T", "middle_of_d", "region_d", "zero_leaf_point",
]

#: Link lengths of Section 5 (m).
L1 = 0.2975
L2 = 0.18
L3 = 1.552
L4 = 0.16
L5 = 0.16
L6 = 0.2562

#: Number of joints, task dimension and redundancy.
N_JOINTS = 7
TASK_DIM = 6
REDUNDANCY = 1

#: The robot's name, as ``load_robot`` gives it.
ROBOT_NAME = "polycrank"

#: Name of the tool frame in ``polycrank.urdf``.
TOOL_FRAME = "tool"

#: The joint-coordinate map x = T q from the URDF's relative angles to the paper's
#: absolute angles: block lower-triangular of ones over (q1, q2, q3), (q4, q5, q6), (q7).
T = np.zeros((7, 7))
for _block in ((0, 1, 2), (3, 4, 5), (6,)):
    for _i in _block:
        for _j in _block:
            if _j <= _i:
                T[_i, _j] = 1.0
T.setflags(write=False)

def _frozen(values: ArrayLike) -> np.ndarray:
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


_PI = np.pi
PROBLEM_1 = Problem(
    "1",
    _frozen([0.8, 3 * _PI / 4, _PI / 2, 0.1, 2 * _PI / 3, _PI / 6, _PI / 2]),
    _frozen([0.30, 0.51, 1.60, _PI / 2, _PI / 2, _PI / 2]),
)
PROBLEM_2 = Problem(
    "2",
    _frozen([1.0, _PI, _PI, _PI / 6, 2.0, _PI / 4, _PI / 3]),
    _frozen([-0.38, 0.56, 1.54, _PI, _PI / 3, _PI / 2]),
)
PROBLEMS = {"1": PROBLEM_1, "2": PROBLEM_2}

#: The box D of Section 5.2, over which the variational design integrates (rad).
REGION_D_LOWER = _frozen([1e-3, _PI / 2 + 1e-3, 0.0, 1e-3, _PI / 2 + 1e-3, 1e-3, 0.0])
REGION_D_UPPER = _frozen([_PI / 2, _PI, _PI, _PI / 2, _PI - 1e-3, _PI / 2, _PI])

#: Zero-leaf parameters of the geometric design (Section 5.1): a = π/4, b = c = 3π/4.
ZERO_LEAF_A = _PI / 4
ZERO_LEAF_B = 3 * _PI / 4
ZERO_LEAF_C = 3 * _PI / 4
#: The leaf coordinate z = x4, as a 0-based index.
LEAF_COORDINATE = 3


def zero_leaf_point(a: float = ZERO_LEAF_A, b: float = ZERO_LEAF_B, c: float = ZERO_LEAF_C) -> np.ndarray:
    """The point (a, b, 0, 0, c, 0, 0) of the zero-leaf; its x4 entry is irrelevant."""
    return np.array([a, b, 0.0, 0.0, c, 0.0, 0.0])


def region_d() -> Region:
    """The region D of Section 5.2 as a :class:`~extjac.quadrature.Region`."""
    return Region(REGION_D_LOWER, REGION_D_UPPER)


def middle_of_d() -> Region:
    """The middle half of D in every coordinate (where the geometric design is compared)."""
    D = region_d()
    return Region(D.lower + 0.25 * D.widths, D.upper - 0.25 * D.widths)
