"""The fit's plan from Python (no command line): the region, ω and its leaf, the rule,
each with why, on POLYCRANK (the known task) and on robots the library knows nothing of."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.augmenters import FitPlan, PlanOptions, plan_fit
from extjac.augmenters.fit_plan import DEFAULT_HALF_WIDTH, Decision
from extjac.errors import InvalidValueError, RegionError
from extjac.quadrature import Region
from helpers import PANDA_FINGERS

Z1_OLD_REFERENCE = (0.0, 0.2618, -0.2618, 0.0, 0.0, 0.0, -0.2)  # 0.37 rad from its straight posture


@pytest.fixture(scope="module")
def panda_hand_task():
    return extjac.FrameTaskMap(extjac.load_robot("panda", lock_joints=PANDA_FINGERS), "panda_hand", "log")


def test_polycrank_defaults_are_the_papers(polycrank_task):
    plan = plan_fit(polycrank_task)
    assert isinstance(plan, FitPlan)
    np.testing.assert_array_equal(plan.region.lower, pc.REGION_D_LOWER)
    np.testing.assert_array_equal(plan.region.upper, pc.REGION_D_UPPER)
    assert plan.region_why == Decision(False, "the paper's region D")
    assert plan.closed and plan.omega_name == "Eq. 26 (closed form)" and plan.codistribution.leaf == (3,)
    assert plan.leaf_why == Decision(False, "the paper's x4 (Eq. 26 in closed form)")
    assert plan.center is None and plan.half_width is None and plan.tried == ()
    assert plan.degree == 2 and plan.rule is not None and plan.rule.name == "graded"
    assert plan.rule_why is not None and plan.rule_why.reason.startswith("the default: ")
    assert plan.published is not None and plan.published.fit_coefficients["x5"] == pc.EQ28_COEFFICIENTS["x5"]
    x = np.array(pc.PROBLEM_1.x0)
    np.testing.assert_allclose(plan.codistribution.value(x[None])[0, 0], pc.omega(x), rtol=1e-14, atol=0)
    assert plan.choices() == {
        "region": "the paper's region D",
        "leaf": {"leaf": [4], "reason": "the paper's x4 (Eq. 26 in closed form)"},
        "rule": {"rule": "graded", "reason": plan.rule_why.reason},
    }


def test_the_plan_is_frozen(polycrank_task):
    plan = plan_fit(polycrank_task)
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.region = pc.middle_of_d()  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        PlanOptions().half_width = 0.1  # type: ignore[misc]


def test_omega_from_the_task_keeps_the_papers_leaf(polycrank_task):
    plan = plan_fit(polycrank_task, PlanOptions(omega="task"))
    assert not plan.closed and plan.omega_name == "from the task Jacobian"
    assert plan.codistribution.leaf == (3,) and plan.leaf_why == Decision(False, "the paper's x4")
    assert plan.published is None  # not the published fit: omega is not Eq. 26's closed form


def test_the_published_fit_only_at_its_degree_and_region(polycrank_task):
    assert plan_fit(polycrank_task, PlanOptions(degree=3)).published is None
    given = plan_fit(polycrank_task, PlanOptions(region=pc.middle_of_d()))
    assert given.region_why == Decision(True, "") and given.published is None
    assert given.choices(lambda name: f"--{name}")["region"] == "--region"


def test_a_geometric_design_on_the_papers_task_plans_the_middle_of_d(polycrank_task):
    plan = plan_fit(polycrank_task, PlanOptions(design="geometric"))
    middle = pc.middle_of_d()
    np.testing.assert_array_equal(plan.region.lower, middle.lower)
    np.testing.assert_array_equal(plan.region.upper, middle.upper)
    assert "middle half of D" in plan.region_why.reason and plan.rule is None and plan.degree is None


def test_closed_form_omega_where_none_is_known_says_where_it_is(polycrank_task, panda_hand_task):
    for task, options in ((polycrank_task, PlanOptions(omega="closed-form", leaf=(2,))),
                          (panda_hand_task, PlanOptions(omega="closed-form"))):
        with pytest.raises(InvalidValueError, match="Eq. 26: POLYCRANK's tool frame with a 6-D task and leaf x4"):
            plan_fit(task, options)


def test_options_are_checked():
    with pytest.raises(InvalidValueError, match="omega must be one of auto, closed-form, task, got 'eq26'"):
        PlanOptions(omega="eq26")
    with pytest.raises(InvalidValueError, match="design must be one of variational, geometric"):
        PlanOptions(design="polynomial")
    assert PlanOptions(center=np.zeros(2), leaf=3) == PlanOptions(center=(0.0, 0.0), leaf=(3,))


def test_a_region_or_centre_of_the_wrong_size_is_refused(polycrank_task):
    with pytest.raises(InvalidValueError, match="region: expected 7 intervals lo,hi"):
        plan_fit(polycrank_task, PlanOptions(region=Region([0, 0], [1, 1])))
    with pytest.raises(InvalidValueError, match="center: expected 7 values, got 3"):
        plan_fit(polycrank_task, PlanOptions(center=(0.5, 0.5, 0.5)))


def test_panda_plans_a_box_around_its_reference(panda_hand_task):
    task = panda_hand_task
    plan = plan_fit(task, PlanOptions(rule="sobol", points=1024))
    np.testing.assert_array_equal(plan.center, task.reference)
    assert plan.center_why is not None and plan.center_why.reason.startswith("the task's reference configuration: ")
    assert plan.half_width in [DEFAULT_HALF_WIDTH / 2**k for k in range(4)]
    assert plan.half_width_why is not None and not plan.half_width_why.given
    assert len(plan.tried) == round(np.log2(DEFAULT_HALF_WIDTH / plan.half_width))
    limits = task.joint_limits
    expected = Region.around(task.reference, plan.half_width, limits.lower, limits.upper)
    np.testing.assert_array_equal(plan.region.lower, expected.lower)
    np.testing.assert_array_equal(plan.region.upper, expected.upper)
    assert not plan.closed and plan.leaf_choice is not None and plan.codistribution.leaf == plan.leaf_choice.leaf
    assert plan.rule is not None and plan.rule.name == "sobol" and plan.rule_why == Decision(True, "")
    choices = plan.choices(lambda name: "--" + name.replace("_", "-"))
    assert choices["rule"]["reason"] == "--rule" and choices["center"]["x"] == task.reference.tolist()
    assert plan.published is None


def test_a_given_half_width_is_not_halved(panda_hand_task):
    plan = plan_fit(panda_hand_task, PlanOptions(half_width=0.125, rule="sobol", points=1024))
    assert plan.half_width == 0.125 and plan.half_width_why == Decision(True, "") and plan.tried == ()


def test_the_halvings_are_kept_with_each_refusal():
    """Z1 centred 0.37 rad from its straight posture: at 0.5 rad every leaf choice meets a
    singular set; the reason quotes the best choice's refusal, not the others'."""
    task = extjac.FrameTaskMap(extjac.load_robot("z1"), None, "log")
    plan = plan_fit(task, PlanOptions(center=Z1_OLD_REFERENCE, rule="sobol", points=1024))
    assert plan.half_width == 0.25 and [t.half_width for t in plan.tried] == [0.5]
    (tried,) = plan.tried
    assert "singular configuration of omega" in tried.reason and tried.reason.startswith(tried.first)
    assert "other leaf choices tried" not in tried.first
    assert plan.half_width_why is not None
    assert plan.half_width_why.reason == (f"the default 0.5 rad halved 1 time(s): the larger boxes were not regular "
                                          f"(at 0.5 rad: {tried.first})")
    assert plan.choices()["half_width"]["tried"] == [{"half_width": 0.5, "reason": tried.reason}]


def test_no_regular_box_names_the_half_widths_tried(polycrank_task):
    """POLYCRANK centred on a singular configuration (x5 = π): no box around it is regular."""
    center = (0.8, 2.3, 1.5, 0.1, np.pi, 0.5, 1.5)
    with pytest.raises(RegionError, match="not regular at half-widths 0.5, 0.25, 0.125, 0.0625 rad"):
        plan_fit(polycrank_task, PlanOptions(center=center, omega="task", leaf=(3,)))
