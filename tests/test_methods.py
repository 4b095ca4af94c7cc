"""Method names → right inverses."""

from __future__ import annotations

import numpy as np
import pytest

import extjac
from extjac import polycrank as pc
from extjac.augmenters.polynomial import NONOPTIMAL_SEED
from extjac.errors import AugmenterError, InvalidValueError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.methods import MethodOptions, make_inverse


def test_named_methods(polycrank_task):
    assert isinstance(make_inverse("pinv", polycrank_task), PseudoInverse)
    eq28 = make_inverse("eq28", polycrank_task)
    assert isinstance(eq28, ExtendedJacobian) and eq28.name == "eq28"
    non = make_inverse("nonoptimal", polycrank_task)
    assert non.name == "nonoptimal" and non.augmenter.metadata["seed"] == NONOPTIMAL_SEED
    assert make_inverse("nonoptimal", polycrank_task, MethodOptions(seed=3)).augmenter.metadata["seed"] == 3


def test_augmenter_file(polycrank_task, tmp_path):
    path = pc.eq28_augmenter().save(tmp_path / "h.json")
    inv = make_inverse(str(path), polycrank_task, MethodOptions(cond_max=1e6))
    assert inv.augmenter.coefficients_by_name() == pc.EQ28_COEFFICIENTS and inv.cond_max == 1e6


def test_nonoptimal_serves_any_robot(panda_robot):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    inv = make_inverse("nonoptimal", task)
    assert inv.augmenter.r == 4


def test_fitted_is_a_repeatable_design_fitted_when_made(panda_robot):
    """``fitted``: the design extjac fit makes by default, fitted on the spot; two loops of
    a 5 cm circle come back to the start within 1e-9 rad where the pseudo-inverse drifts."""
    from extjac.cyclic import circle, repeat

    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "log")
    inv = make_inverse("fitted", task)
    assert isinstance(inv, ExtendedJacobian) and inv.name == "fitted" and inv.augmenter.r == 1
    x0 = task.reference
    path = circle(task, x0, 0.05, period=2.0)
    fitted, pinv = (repeat(task, i, x0, path, cycles=2) for i in (inv, make_inverse("pinv", task)))
    assert fitted.status.success and max(fitted.drift) <= 1e-9, fitted.drift
    assert pinv.drift[-1] > 1e-4


def test_fitted_needs_a_robots_task():
    from extjac.task_maps import TaskMap

    class Line(TaskMap):
        n, m = 2, 1

        def value(self, x, reference=None):
            return np.atleast_2d(x)[:, :1].reshape(-1) if np.ndim(x) == 2 else np.asarray(x)[:1]

        def jacobian(self, x, reference=None):
            return np.array([[1.0, 0.0]])

    with pytest.raises(InvalidValueError, match="plans its fit on a robot's task"):
        make_inverse("fitted", Line())


def test_unknown_method(polycrank_task):
    with pytest.raises(InvalidValueError, match="unknown method 'pinvv': expected one of pinv, eq28, fitted, "
                                                "nonoptimal"):
        make_inverse("pinvv", polycrank_task)


def test_eq28_is_for_polycrank_only(panda_robot):
    with pytest.raises(AugmenterError, match="made for robot 'polycrank'"):
        make_inverse("eq28", extjac.FrameTaskMap(panda_robot, "panda_hand"))


