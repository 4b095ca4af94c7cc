"""Right inverses: the algebraic identities (Eqs. 8, 9) and the singularity guard."""

from __future__ import annotations

import pickle
from dataclasses import FrozenInstanceError

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import extjac
from extjac import backend
from extjac import polycrank as pc
from extjac.augmenters import DesignInfo, MonomialBasis, PolynomialAugmenter, random_polynomial_augmenter
from extjac.errors import SingularityError
from extjac.inverses import ExtendedJacobian, PseudoInverse

angles = st.lists(st.floats(-np.pi, np.pi, allow_nan=False), min_size=7, max_size=7).map(np.array)
SETTINGS = settings(max_examples=150, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.filter_too_much])

AUGMENTERS = {
    "eq28": pc.eq28_augmenter(),
    "random": random_polynomial_augmenter(7, 2, seed=11, info=DesignInfo("polycrank", "tool")),
}


BACKENDS = ["python"] + (["core"] if backend.available() else [])


def _regular(J, limit=1e5):
    # near-singular configurations satisfy the identities only to ~cond * 1e-16
    return np.linalg.cond(J) < limit


@SETTINGS
@given(x=angles)
def test_pseudo_inverse_is_a_right_inverse(x):
    J = pc.jacobian(x)
    assume(_regular(J))
    Jp = PseudoInverse().matrix(x, J)
    assert np.max(np.abs(J @ Jp - np.eye(6))) <= 1e-10
    assert np.allclose(Jp, np.linalg.pinv(J), atol=1e-9 * np.linalg.cond(J))


@pytest.mark.parametrize("name", AUGMENTERS)
@SETTINGS
@given(x=angles)
def test_extended_jacobian_identities(name, x):
    aug = AUGMENTERS[name]
    inv = ExtendedJacobian(aug)
    J = pc.jacobian(x)
    assume(_regular(J) and inv.condition(x, J) < 1e5)
    JE = inv.matrix(x, J)
    assert np.max(np.abs(J @ JE - np.eye(6))) <= 1e-10  # Eq. 8
    assert np.max(np.abs(aug.differential(x) @ JE)) <= 1e-10  # Eq. 9


def test_identities_for_redundancy_above_one(panda_robot):
    """Panda, position-only task: r = 4, four augmenting functions."""
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    aug = random_polynomial_augmenter(7, 2, seed=3, r=4, info=DesignInfo(panda_robot.name, "panda_hand"))
    inv = ExtendedJacobian(aug)
    rng = np.random.default_rng(5)
    X = rng.uniform(panda_robot.lower_limits, panda_robot.upper_limits, size=(40, 7))
    J = task.jacobian(X)
    keep = inv.condition(X, J) < 1e6
    assert keep.sum() > 20
    X, J = X[keep], J[keep]
    JE = inv.matrix(X, J)
    assert JE.shape == (len(X), 7, 3)
    assert np.max(np.abs(J @ JE - np.eye(3))) <= 1e-10
    assert np.max(np.abs(aug.differential(X) @ JE)) <= 1e-10
    Jp = PseudoInverse().matrix(X, J)
    assert np.max(np.abs(J @ Jp - np.eye(3))) <= 1e-10
    inv.check_task(task)


def test_apply_agrees_with_the_matrix():
    rng = np.random.default_rng(0)
    X = rng.uniform(0.3, 1.2, size=(10, 7))
    J = pc.jacobian(X)
    V = rng.normal(size=(10, 6))
    for inv in (PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter())):
        M = inv.matrix(X, J)
        assert np.allclose(inv.apply(X, J, V), np.einsum("nij,nj->ni", M, V), atol=1e-12)
        assert np.allclose(inv.apply(X[0], J[0], V[0]), M[0] @ V[0], atol=1e-12)


def test_pseudo_inverse_has_minimum_norm():
    x = np.array(pc.PROBLEM_1.x0)
    J = pc.jacobian(x)
    v = np.arange(1.0, 7.0)
    dp = PseudoInverse().apply(x, J, v)
    de = ExtendedJacobian(pc.eq28_augmenter()).apply(x, J, v)
    assert np.allclose(J @ de, v, atol=1e-12) and np.allclose(J @ dp, v, atol=1e-12)
    assert np.linalg.norm(dp) < np.linalg.norm(de)


