"""Property tests (hypothesis) over random configurations of POLYCRANK and Panda.

Together with tests/test_inverses.py and tests/test_polynomial.py they run well over
1000 examples; each property is an identity that must hold at every configuration.
"""

from __future__ import annotations

import json

import numpy as np
import yourdfpy
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import extjac
from extjac import polycrank as pc
from extjac.augmenters import MonomialBasis, PolynomialAugmenter, fit_variational
from extjac.augmenters.polynomial import load_augmenter
from extjac.codistribution import TaskCodistribution
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.quadrature import GaussRule, Region
from extjac.robot import polycrank_urdf_path
from helpers import PANDA_FINGERS, central_difference, wrap_angle

FAST = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                                  HealthCheck.filter_too_much])
angles7 = st.lists(st.floats(-np.pi, np.pi, allow_nan=False), min_size=7, max_size=7).map(np.array)
unit7 = st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7).map(np.array)

ROBOT = extjac.load_robot("polycrank")
TASK = extjac.FrameTaskMap(ROBOT, "tool", "zxz")
URDF = yourdfpy.URDF.load(str(polycrank_urdf_path()), load_meshes=False, build_collision_scene_graph=False)
PANDA = extjac.load_robot("panda", lock_joints=PANDA_FINGERS)
HAND = extjac.FrameTaskMap(PANDA, "panda_hand", "zyx")
PANDA_BOX = Region.around(PANDA.x_reference, 0.4, PANDA.lower_limits, PANDA.upper_limits)
PANDA_FIT = fit_variational(HAND, PANDA_BOX, MonomialBasis.full(7, 2), GaussRule(3)).augmenter
GEOMETRIC = pc.geometric_augmenter(steps=8)


def panda_x(u):
    return PANDA_BOX.lower + PANDA_BOX.widths * u


# yourdfpy drops joint rotations below ~1e-9 rad (an epsilon of its own), which shows
# as a 1e-9 difference: the joint angles q are drawn with tiny non-zero values pushed
# to 1e-6, and x = T q.
joint_angles = st.lists(
    st.floats(-np.pi, np.pi, allow_nan=False).map(lambda v: v if v == 0 or abs(v) > 1e-6 else np.copysign(1e-6, v)),
    min_size=7, max_size=7,
).map(np.array)


@settings(max_examples=200, **FAST)
@given(q=joint_angles)
def test_pinocchio_equals_closed_form_equals_yourdfpy(q):
    x = pc.T @ q
    assume(abs(np.sin(x[5])) > 1e-3)
    closed = pc.kinematics(x)
    k = TASK.value(x, reference=closed)
    assert np.max(np.abs(k - closed)) <= 1e-12
    # trimesh's scene graph keeps an edge whose new transform is within its tolerance of
    # the old one: from the previous example's q it could keep a stale one. A step of
    # 1 rad first makes every edge new.
    URDF.update_cfg(q + 1.0)
    URDF.update_cfg(q)
    T = URDF.get_transform("tool", URDF.base_link)
    kin = TASK.kinematics(x)
    assert np.max(np.abs(T[:3, 3] - kin.position[0])) <= 1e-12
    assert np.max(np.abs(T[:3, :3] - kin.rotation[0])) <= 1e-12
    assert np.max(np.abs(wrap_angle(k[3:] - closed[3:]))) <= 1e-12


@settings(max_examples=100, **FAST)
@given(u=unit7)
def test_panda_jacobian_matches_finite_differences(u):
    x = panda_x(u)
    ref = HAND.value(x)
    assume(abs(np.cos(ref[4])) > 0.05)  # away from the zyx chart's gimbal lock
    J = HAND.jacobian(x, reference=ref)
    assert np.max(np.abs(J - central_difference(lambda y: HAND.value(y, reference=ref), x))) <= 1e-7


def _assert_extended_identities(augmenter, x, J):
    """J J^{E#} = I (Eq. 8) and Dh J^{E#} = 0 (Eq. 9) where [J; Dh] is regular."""
    inv = ExtendedJacobian(augmenter)
    assume(inv.condition(x, J) < 1e5)
    JE = inv.matrix(x, J)
    assert np.max(np.abs(J @ JE - np.eye(6))) <= 1e-10
    assert np.max(np.abs(augmenter.differential(x) @ JE)) <= 1e-10


@settings(max_examples=200, **FAST)
@given(u=unit7)
def test_panda_right_inverses(u):
    x = panda_x(u)
    J = HAND.jacobian(x)
    assume(np.linalg.cond(J) < 1e5)
    assert np.max(np.abs(J @ PseudoInverse().matrix(x, J) - np.eye(6))) <= 1e-10
    _assert_extended_identities(PANDA_FIT, x, J)


@settings(max_examples=60, **FAST)
@given(u=st.lists(st.floats(0.2, 0.8), min_size=7, max_size=7).map(np.array))
def test_geometric_extended_jacobian(u):
    D = pc.region_d()
    x = D.lower + D.widths * u
    _assert_extended_identities(GEOMETRIC, x, pc.jacobian(x))


@settings(max_examples=150, **FAST)
@given(x=angles7, u=unit7)
def test_omega_annihilates_j(x, u):
    assume(not pc.omega_singular(x, tol=1e-3))
    w = pc.omega(x)
    assert np.max(np.abs(pc.jacobian(x) @ w)) <= 1e-12 * max(1.0, np.abs(w).max())
    xp = panda_x(u)
    codist = TaskCodistribution(HAND, leaf=(0,))
    assume(codist.leaf_determinant(xp)[0] > 1e-3)
    W = codist.value(xp)
    assert np.max(np.abs(HAND.jacobian(xp) @ W[0])) <= 1e-10 * max(1.0, np.abs(W).max())


finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=150, **FAST)
@given(coefficients=st.lists(finite, min_size=35, max_size=35), r=st.integers(1, 3))
def test_augmenter_json_round_trips_exactly(tmp_path_factory, coefficients, r):
    basis = MonomialBasis.full(7, 2)
    F = np.tile(np.array(coefficients), (r, 1)) * np.arange(1, r + 1)[:, None]
    aug = PolynomialAugmenter(basis, F, extjac.augmenters.DesignInfo("polycrank", "tool", "zxz"))
    path = aug.save(tmp_path_factory.mktemp("json") / "h.json")
    back = load_augmenter(path)
    assert np.array_equal(back.coefficients, aug.coefficients) and back.basis == basis
    assert json.loads(path.read_text())["coefficients"] == F.tolist()
