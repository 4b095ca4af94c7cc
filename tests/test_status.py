"""The one status vocabulary and the singularity record (status.py)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from extjac import Status
from extjac.errors import SingularityError
from extjac.status import LimitClamp, Singularity, TrackingCheck


def test_a_status_is_its_value_everywhere():
    assert Status.CONVERGED == "converged" and f"{Status.MAX_STEPS}" == "max_steps"
    assert str(Status.OUTSIDE_LIMITS) == "outside_limits" and f"{Status.TIMEOUT:<9s}|" == "timeout  |"
    assert json.dumps({"s": Status.COMPLETED}) == '{"s": "completed"}'
    assert Status("kinematic_singularity") is Status.KINEMATIC_SINGULARITY


def test_only_completed_and_converged_are_success():
    assert {s for s in Status if s.success} == {Status.COMPLETED, Status.CONVERGED}


@pytest.mark.parametrize("kind", ["kinematic", "algorithmic", "chart"])
def test_each_singularity_kind_has_its_status(kind):
    s = Singularity(kind, 1e9, [0.1, 0.2], 1e8, 2.5)
    assert s.status == f"{kind}_singularity" and Status.of_singularity(kind) is s.status


def test_the_record_is_frozen_and_says_where():
    x = np.array([0.5, -1.0])
    s = Singularity("algorithmic", 3.2e9, x, 1e8, theta=1.25)
    x[0] = 9.0  # the record keeps its own copy
    assert s.x.tolist() == [0.5, -1.0] and not s.x.flags.writeable
    assert str(s) == ("algorithmic singularity at x = [0.5, -1.0] (theta = 1.25): condition number of the "
                      "extended Jacobian [J; Dh] is 3.2e+09, above the limit 1e+08")
    assert s.to_dict() == {"theta": 1.25, "x": [0.5, -1.0], "condition": 3.2e9, "kind": "algorithmic"}


def test_the_error_carries_the_record():
    s = Singularity("kinematic", np.inf, [0.0], 1e8)
    err = SingularityError(s)
    assert err.singularity is s and err.kind == "kinematic" and err.theta is None and str(err) == str(s)
    assert "condition number of J is inf" in str(err)


def test_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="singularity kind must be one of"):
        Singularity("gimbal", 1.0, [0.0], 1.0)


def test_not_tracking_and_clamped_ran_to_the_end_but_are_no_success():
    for status in (Status.NOT_TRACKING, Status.CLAMPED):
        assert not status.success and not status.stopped_early
    assert Status("not_tracking") is Status.NOT_TRACKING and f"{Status.CLAMPED}" == "clamped"


def test_the_tracking_and_clamp_records_say_where():
    check = TrackingCheck(1e-3, 0.03, 0.0, 0, 2e-4, 1.5, 15, 4, 0.0)
    assert not check.within and check.to_dict()["max_position_error"] == 0.03
    assert str(check) == ("the tracking error reaches 0.03 m at theta = 0 (sample 0) and 0.0002 rad at theta = 1.5 "
                          "(sample 15): above the tolerance 0.001 at 4 samples, first at theta = 0")
    assert TrackingCheck(1e-3, 1e-9, 0.0, 0, 0.0, 0.0, 0, 0, None).within
    clamp = LimitClamp("panda_joint1", 0, 0.75, 2.8973, 3)
    assert str(clamp) == ("joint 'panda_joint1' was held at its limit 2.8973 from theta = 0.75 (clamping engaged at 3 "
                          "checkpoints)")
    assert clamp.to_dict() == {"joint": "panda_joint1", "coordinate": 0, "theta": 0.75, "bound": 2.8973, "held": 3}