def test_kinematic_singularity_is_reported():
    x = np.array(pc.PROBLEM_1.x0)
    x[3] = x[4] = 0.0  # both vertical links upright: the tool cannot move vertically
    J = pc.jacobian(x)
    for inv in (PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter())):
        with pytest.raises(SingularityError) as err:
            inv.check(x, J)
        assert err.value.kind == "kinematic"
        assert "kinematic singularity at x = [0.8" in str(err.value)


def test_algorithmic_singularity_is_reported():
    """h = x3 repeats a row of J (the angle x3): [J; Dh] is singular everywhere."""
    aug = PolynomialAugmenter(MonomialBasis.from_names(["x3"], 7), [1.0], DesignInfo("polycrank", "tool"))
    x = np.array(pc.PROBLEM_1.x0)
    inv = ExtendedJacobian(aug)
    with pytest.raises(SingularityError) as err:
        inv.check(x, pc.jacobian(x), theta=2.5)
    assert err.value.kind == "algorithmic" and err.value.theta == 2.5
    assert "extended Jacobian [J; Dh]" in str(err.value)


def test_names():
    assert PseudoInverse().name == "pinv"
    assert ExtendedJacobian(pc.eq28_augmenter()).name == "eq28"
    assert ExtendedJacobian(pc.eq28_augmenter(), name="mine").name == "mine"


@pytest.mark.parametrize("which", BACKENDS)
@pytest.mark.parametrize("inverse", [PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter()),
                                     ExtendedJacobian(AUGMENTERS["random"])], ids=["pinv", "eq28", "random"])
def test_one_point_path_equals_the_batched_one(inverse, which):
    rng = np.random.default_rng(8)
    for _ in range(100):
        x = rng.uniform(-3, 3, 7)
        J = pc.jacobian(x)
        if not _regular(J):
            continue
        v = rng.normal(size=6)
        with backend.use(which):
            one = inverse.apply_one(x, J, v)
        exact = float(inverse.condition(x, J))
        assert np.allclose(one.dx, inverse.apply(x, J, v), rtol=1e-9, atol=1e-12)
        # the core's screen is its 1-norm condition: within n of the 2-norm condition number
        assert exact / 7 <= one.condition * (1 + 1e-9) and one.condition <= 7 * exact * (1 + 1e-9)
        if which == "python":  # the reference's is the 2-norm one
            assert one.condition == pytest.approx(exact, rel=1e-12)
        assert one.sign == inverse.orientation(x, J)


def test_one_point_condition_is_exact_near_the_limit():
    """Close to cond_max the screen hands over to the SVD: the reported value is exact,
    to the accuracy of any SVD (σ_min is known to ε σ_max, so κ to about ε κ relative;
    the compiled core and numpy use different SVDs)."""
    x = np.array(pc.PROBLEM_1.x0)
    x[3] = 1e-7  # x4 -> 0 with x5 = 0 is a kinematic singularity
    x[4] = 1e-7
    J = pc.jacobian(x)
    inv = PseudoInverse(cond_max=1e6)
    exact = float(inv.condition(x, J))
    assert exact > 1e6 / 3000
    eps = np.finfo(float).eps
    assert np.isclose(inv.apply_one(x, J, np.ones(6)).condition, exact, rtol=10 * eps * exact)


def test_one_point_exactly_singular_matrix_is_infinite_not_nan():
    aug = PolynomialAugmenter(MonomialBasis.from_names(["x3"], 7), [1.0], DesignInfo("polycrank", "tool"))
    x = np.array(pc.PROBLEM_1.x0)
    one = ExtendedJacobian(aug).apply_one(x, pc.jacobian(x), np.ones(6))
    assert not one.condition <= 1e8


