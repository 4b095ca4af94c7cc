"""POLYCRANK's tool frame as a known task (:mod:`extjac.known_tasks`): the defaults and
published values generic code asks for, and the paper's own method ``eq28``."""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from ...inverses import ExtendedJacobian, RightInverse
from ...known_tasks import KnownTask, PublishedValues
from ...task_maps import TaskMap
from .designs import eq28_augmenter
from .omega import codistribution
from .parameters import (
    LEAF_COORDINATE,
    PROBLEMS,
    REDUNDANCY,
    ROBOT_NAME,
    TOOL_FRAME,
    middle_of_d,
    region_d,
    zero_leaf_point,
)
from .published import DELTA_OMEGA_NORM, EQ28_COEFFICIENTS, TABLE1, TABLE1_GAMMA, TABLE1_THETA_MAX

__all__ = ["POLYCRANK_TASK", "eq28_inverse"]

#: Table 1's column of each of extjac's named methods (the printed Eq. 28 is the paper's
#: variational design).
TABLE1_COLUMN = {"pinv": "pinv", "eq28": "variational", "nonoptimal": "nonoptimal", "geometric": "geometric"}


def eq28_inverse(task: TaskMap, options: Any) -> RightInverse:
    """``eq28``: the extended Jacobian of the printed Eq. 28 (``options``: the
    :class:`~extjac.methods.MethodOptions`; its ``cond_max`` is used)."""
    return ExtendedJacobian(eq28_augmenter(), options.cond_max)


def _published() -> PublishedValues:
    norms = {problem: MappingProxyType({method: row[column] for method, column in TABLE1_COLUMN.items()})
             for problem, row in TABLE1.items()}
    return PublishedValues(
        source="Table 1",
        gamma=TABLE1_GAMMA,
        theta_max=TABLE1_THETA_MAX,
        velocity_norms=MappingProxyType(norms),
        delta_omega_norms=MappingProxyType({"geometric": MappingProxyType(dict(DELTA_OMEGA_NORM))}),
        fit_label="Eq. 28",
        fit_degree=2,
        fit_coefficients=MappingProxyType(dict(EQ28_COEFFICIENTS)),
    )


#: The paper's task: POLYCRANK's tool frame, a 6-D task in ZXZ angles (r = 1).
POLYCRANK_TASK = KnownTask(
    name="the paper's POLYCRANK",
    robot=ROBOT_NAME,
    frame=TOOL_FRAME,
    redundancy=REDUNDANCY,
    chart="zxz",
    problems=MappingProxyType(dict(PROBLEMS)),
    default_problem="1",
    region=region_d(),
    region_reason="the paper's region D",
    leaf=(LEAF_COORDINATE,),
    leaf_reason="the paper's x4",
    zero_leaf=zero_leaf_point(),
    geometric_region=middle_of_d(),
    geometric_region_reason=("the middle half of D (over all of D, E(h) is dominated by omega's growth near its "
                             "singular faces, which no smooth h follows)"),
    omega=codistribution,
    omega_name="Eq. 26",
    omega_scope="POLYCRANK's tool frame with a 6-D task and leaf x4 only",
    methods=MappingProxyType({"eq28": eq28_inverse}),
    compare_methods=("pinv", "eq28"),
    target_near_start=False,
    published=_published(),
)
POLYCRANK_TASK.zero_leaf.setflags(write=False)
