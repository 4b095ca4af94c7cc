"""The numbers the paper prints for POLYCRANK: Eq. 28's coefficients, Table 1's velocity
norms and Section 5.3's ‖Δω‖, to compare extjac's own results with."""

from __future__ import annotations

__all__ = ["DELTA_OMEGA_NORM", "EQ28_COEFFICIENTS", "TABLE1", "TABLE1_GAMMA", "TABLE1_THETA_MAX"]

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

#: ‖ω(x(θmax)) − ω(x0)‖ along the geometric design's trajectory (Section 5.3).
DELTA_OMEGA_NORM = {"1": 0.490342, "2": 0.62882}