@pytest.mark.parametrize("which", BACKENDS)
def test_one_point_exactly_singular_jacobian_is_no_step(which):
    """A zero row: no step (NaN dx, infinite condition), on both paths, with or without damping's cure."""
    J = np.zeros((3, 7))
    J[0, 0], J[1, 1] = 1.0, 1.0
    with backend.use(which):
        one = PseudoInverse().apply_one(np.zeros(7), J, np.ones(3))
        damped = PseudoInverse(damping=0.1).apply_one(np.zeros(7), J, np.ones(3))
    assert one.condition == np.inf and np.all(np.isnan(one.dx)) and one.sign is None
    assert np.isfinite(damped.condition) and np.allclose(J @ J.T @ J @ damped.dx + 0.01 * J @ damped.dx,
                                                         J @ J.T @ np.ones(3), atol=1e-12)


# ------------------------------------------------------------------ frozen
@pytest.mark.parametrize("make, setting", [
    (lambda: PseudoInverse(), "cond_max"),
    (lambda: PseudoInverse(damping=0.1), "damping"),
    (lambda: ExtendedJacobian(pc.eq28_augmenter()), "augmenter"),
    (lambda: ExtendedJacobian(pc.eq28_augmenter()), "cond_max"),
])
def test_a_changed_setting_is_a_new_inverse(make, setting):
    inverse = make()
    before = getattr(inverse, setting)
    with pytest.raises(FrozenInstanceError, match=rf"{type(inverse).__name__} is frozen: cannot assign to '{setting}'"):
        setattr(inverse, setting, 10.0)
    with pytest.raises(AttributeError):
        delattr(inverse, setting)
    assert getattr(inverse, setting) is before


def test_the_compiled_twin_is_built_once_with_the_inverse():
    if not backend.available():
        pytest.skip(f"no compiled core: {backend.unavailable_reason()}")
    for inverse in (PseudoInverse(cond_max=1e6, damping=0.2), ExtendedJacobian(AUGMENTERS["random"], cond_max=1e5)):
        with backend.use("core"):
            twin = inverse.core_inverse()
            assert twin is not None and inverse.core_inverse() is twin
            assert twin.cond_max == inverse.cond_max
        with backend.use("python"):
            assert inverse.core_inverse() is None


def test_an_inverse_made_under_the_python_backend_has_its_twin_for_the_core():
    if not backend.available():
        pytest.skip(f"no compiled core: {backend.unavailable_reason()}")
    with backend.use("python"):
        inverses = [PseudoInverse(), ExtendedJacobian(AUGMENTERS["random"])]
    with backend.use("core"):
        assert all(inverse.core_inverse() is not None for inverse in inverses)


def test_a_pseudo_inverse_pickles_as_its_settings():
    inverse = PseudoInverse(cond_max=1e6, damping=0.2)
    back = pickle.loads(pickle.dumps(inverse))
    assert type(back) is PseudoInverse and (back.cond_max, back.damping) == (1e6, 0.2)
    assert repr(back) == repr(inverse)
    x = np.array(pc.PROBLEM_1.x0)
    J, v = pc.jacobian(x), np.ones(6)
    assert np.array_equal(back.apply_one(x, J, v).dx, inverse.apply_one(x, J, v).dx)
    if backend.available():
        with backend.use("core"):
            assert (back.core_inverse() is None) == (inverse.core_inverse() is None)
            assert back.core_inverse() is not inverse.core_inverse() or inverse.core_inverse() is None


# ------------------------------------------------------------------ bad arguments
@pytest.mark.parametrize("value", [float("nan"), float("inf"), 0.0, -1.0, 1.0, "x", True, None])
def test_cond_max_must_be_a_finite_number_above_one(value):
    from extjac.errors import InvalidValueError

    for make in (lambda: PseudoInverse(cond_max=value), lambda: ExtendedJacobian(pc.eq28_augmenter(), value)):
        with pytest.raises(InvalidValueError, match=r"cond_max must be a finite number > 1 \(a condition number"):
            make()


@pytest.mark.parametrize("value", [-1.0, float("nan"), float("inf"), 1e200, "0.1"])
def test_damping_must_be_finite_and_in_range(value):
    from extjac.errors import InvalidValueError

    with pytest.raises(InvalidValueError, match=r"damping must be a finite number in \[0.0, 1000000.0\]"):
        PseudoInverse(damping=value)
    assert PseudoInverse(damping=1e6).damping == 1e6  # the limit itself is valid


