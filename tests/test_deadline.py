"""The wall-clock deadline long loops honour (``extjac._deadline``)."""

from __future__ import annotations

import time

import pytest

from extjac._deadline import check_deadline, deadline
from extjac.errors import OutOfTime


def test_only_a_passed_deadline_stops_a_loop_and_only_inside_its_block():
    check_deadline("a loop")  # no deadline set: never
    with deadline(time.monotonic() + 3600):
        check_deadline("a loop")
        with deadline(time.monotonic() - 1), pytest.raises(OutOfTime, match="a loop passed its deadline"):
            check_deadline("a loop")
        check_deadline("a loop")  # the outer deadline is back
    check_deadline("a loop")