def test_missing_augmenter_file(polycrank_task, tmp_path):
    with pytest.raises(AugmenterError, match="not found"):
        make_inverse(str(tmp_path / "missing.json"), polycrank_task)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("seed", -1, "seed must be an integer ≥ 0, got -1"),
        ("seed", 2.5, "seed must be an integer ≥ 0, got 2.5"),
        ("seed", True, "seed must be an integer ≥ 0, got True"),
        ("seed", "3", "seed must be an integer ≥ 0, got '3'"),
        ("cond_max", float("nan"), "cond_max must be a finite number > 1"),
        ("cond_max", 0.5, "cond_max must be a finite number > 1"),
        ("leaf", -1, "leaf must be an integer in [0, 10000], got -1"),
        ("leaf", 1.5, "leaf must be an integer in [0, 10000], got 1.5"),
        ("zero_leaf", (0.1, float("inf")), "zero_leaf: all values must be finite, got inf at index 1"),
        ("zero_leaf", (0.1, 1j), "zero_leaf: expected real numbers"),
        ("zero_leaf", 0.5, "zero_leaf must be a sequence of numbers"),
        ("zero_leaf", "0.5", "zero_leaf must be a sequence of numbers"),
        ("dh", "central", "dh must be one of auto, fd, sensitivity, got 'central'"),
        ("steps", 0, "steps must be an integer in [1, 100000], got 0"),
        ("steps", 10**9, "steps must be an integer in [1, 100000], got 1000000000"),
        ("damping", -0.1, "damping must be a finite number in [0.0, 1000000.0], got -0.1"),
        ("damping", 1e200, "damping must be a finite number in [0.0, 1000000.0], got 1e+200"),
        ("damping", float("nan"), "damping must be a finite number in [0.0, 1000000.0], got nan"),
    ],
)
def test_method_options_are_checked_when_made(field, value, message):
    with pytest.raises(InvalidValueError) as err:
        MethodOptions(**{field: value})
    assert message in str(err.value)


def test_method_options_are_normalised():
    import numpy as np

    opts = MethodOptions(seed=np.int64(4), leaf=3.0, zero_leaf=[0.1, 2], steps=np.int32(8), damping=1)
    assert opts == MethodOptions(seed=4, leaf=3, zero_leaf=(0.1, 2.0), steps=8, damping=1.0)
    assert type(opts.seed) is int and opts.leaf == (3,) and type(opts.leaf[0]) is int and type(opts.damping) is float
    assert MethodOptions() == MethodOptions(seed=NONOPTIMAL_SEED)


def test_the_damping_of_pinv_comes_from_the_options(polycrank_task):
    inv = make_inverse("pinv", polycrank_task, MethodOptions(damping=0.05, cond_max=1e6))
    assert isinstance(inv, PseudoInverse) and inv.damping == 0.05 and inv.cond_max == 1e6 and inv.name == "dls"


def test_zero_leaf_stops_at_the_coordinate_bound():
    assert MethodOptions(zero_leaf=(1000.0, -1000.0, 0, 0, 0, 0, 0)).zero_leaf == (1000.0, -1000.0, 0, 0, 0, 0, 0)
    with pytest.raises(InvalidValueError, match=r"zero_leaf must be within ±1000 .*: x2 has -1e\+200"):
        MethodOptions(zero_leaf=(0, -1e200, 0, 0, 0, 0, 0))


def test_methods_come_from_the_registry(monkeypatch, polycrank_task):
    from extjac import methods

    names = list(methods.METHOD_NAMES)  # others may have registered more (the docs' examples)
    assert names[:5] == ["pinv", "eq28", "fitted", "nonoptimal", "geometric"]
    monkeypatch.setattr(methods._METHODS, "_entries", methods._METHODS.entries())  # this test's registrations only
    methods.register_method("damped", lambda task, options: PseudoInverse(options.cond_max, damping=0.2))
    assert list(methods.METHOD_NAMES) == [*names, "damped"]
    inverse = make_inverse("damped", polycrank_task, MethodOptions(cond_max=1e6))
    assert isinstance(inverse, PseudoInverse) and inverse.damping == 0.2
    with pytest.raises(InvalidValueError,
                       match="one of pinv, eq28, fitted, nonoptimal, geometric, .*damped or an augmenter"):
        make_inverse("dampd", polycrank_task)
    with pytest.raises(InvalidValueError, match="method 'damped' is registered already"):
        methods.register_method("damped", lambda task, options: PseudoInverse())
    with pytest.raises(InvalidValueError, match="a method name must be a non-empty lower-case string, got 'Big'"):
        methods.register_method("Big", lambda task, options: PseudoInverse())
