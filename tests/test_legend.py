"""The animation page's legend (:mod:`extjac.viz.legend`): how each method's run ended.

Real runs: a fitted design and the pseudo-inverse on a 5 cm loop of the Panda's hand
(both complete; the pseudo-inverse drifts a few mrad a loop: not repeatable), and the
pseudo-inverse on a 30 cm loop, which drives the arm into a kinematic singularity."""

from __future__ import annotations

import pytest

import extjac
from extjac.cyclic import RepeatOptions, circle, repeat
from extjac.methods import make_inverse
from extjac.viz.legend import REPEATABLE_DRIFT, legend_html, outcome


@pytest.fixture(scope="module")
def panda_task():
    return extjac.FrameTaskMap(extjac.load_robot("panda", tip="panda_hand"), "panda_hand", "log")


def loop(task, method, radius, **options):
    x0 = task.reference
    return repeat(task, make_inverse(method, task), x0, circle(task, x0, radius, period=2.0), cycles=1,
                  options=RepeatOptions(**options) if options else None)


def test_each_way_a_run_ends_has_its_word(panda_task):
    fitted, pinv = loop(panda_task, "fitted", 0.05), loop(panda_task, "pinv", 0.05)
    assert fitted.status.success and pinv.status.success
    assert outcome(fitted.trajectory, fitted.largest_drift) == "completed"
    assert pinv.largest_drift > REPEATABLE_DRIFT
    assert outcome(pinv.trajectory, pinv.largest_drift) == "not repeatable"
    assert outcome(pinv.trajectory) == "completed"  # a point-to-point run: no drift to judge
    far = loop(panda_task, "pinv", 0.3)
    assert far.status.value == "kinematic_singularity" and outcome(far.trajectory) == "singular"


def test_the_legend_says_how_each_run_ended(panda_task):
    fitted, pinv = loop(panda_task, "fitted", 0.05), loop(panda_task, "pinv", 0.05)
    runs = {"pinv": pinv.trajectory, "fitted": fitted.trajectory}
    page = legend_html(runs, drift={"pinv": pinv.largest_drift, "fitted": fitted.largest_drift})
    assert "pinv (not repeatable): velocity norm" in page and "fitted (completed): velocity norm" in page