def _x_J_v():
    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
    x = pc.PROBLEM_1.x0
    return x, task.jacobian(x), np.arange(1.0, 7.0)


@pytest.mark.parametrize(
    ("change", "error", "message"),
    [
        (lambda x, J, v: (x, J[:, :5], v), "ShapeError", r"J: expected a task Jacobian \(m, n\) with m [≤<] n"),
        (lambda x, J, v: (x, J[0], v), "ShapeError", r"J: expected shape \(m, n\) or \(N, m, n\), got 7"),
        (lambda x, J, v: (x[:6], J, v), "ShapeError", "x: expected 7 values, got 6"),
        (lambda x, J, v: (x, J, v[:5]), "ShapeError", "v: expected 6 values, got 5"),
        (lambda x, J, v: (np.stack([x, x]), J, v), "ShapeError", r"x: expected shape \(7,\), got \(2, 7\)"),
        (lambda x, J, v: (x, J + 1j, v), "InvalidValueError", "J: expected real numbers, got complex values"),
        (lambda x, J, v: (x, np.where(J[0, 0] == J, np.nan, J), v), "InvalidValueError", "J: all values must be"),
        (lambda x, J, v: (x, J, np.r_[v[:5], np.inf]), "InvalidValueError", "v: all values must be finite, got inf"),
        (lambda x, J, v: (x.astype(complex), J, v), "InvalidValueError", "x: expected real numbers"),
    ],
    ids=["J too narrow", "J a vector", "x too short", "v too short", "batch x for one J", "complex J", "NaN in J",
         "inf in v", "complex x"],
)
def test_apply_refuses_arguments_that_do_not_match(change, error, message):
    from extjac import errors

    x, J, v = change(*_x_J_v())
    for inverse in (PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter())):
        with pytest.raises(getattr(errors, error), match=message):
            inverse.apply(x, J, v)


def test_batched_apply_checks_the_batch_sizes():
    from extjac.errors import ShapeError

    x, J, v = _x_J_v()
    X, Js, V = np.stack([x, x]), np.stack([J, J]), np.stack([v, v])
    for inverse in (PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter())):
        assert inverse.apply(X, Js, V).shape == (2, 7)
        with pytest.raises(ShapeError, match=r"x: expected shape \(2, 7\), one row per Jacobian, got \(3, 7\)"):
            inverse.apply(np.stack([x, x, x]), Js, V)
        with pytest.raises(ShapeError, match=r"v: expected shape \(2, 6\), got \(1, 6\)"):
            inverse.apply(X, Js, V[:1])


def test_the_extended_jacobian_refuses_a_task_of_another_size():
    from extjac.errors import ShapeError

    x, J, v = _x_J_v()
    with pytest.raises(ShapeError, match=r"J: expected \(m, n\) with n = 7, m = 6 .* got \(5, 7\)"):
        ExtendedJacobian(pc.eq28_augmenter()).apply(x, J[:5], v[:5])
    with pytest.raises(ShapeError, match=r"m < n \(a redundant task\)"):
        ExtendedJacobian(pc.eq28_augmenter()).condition(x[:6], J[:6, :6])


def test_checked_apply_keeps_the_identities():
    """The checks change nothing on good input: J J# v = v (Eq. 8) from a list input too."""
    x, J, v = _x_J_v()
    for inverse in (PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter())):
        dx = inverse.apply(list(x), J.tolist(), list(v))
        assert np.allclose(J @ dx, v, atol=1e-10)
        assert np.allclose(dx, inverse.apply_one(x, J, v).dx, atol=1e-12)


def test_a_zero_jacobian_is_a_singularity_not_nan():
    """σ_max = σ_min = 0: the condition number is inf (not 0/0 = NaN), and the batched
    apply raises the singularity instead of LAPACK's error."""
    x, J = np.zeros((1, 7)), np.zeros((1, 6, 7))
    for inverse in (PseudoInverse(), ExtendedJacobian(pc.eq28_augmenter())):
        if isinstance(inverse, PseudoInverse):
            assert inverse.condition(x, J).tolist() == [np.inf]
        with pytest.raises(SingularityError, match="condition number of J is inf, above the limit 1e"):
            inverse.apply(x, J, np.ones((1, 6)))
