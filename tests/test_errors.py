"""The error hierarchy: one base class, messages and attributes that carry context."""

from __future__ import annotations

import numpy as np
import pytest

import extjac
from extjac import errors
from extjac._validation import as_points


def test_every_error_derives_from_the_base():
    for name in errors.__all__:
        cls = getattr(errors, name)
        if name.endswith("Warning"):
            assert issubclass(cls, UserWarning)
        else:
            assert issubclass(cls, errors.ExtjacError)


def test_every_error_is_public_in_its_module_and_the_root_at_the_top():
    """``except extjac.ExtjacError`` catches them all; each has its name in ``extjac.errors``."""
    assert extjac.ExtjacError is errors.ExtjacError and "ExtjacError" in extjac.__all__
    classes = {name for name, value in vars(errors).items() if isinstance(value, type) and not name.startswith("_")
               and issubclass(value, (errors.ExtjacError, errors.ExtjacWarning))}
    assert classes == {name for name in errors.__all__ if name[0].isupper()}


def test_value_errors_are_also_value_errors():
    # Callers used to catching ValueError keep working.
    assert issubclass(errors.ShapeError, ValueError)
    assert issubclass(errors.ChartError, ValueError)
    assert issubclass(errors.UnknownFrameError, LookupError)


def test_context_attributes():
    e = errors.ShapeError("x0", "7 values", (6,))
    assert (e.name, e.expected, e.got) == ("x0", "7 values", (6,))
    assert str(e) == "x0: expected 7 values, got 6"
    u = errors.URDFError("/a/b.urdf", "multi\n  line   reason")
    assert str(u) == "cannot load URDF /a/b.urdf: multi line reason" and u.path == "/a/b.urdf"
    f = errors.UnknownFrameError("f", [f"frame{i}" for i in range(50)], "r")
    assert "(10 more)" in str(f) and len(f.frames) == 50


def test_as_points():
    pts, single = as_points([1, 2, 3], 3)
    assert single and pts.shape == (1, 3)
    pts, single = as_points(np.zeros((4, 3)), 3)
    assert not single and pts.shape == (4, 3)
    with pytest.raises(errors.ShapeError, match="q: expected 3 values, got 2"):
        as_points([1, 2], 3, "q")
    with pytest.raises(errors.InvalidValueError, match=r"x: all values must be finite, got inf at index \(1, 2\)"):
        as_points(np.array([[0, 0, 0], [0, 0, np.inf]]), 3)
    with pytest.raises(errors.InvalidValueError, match="expected numbers"):
        as_points(["a", "b", "c"], 3)


def test_public_api_exports():
    for name in extjac.__all__:
        assert hasattr(extjac, name)


def test_unknown_robot_suggests_and_points_to_the_list():
    e = errors.UnknownRobotError("xarm", ["panda", "ur5"], ["xarm7"])
    assert (e.spec, e.known, e.close) == ("xarm", ["panda", "ur5"], ["xarm7"])
    assert str(e).startswith("unknown robot 'xarm': did you mean 'xarm7'? expected 'polycrank'")
    assert "(e.g. panda, ur5; `extjac robots` lists them all)" in str(e)
    two = errors.UnknownRobotError("ur", ["panda"], ["ur5", "ur3"])
    assert "did you mean 'ur5' or 'ur3'?" in str(two)
    assert "did you mean" not in str(errors.UnknownRobotError("zzz", ["panda"]))
