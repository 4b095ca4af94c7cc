r"""POLYCRANK, the paper's testbed: parameters, closed forms and experiment data.

Everything the paper (Karpińska, Tchoń, Janiak 2012, Section 5) says about
POLYCRANK lives here, once: the link lengths, the kinematics in absolute joint
angles (Eq. 24), its Jacobian, the null-space 1-form (Eq. 26), Problems 1 and 2,
the region D of the variational design (Section 5.2), the zero-leaf parameters of
the geometric design (Section 5.1), the printed Eq. 28 coefficients and Table 1.

All closed forms are vectorised: they accept one configuration of shape (7,) or a
batch of shape (N, 7) and return arrays with the same leading shape.

Coordinates: ``x`` are the paper's absolute joint angles (rad). A serial chain with
relative joint angles ``q`` realises Eq. 24 with ``x = T q`` (:data:`T`), where
x1 = q1, x2 = q1+q2, x3 = q1+q2+q3, x4 = q4, x5 = q4+q5, x6 = q4+q5+q6, x7 = q7.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_points
from ..augmenters.base import DesignInfo
from ..augmenters.geometric import GeometricAugmenter
from ..augmenters.geometric_settings import GeometricSettings
from ..augmenters.polynomial import MonomialBasis, PolynomialAugmenter
from ..codistribution import FunctionCodistribution
from ..quadrature import Region
from ..robot import Robot
from ..task_maps import TaskMap

__all__ = [
    "DELTA_OMEGA_NORM",
    "EQ28_COEFFICIENTS",
    "L1",
    "L2",
    "L3",
    "L4",
    "L5",
    "L6",
    "LEAF_COORDINATE",
    "NONOPTIMAL_SEED",
    "N_JOINTS",
    "PROBLEMS",
    "PROBLEM_1",
    "PROBLEM_2",
    "REGION_D_LOWER",
    "REGION_D_UPPER",
    "ROBOT_NAME",
    "TABLE1",
    "TABLE1_GAMMA",
    "TABLE1_THETA_MAX",
    "TOOL_FRAME",
    "ZERO_LEAF_A",
    "ZERO_LEAF_B",
    "ZERO_LEAF_C",
    "Problem",
    "T",
    "codistribution",
    "eq28_augmenter",
    "eq28_augmenter_coefficients_on",
    "geometric_augmenter",
    "is_paper_robot",
    "is_paper_task",
    "jacobian",
    "kinematics",
    "middle_of_d",
    "omega",
    "omega_jacobian",
    "omega_singular",
    "paper_codistribution",
    "region_d",
    "zero_leaf_point",
]

#: Link lengths of Section 5 (m).
L1 = 0.2975
L2 = 0.18
L3 = 1.552
L4 = 0.16
L5 = 0.16
L6 = 0.2562

#: Number of joints, task dimension and redundancy.
N_JOINTS = 7
TASK_DIM = 6
REDUNDANCY = 1

#: The robot's name, as ``load_robot`` gives it.
ROBOT_NAME = "polycrank"

#: Name of the tool frame in ``polycrank.urdf``.
TOOL_FRAME = "tool"

#: The joint-coordinate map x = T q from the URDF's relative angles to the paper's
#: absolute angles: block lower-triangular of ones over (q1, q2, q3), (q4, q5, q6), (q7).
T = np.zeros((7, 7))
for _block in ((0, 1, 2), (3, 4, 5), (6,)):
    for _i in _block:
        for _j in _block:
            if _j <= _i:
                T[_i, _j] = 1.0
T.setflags(write=False)


class Problem(NamedTuple):
    """A point-to-point inverse kinematics problem of Section 5.

    Attributes:
        name: "1" or "2".
        x0: Initial configuration in absolute joint angles (rad), shape (7,).
        target: Desired task point y_d: position (m) then ZXZ Euler angles (rad).
    """

    name: str
    x0: np.ndarray
    target: np.ndarray


def _frozen(values: ArrayLike) -> np.ndarray:
    arr = np.array(values, dtype=float)
    arr.setflags(write=False)
    return arr


_PI = np.pi
PROBLEM_1 = Problem(
    "1",
    _frozen([0.8, 3 * _PI / 4, _PI / 2, 0.1, 2 * _PI / 3, _PI / 6, _PI / 2]),
    _frozen([0.30, 0.51, 1.60, _PI / 2, _PI / 2, _PI / 2]),
)
PROBLEM_2 = Problem(
    "2",
    _frozen([1.0, _PI, _PI, _PI / 6, 2.0, _PI / 4, _PI / 3]),
    _frozen([-0.38, 0.56, 1.54, _PI, _PI / 3, _PI / 2]),
)
PROBLEMS = {"1": PROBLEM_1, "2": PROBLEM_2}

#: The box D of Section 5.2, over which the variational design integrates (rad).
REGION_D_LOWER = _frozen([1e-3, _PI / 2 + 1e-3, 0.0, 1e-3, _PI / 2 + 1e-3, 1e-3, 0.0])
REGION_D_UPPER = _frozen([_PI / 2, _PI, _PI, _PI / 2, _PI - 1e-3, _PI / 2, _PI])

#: Zero-leaf parameters of the geometric design (Section 5.1): a = π/4, b = c = 3π/4.
ZERO_LEAF_A = _PI / 4
ZERO_LEAF_B = 3 * _PI / 4
ZERO_LEAF_C = 3 * _PI / 4
#: The leaf coordinate z = x4, as a 0-based index.
LEAF_COORDINATE = 3


def zero_leaf_point(a: float = ZERO_LEAF_A, b: float = ZERO_LEAF_B, c: float = ZERO_LEAF_C) -> np.ndarray:
    """The point (a, b, 0, 0, c, 0, 0) of the zero-leaf; its x4 entry is irrelevant."""
    return np.array([a, b, 0.0, 0.0, c, 0.0, 0.0])


#: The printed Eq. 28, by monomial name. Monomials absent from Eq. 28 are zero.
EQ28_COEFFICIENTS = {
    "x1": 0.860096,
    "x1^2": -0.293629,
    "x2": -8.55278,
    "x1*x2": -0.475787,
    "x2^2": 0.485924,
    "x3": -3.26389,
    "x1*x3": -1.04843,
    "x2*x3": 1.73457,
    "x4": 3.1366,
    "x1*x4": 0.354132,
    "x2*x4": 0.584715,
    "x5": 11.1985,
    "x1*x5": 1.34538,
    "x2*x5": 2.22106,
    "x4*x5": -1.60976,
    "x5^2": -4.09794,
}

#: The runs of Table 1: the continuous system with γ = 1 over θ in [0, 10].
TABLE1_GAMMA = 1.0
TABLE1_THETA_MAX = 10.0

#: Table 1: velocity norms ∫_0^10 ‖dx/dθ‖² dθ with γ = 1, by problem and algorithm.
TABLE1 = {
    "1": {"pinv": 0.645166, "geometric": 0.645883, "variational": 0.647332, "nonoptimal": 0.865918},
    "2": {"pinv": 0.386821, "geometric": 0.398132, "variational": 0.393712, "nonoptimal": 1.830005},
}

#: Seed of the "non-optimal" random map. The paper's random map is not published;
#: with this seed the map's extended Jacobian stays regular along both of the
#: paper's problems (several seeds in 0..7 run into algorithmic singularities).
NONOPTIMAL_SEED = 6

#: ‖ω(x(θmax)) − ω(x0)‖ along the geometric design's trajectory (Section 5.3).
DELTA_OMEGA_NORM = {"1": 0.490342, "2": 0.62882}


def kinematics(x: ArrayLike) -> np.ndarray:
    """Eq. 24: the task map k(x) = (position, ZXZ Euler angles).

    k(x) = (l1c1 + l2c2 + l6c3 + s3(l4s4 + l5s5),
            l1s1 + l2s2 + l6s3 − c3(l4s4 + l5s5),
            l3 + l4c4 + l5c5, x3, x6, x7),   si = sin xi, ci = cos xi.

    Args:
        x: Absolute joint angles (rad), shape (7,) or (N, 7).

    Returns:
        Task points, shape (6,) or (N, 6): position (m), then angles (rad).
    """
    pts, single = as_points(x, N_JOINTS, "x")
    s = np.sin(pts)
    c = np.cos(pts)
    arm = L4 * s[:, 3] + L5 * s[:, 4]
    out = np.empty((pts.shape[0], TASK_DIM))
    out[:, 0] = L1 * c[:, 0] + L2 * c[:, 1] + L6 * c[:, 2] + s[:, 2] * arm
    out[:, 1] = L1 * s[:, 0] + L2 * s[:, 1] + L6 * s[:, 2] - c[:, 2] * arm
    out[:, 2] = L3 + L4 * c[:, 3] + L5 * c[:, 4]
    out[:, 3] = pts[:, 2]
    out[:, 4] = pts[:, 5]
    out[:, 5] = pts[:, 6]
    return out[0] if single else out


def jacobian(x: ArrayLike) -> np.ndarray:
    """The Jacobian J(x) = Dk(x) of Eq. 24 as printed in Section 5.

    Args:
        x: Absolute joint angles (rad), shape (7,) or (N, 7).

    Returns:
        Shape (6, 7) or (N, 6, 7); position rows in m/rad, angle rows dimensionless.
    """
    pts, single = as_points(x, N_JOINTS, "x")
    s = np.sin(pts)
    c = np.cos(pts)
    arm = L4 * s[:, 3] + L5 * s[:, 4]
    J = np.zeros((pts.shape[0], TASK_DIM, N_JOINTS))
    J[:, 0, 0] = -L1 * s[:, 0]
    J[:, 0, 1] = -L2 * s[:, 1]
    J[:, 0, 2] = arm * c[:, 2] - L6 * s[:, 2]
    J[:, 0, 3] = L4 * s[:, 2] * c[:, 3]
    J[:, 0, 4] = L5 * s[:, 2] * c[:, 4]
    J[:, 1, 0] = L1 * c[:, 0]
    J[:, 1, 1] = L2 * c[:, 1]
    J[:, 1, 2] = arm * s[:, 2] + L6 * c[:, 2]
    J[:, 1, 3] = -L4 * c[:, 2] * c[:, 3]
    J[:, 1, 4] = -L5 * c[:, 2] * c[:, 4]
    J[:, 2, 3] = -L4 * s[:, 3]
    J[:, 2, 4] = -L5 * s[:, 4]
    J[:, 3, 2] = 1.0
    J[:, 4, 5] = 1.0
    J[:, 5, 6] = 1.0
    return J[0] if single else J


def omega(x: ArrayLike) -> np.ndarray:
    """Eq. 26: the 1-form annihilating Jᵀ, normalised to ω4 = 1.

    ω = (−l4 s54 s32 / (l1 s5 s21), l4 s54 s31 / (l2 s5 s21), 0, 1, −l4 s4 / (l5 s5), 0, 0),
    sij = sin(xi − xj). It spans the null space of J(x) wherever x is regular
    (sin x5 ≠ 0 and sin(x2 − x1) ≠ 0) and blows up at the singular configurations.

    Args:
        x: Absolute joint angles (rad), shape (7,) or (N, 7).

    Returns:
        Row vectors, shape (7,) or (N, 7), dimensionless.
    """
    pts, single = as_points(x, N_JOINTS, "x")
    w = _omega_rows(pts)
    return w[0] if single else w


def _omega_rows(pts: np.ndarray) -> np.ndarray:
    """Eq. 26 at validated points (N, 7)."""
    # the six sines in one product and one np.sin: this runs at every sweep of the
    # geometric design's collocation, where the number of numpy calls sets the cost
    s5, s21, s54, s32, s31, s4 = np.sin(pts @ _OMEGA_ANGLES).T
    common = L4 * s54 / (s5 * s21)
    w = np.zeros_like(pts)
    w[:, 0] = (-1.0 / L1) * common * s32
    w[:, 1] = (1.0 / L2) * common * s31
    w[:, 3] = 1.0
    w[:, 4] = (-L4 / L5) * s4 / s5
    return w


def _omega_leaf_sweep(points: np.ndarray, leaf: int) -> Callable[[np.ndarray], np.ndarray] | None:
    """Eq. 26 with x4 (the leaf coordinate) alone changing: of its six sines only
    sin(x5 − x4) and sin x4 depend on x4, so the others are computed once here."""
    if leaf != LEAF_COORDINATE:
        return None  # no shortcut: the generic sweep re-evaluates ω
    P = np.asarray(points, dtype=float)
    s5, s21 = np.sin(P[:, 4]), np.sin(P[:, 1] - P[:, 0])
    x5 = P[:, 4].copy()
    with np.errstate(divide="ignore", invalid="ignore"):
        a1 = (-L4 / L1) * np.sin(P[:, 2] - P[:, 1]) / (s5 * s21)  # ω1 = a1 · sin(x5 − x4)
        a2 = (L4 / L2) * np.sin(P[:, 2] - P[:, 0]) / (s5 * s21)  # ω2 = a2 · sin(x5 − x4)
        a5 = (-L4 / L5) / s5  # ω5 = a5 · sin x4
    w = np.zeros_like(P)
    w[:, 3] = 1.0

    def sweep(z: np.ndarray) -> np.ndarray:
        s54 = np.sin(x5 - z)
        out = w.copy()
        out[:, 0] = a1 * s54
        out[:, 1] = a2 * s54
        out[:, 4] = a5 * np.sin(z)
        return out

    return sweep


# columns: x5, x2 − x1, x5 − x4, x3 − x2, x3 − x1, x4 (the angles of Eq. 26's sines)
_OMEGA_ANGLES = np.array(
    [
        [0, -1, 0, 0, -1, 0],
        [0, 1, 0, -1, 0, 0],
        [0, 0, 0, 1, 1, 0],
        [0, 0, -1, 0, 0, 1],
        [1, 0, 1, 0, 0, 0],
        [0, 0, 0, 0, 0, 0],
        [0, 0, 0, 0, 0, 0],
    ],
    dtype=float,
)


def omega_jacobian(x: ArrayLike) -> np.ndarray:
    """∂ω_j/∂x_l of Eq. 26, analytic, shape (7, 7) or (N, 7, 7) (row j, column l).

    With A = s54/s5, B1 = s32/s21, B2 = s31/s21: ω1 = −(l4/l1) A B1,
    ω2 = (l4/l2) A B2, ω5 = −(l4/l5) s4/s5, and
    ∂A/∂x4 = −c54/s5, ∂A/∂x5 = s4/s5²; ∂B1/∂(x1, x2, x3) = (s32 c21, −s31, c32 s21)/s21²;
    ∂B2/∂(x1, x2, x3) = (s32, −s31 c21, c31 s21)/s21².
    """
    pts, single = as_points(x, N_JOINTS, "x")
    x1, x2, x3, x4, x5 = (pts[:, i] for i in range(5))
    s5, c5, s4, c4 = np.sin(x5), np.cos(x5), np.sin(x4), np.cos(x4)
    s21, c21 = np.sin(x2 - x1), np.cos(x2 - x1)
    s31, c31 = np.sin(x3 - x1), np.cos(x3 - x1)
    s32, c32 = np.sin(x3 - x2), np.cos(x3 - x2)
    s54, c54 = np.sin(x5 - x4), np.cos(x5 - x4)
    A = s54 / s5
    dA = {3: -c54 / s5, 4: s4 / s5**2}
    q = s21**2
    B1, B2 = s32 / s21, s31 / s21
    dB1 = {0: s32 * c21 / q, 1: -s31 / q, 2: c32 * s21 / q}
    dB2 = {0: s32 / q, 1: -s31 * c21 / q, 2: c31 * s21 / q}
    D = np.zeros((pts.shape[0], N_JOINTS, N_JOINTS))
    k1, k2, k5 = -L4 / L1, L4 / L2, -L4 / L5
    for col, d in dB1.items():
        D[:, 0, col] = k1 * A * d
    for col, d in dA.items():
        D[:, 0, col] = k1 * d * B1
    for col, d in dB2.items():
        D[:, 1, col] = k2 * A * d
    for col, d in dA.items():
        D[:, 1, col] = k2 * d * B2
    D[:, 4, 3] = k5 * c4 / s5
    D[:, 4, 4] = -k5 * s4 * c5 / s5**2
    return D[0] if single else D


def omega_singular(x: ArrayLike, tol: float = 1e-9) -> np.ndarray | bool:
    """Whether x is (within ``tol``) one of the paper's singular configurations.

    The paper (Section 5) calls x5 = jπ and x2 − x1 = lπ singular. There the null
    vector of J has no x4 component, so the 1-form of Eq. 26, normalised to ω4 = 1 to
    match the foliation by x4-lines, blows up; J itself keeps full rank 6 there (its
    rank drops elsewhere, e.g. at x4 = x5 = 0 with the arm stretched upwards).
    """
    pts, single = as_points(x, N_JOINTS, "x")
    sing = (np.abs(np.sin(pts[:, 4])) < tol) | (np.abs(np.sin(pts[:, 1] - pts[:, 0])) < tol)
    return bool(sing[0]) if single else sing


def eq28_augmenter() -> PolynomialAugmenter:
    """The printed Eq. 28 as a :class:`~extjac.augmenters.polynomial.PolynomialAugmenter`."""
    basis = MonomialBasis.from_names(EQ28_COEFFICIENTS, N_JOINTS)
    return PolynomialAugmenter(
        basis,
        list(EQ28_COEFFICIENTS.values()),
        DesignInfo(ROBOT_NAME, TOOL_FRAME, "zxz"),
        label="eq28",
        metadata={"source": "Karpinska, Tchon, Janiak 2012, Eq. 28 (printed coefficients)"},
    )


def codistribution() -> FunctionCodistribution:
    """Eq. 26 as a closed-form, vectorised :class:`~extjac.codistribution.Codistribution`
    (leaf coordinate x4)."""
    return FunctionCodistribution(
        _omega_rows, N_JOINTS, REDUNDANCY, (LEAF_COORDINATE,), name="Eq. 26", jacobian_function=omega_jacobian,
        leaf_function=_omega_leaf_sweep, orientation_function=_orientation,
    )


def _orientation(pts: np.ndarray) -> np.ndarray:
    """det(J_O) of Eq. 25's Jacobian without its x4 column: it vanishes, changing sign, where
    Eq. 26's normalisation ω4 = 1 fails (x5 = jπ, x2 − x1 = lπ)."""
    return np.asarray(np.linalg.det(np.delete(jacobian(pts), LEAF_COORDINATE, axis=2)))


