"""Orientation charts: angles, branches, rate matrices, singularities."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from extjac.charts import CHART_NAMES, EulerChart, LogChart, PositionChart, get_chart
from extjac.errors import ChartError, ExtjacWarning, InvalidValueError

EULER = [c for c in CHART_NAMES if c not in ("position", "log")]


def _regular_angles(chart: EulerChart, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.uniform(-np.pi, np.pi, size=(n, 3))
    middle = np.sin(a[:, 1]) if chart.proper else np.cos(a[:, 1])
    return a[np.abs(middle) > 0.1]


@pytest.mark.parametrize("name", EULER)
def test_angles_reproduce_the_rotation(name):
    chart = get_chart(name)
    a = _regular_angles(chart, 200, seed=1)
    R = Rotation.from_euler(name.upper(), a).as_matrix()
    back = chart.angles(R)
    assert np.allclose(Rotation.from_euler(name.upper(), back).as_matrix(), R, atol=1e-13)
    # With the original angles (shifted by 2π) as reference, the exact triple returns.
    ref = a + 2 * np.pi
    assert np.allclose(chart.angles(R, reference=ref), ref, atol=1e-12)


@pytest.mark.parametrize("name", EULER)
def test_the_other_branch_is_chosen_when_it_is_closer(name):
    chart = get_chart(name)
    a = _regular_angles(chart, 50, seed=2)
    alt = chart._alternative(a)
    R = Rotation.from_euler(name.upper(), a).as_matrix()
    assert np.allclose(Rotation.from_euler(name.upper(), alt).as_matrix(), R, atol=1e-13)
    assert np.allclose(chart.angles(R, reference=alt + 1e-3), alt, atol=1e-12)


@pytest.mark.parametrize("name", EULER)
def test_rate_matrix_against_finite_differences(name):
    """d(angles)/dt = E ω along R(t) = exp(t [ω]) R0."""
    chart = get_chart(name)
    a = _regular_angles(chart, 20, seed=3)
    rng = np.random.default_rng(4)
    h = 1e-6
    for angles in a:
        w = rng.normal(size=3)
        R0 = Rotation.from_euler(name.upper(), angles)
        Rp = (Rotation.from_rotvec(h * w) * R0).as_matrix()[None]
        Rm = (Rotation.from_rotvec(-h * w) * R0).as_matrix()[None]
        rate_fd = (chart.angles(Rp, angles) - chart.angles(Rm, angles))[0] / (2 * h)
        E = chart.rate_matrix(angles[None])[0]
        assert np.allclose(E @ w, rate_fd, atol=1e-7)


def test_problem2_angle_is_pi_not_minus_pi():
    chart = get_chart("zxz")
    R = Rotation.from_euler("ZXZ", [np.pi, np.pi / 4, np.pi / 3]).as_matrix()[None]
    assert np.isclose(chart.angles(R, reference=[np.pi, np.pi / 3, np.pi / 2])[0, 0], np.pi, atol=1e-14)
    assert np.isclose(chart.angles(R, reference=[-np.pi, 0, 0])[0, 0], -np.pi, atol=1e-14)


def test_gimbal_lock_is_an_error_naming_the_angles():
    with pytest.raises(ChartError, match=r"chart 'zxz' is singular at angles \[0.3, 0.0, 0.2\]"):
        get_chart("zxz").rate_matrix(np.array([[0.3, 0.0, 0.2]]))
    with pytest.raises(ChartError, match="gimbal lock"):
        get_chart("zyx").rate_matrix(np.array([[0.3, np.pi / 2, 0.2]]))


def test_position_chart_has_no_angles():
    chart = get_chart("position")
    assert isinstance(chart, PositionChart) and chart.n_angles == 0
    assert chart.angles(np.eye(3)[None]).shape == (1, 0)


def test_unknown_chart_lists_valid_names():
    with pytest.raises(ChartError, match="unknown chart 'zxzz'; valid charts: position, zxz"):
        get_chart("zxzz")
    with pytest.raises(ChartError, match="invalid Euler sequence"):
        EulerChart("zzx")
    with pytest.raises(ChartError):
        get_chart(3)


def test_get_chart_passes_charts_through_and_ignores_case():
    chart = EulerChart("xyz")
    assert get_chart(chart) is chart
    assert get_chart("ZXZ").name == "zxz"


def test_log_chart_is_the_so3_error_relative_to_the_reference():
    chart = get_chart("log")
    assert isinstance(chart, LogChart)
    rng = np.random.default_rng(8)
    ref = rng.normal(size=(20, 3))
    ref *= 2.5 / np.linalg.norm(ref, axis=1, keepdims=True)  # large rotations: no gimbal lock anywhere
    R_ref = Rotation.from_rotvec(ref)
    err = rng.normal(scale=0.3, size=(20, 3))
    R = (R_ref * Rotation.from_rotvec(err)).as_matrix()
    a = chart.angles(R, reference=ref)
    assert np.allclose(a - ref, err, atol=1e-12)  # Log(R_ref^T R)
    assert np.allclose(chart.angles(R_ref.as_matrix(), reference=ref), ref, atol=1e-12)


def test_log_chart_rate_matrix_against_finite_differences():
    chart = get_chart("log")
    rng = np.random.default_rng(9)
    h = 1e-6
    for _ in range(10):
        ref = rng.normal(size=3)
        R0 = Rotation.from_rotvec(ref) * Rotation.from_rotvec(rng.normal(scale=0.8, size=3))
        w = rng.normal(size=3)
        Rp = (Rotation.from_rotvec(h * w) * R0).as_matrix()[None]
        Rm = (Rotation.from_rotvec(-h * w) * R0).as_matrix()[None]
        rate_fd = (chart.angles(Rp, ref) - chart.angles(Rm, ref))[0] / (2 * h)
        a = chart.angles(R0.as_matrix()[None], ref)
        E = chart.rate_matrix(a, R0.as_matrix()[None], ref)[0]
        assert np.allclose(E @ w, rate_fd, atol=1e-7)


def test_log_chart_is_singular_only_on_the_far_side():
    chart = get_chart("log")
    R = Rotation.from_rotvec([0, 0, np.pi - 1e-9]).as_matrix()[None]
    a = chart.angles(R, reference=[0, 0, 0])
    with pytest.raises(ChartError, match="about pi"):
        chart.rate_matrix(a, R, np.zeros(3))
    # at the Euler charts' gimbal lock (ZXZ with beta = 0) it is regular
    R = Rotation.from_euler("ZXZ", [0.3, 0.0, 0.2]).as_matrix()[None]
    assert np.all(np.isfinite(chart.rate_matrix(chart.angles(R), R)))


@pytest.mark.parametrize("name", EULER)
def test_closed_form_one_point_angles_and_rows_equal_scipys(name):
    """Chart.one (the hot path, closed form) against the batched scipy-based chart."""
    chart = get_chart(name)
    a = _regular_angles(chart, 100, seed=5)
    R = Rotation.from_euler(name.upper(), a).as_matrix()
    rng = np.random.default_rng(6)
    Jw = rng.normal(size=(len(a), 3, 7))
    for ref in (None, a + rng.normal(scale=0.5, size=a.shape)):
        batch = chart.angles(R, ref)
        rows = chart.rate_matrix(batch, R, ref) @ Jw
        for i in range(len(a)):
            ai, rows_i = chart.one(R[i], Jw[i], None if ref is None else ref[i])
            assert np.allclose(ai, batch[i], rtol=0, atol=1e-12)
            assert np.allclose(rows_i, rows[i], rtol=0, atol=1e-9 * max(1.0, np.abs(rows[i]).max()))


def test_one_point_gimbal_lock_and_log_far_side_are_errors():
    R = Rotation.from_euler("ZXZ", [0.3, 0.0, 0.2]).as_matrix()
    with pytest.raises(ChartError, match=r"chart 'zxz' is singular at angles .*gimbal lock"):
        get_chart("zxz").one(R, np.eye(3))
    far = Rotation.from_rotvec([0, 0, np.pi - 1e-9]).as_matrix()
    with pytest.raises(ChartError, match="about pi"):
        LogChart().one(far, np.eye(3), np.zeros(3))


def test_chart_parameters_are_checked():
    from extjac.errors import InvalidValueError

    with pytest.raises(ChartError, match="an Euler sequence must be a string"):
        EulerChart(3)
    with pytest.raises(InvalidValueError, match="singular_tol must be positive and finite, got nan"):
        EulerChart("zxz", singular_tol=float("nan"))
    for margin in (0.0, -1.0, 4.0, float("inf")):
        with pytest.raises(InvalidValueError, match="singular_margin must be"):
            LogChart(margin)
    with pytest.raises(ChartError, match="chart must be a name or a Chart, got int"):
        get_chart(3)


def test_gimbal_lock_is_one_extjac_warning_naming_the_chart():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        angles = get_chart("zxz").angles(np.eye(3)[None])  # x2 = 0: zxz's singularity
    assert [type(w.message) for w in caught] == [ExtjacWarning]
    assert "chart 'zxz' is singular (gimbal lock)" in str(caught[0].message)
    assert np.all(np.isfinite(angles))


def test_charts_come_from_the_registry(monkeypatch):
    from extjac import charts

    assert list(CHART_NAMES)[:14] == ["position", "zxz", "xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx",
                                      "yxy", "yzy", "zyz", "log"]  # then any others registered (the docs')
    monkeypatch.setattr(charts._CHARTS, "_entries", charts._CHARTS.entries())  # this test's registrations only
    charts.register_chart("zxz-strict", lambda: EulerChart("zxz", singular_tol=1e-3))
    assert "zxz-strict" in CHART_NAMES and get_chart("ZXZ-strict") == EulerChart("zxz", 1e-3)
    with pytest.raises(ChartError, match="valid charts: position, zxz, .*, log, (.*, )?zxz-strict$"):
        get_chart("zxy-strict")
    with pytest.raises(InvalidValueError, match="chart 'log' is registered already"):
        charts.register_chart("log", LogChart)


def test_charts_are_frozen_values():
    import dataclasses

    chart = get_chart("ZXZ")
    assert chart == EulerChart("zxz") and chart.sequence == "zxz" and hash(chart) == hash(EulerChart("zxz"))
    assert chart != EulerChart("zxz", singular_tol=1e-6) and LogChart() == LogChart(1e-6) != LogChart(1e-3)
    assert repr(chart) == "EulerChart('zxz')" and PositionChart() == get_chart("position")
    for obj, name in ((chart, "singular_tol"), (LogChart(), "singular_margin")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, 0.5)