def region_d() -> Region:
    """The region D of Section 5.2 as a :class:`~extjac.quadrature.Region`."""
    return Region(REGION_D_LOWER, REGION_D_UPPER)


def middle_of_d() -> Region:
    """The middle half of D in every coordinate (where the geometric design is compared)."""
    D = region_d()
    return Region(D.lower + 0.25 * D.widths, D.upper - 0.25 * D.widths)


def eq28_augmenter_coefficients_on(basis: MonomialBasis) -> np.ndarray:
    """The printed Eq. 28 coefficients laid out on ``basis`` (zeros elsewhere), shape (1, K)."""
    names = basis.names
    F = np.zeros((1, len(names)))
    for name, value in EQ28_COEFFICIENTS.items():
        F[0, names.index(name)] = value
    return F


def geometric_augmenter(
    steps: int = 16,
    dh: str = "fd",
    a: float = ZERO_LEAF_A,
    b: float = ZERO_LEAF_B,
    c: float = ZERO_LEAF_C,
    zero_leaf: ArrayLike | None = None,
) -> GeometricAugmenter:
    """The geometric design of Section 5.1: leaf coordinate x4, Eq. 26, zero-leaf
    (a, b, 0, ·, c, 0, 0), or through the point ``zero_leaf`` when given."""
    point = zero_leaf_point(a, b, c) if zero_leaf is None else zero_leaf
    return GeometricAugmenter(
        codistribution(), point, LEAF_COORDINATE, GeometricSettings(steps=steps, dh=dh),
        info=DesignInfo(ROBOT_NAME, TOOL_FRAME, "zxz"),
    )


def is_paper_robot(robot: Robot) -> bool:
    """Whether ``robot`` is POLYCRANK as ``load_robot("polycrank")`` loads it (the
    paper's problems and region D are stated in its coordinates)."""
    return robot.name == ROBOT_NAME


def is_paper_task(task: TaskMap) -> bool:
    """Whether ``task`` is the paper's: POLYCRANK's tool frame with a 6-D task (r = 1),
    where Eq. 26, Eq. 28, Table 1 and the geometric design of Section 5.1 apply."""
    return task.identity.robot == ROBOT_NAME and task.identity.frame == TOOL_FRAME and task.redundancy == REDUNDANCY


def paper_codistribution(task: TaskMap, leaf: int | Sequence[int] | None = None) -> FunctionCodistribution | None:
    """Eq. 26 in closed form where it applies: the paper's task, normalised on the
    paper's leaf coordinate x4 (``leaf`` None, 3 or (3,), 0-based); None elsewhere."""
    leaves = None if leaf is None else tuple(np.atleast_1d(leaf).tolist())
    if is_paper_task(task) and leaves in (None, (LEAF_COORDINATE,)):
        return codistribution()
    return None
