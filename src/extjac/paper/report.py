"""The printed report of ``extjac reproduce``: Table 1 and Eq. 28 beside the paper's,
the page closeness, E(h) of both designs, the repeatability experiment, the files."""

from __future__ import annotations

from typing import Any

from .experiments import ALGORITHMS

__all__ = ["format_report"]


def format_report(results: dict[str, Any]) -> str:
    """The printed report of :func:`extjac.paper.experiments.reproduce`'s results."""
    lines = ["Table 1: velocity norms, integral of |dx/dtheta|^2 over [0, 10] (gamma = 1)", ""]
    head = f"{'':10s}" + "".join(f"{a:>30s}" for a in ALGORITHMS)
    lines.append(head)
    sub = f"{'':10s}" + "".join(f"{'extjac':>10s}{'paper':>10s}{'diff':>10s}" for _ in ALGORITHMS)
    lines.append(sub)
    for name, row in results["table1"].items():
        cells = "".join(
            f"{row[a]['velocity_norm']:10.6f}{row[a]['paper']:10.6f}{100 * row[a]['relative_difference']:+9.3f}%"
            for a in ALGORITHMS
        )
        lines.append(f"Problem {name:2s}" + cells)
    lines.append("(the paper's non-optimal map was random and unpublished: only its order of magnitude compares)")
    lines += ["", "Eq. 28: fitted (Ritz over D) vs printed coefficients",
              f"{'monomial':>10s}{'fitted':>14s}{'printed':>12s}{'rel. diff':>11s}"]
    for name, c in results["eq28"].items():
        rel = "" if c["relative_difference"] is None else f"{c['relative_difference']:11.2e}"
        if c["relative_difference"] is None and abs(c["fitted"]) < 1e-9:
            continue
        lines.append(f"{name:>10s}{c['fitted']:14.6f}{c['printed']:12.6f}{rel}")
    lines.append("(monomials absent from Eq. 28 come out below 1e-9 and are not listed)")
    lines += ["", "Page closeness |omega(x(10)) - omega(x0)| along the geometric trajectory"]
    for name, d in results["delta_omega_norm"].items():
        lines.append(f"  Problem {name}: {d['geometric']:.6f}   (paper {d['paper']:.6f})")
    lines += ["", "Approximation error E(h) = integral of |Dh - omega|^2 (relative to the integral of |omega|^2)"]
    for design, e in results["approximation_error"].items():
        over_d, m = e["over_D"], e["over_middle_of_D"]
        lines.append(f"  {design:<12s} over D: {over_d['error']:.6g} ({over_d['relative_error']:.4g})")
        lines.append(f"  {'':<12s} over the middle half of D: {m['error']:.6g} ({m['relative_error']:.4g})")
    lines += _foliation_lines(results["foliation"])
    lines += ["", "Repeatability: |x - x0| after each loop of a 5 cm circle (rad)"]
    for label, r in results["repeatability"].items():
        lines.append(f"  {label:<12s}" + " ".join(f"{d:9.2e}" for d in r["drift"]))
    lines += ["", "Files:"] + [f"  {k:<24s} {v}" for k, v in results["files"].items()]
    lines.append(f"\nTotal wall time {results['wall_time']:.1f} s")
    return "\n".join(lines)


def _foliation_lines(f: dict[str, Any]) -> list[str]:
    """The paper's foliation, the optimised one and the variational design side by side."""
    names = {"paper_foliation": "paper's foliation", "optimised_foliation": "optimised", "variational": "variational"}
    opt = f["optimisation"]
    q = opt["quadrature_error"]
    lines = ["", "Beyond the paper: the foliation of least E(h) over the middle half of D "
             f"(L-BFGS-B on the zero-leaf, {opt['optimiser']['evaluations']} evaluations, {opt['wall_time']:.1f} s: "
             f"{opt['status']}; E changes by {max(q.values()):.1e} on a finer rule or with twice the RK4 steps)",
             f"  zero-leaf {[round(v, 4) for v in opt['initial_foliation']['zero_leaf']]} -> "
             f"{[round(v, 4) for v in opt['optimised_foliation']['zero_leaf']]}",
             f"{'':24s}" + "".join(f"{names[k]:>20s}" for k in names)]

    def row(label: str, value: Any) -> None:
        lines.append(f"  {label:<22s}" + "".join(f"{value(f[k]):>20s}" for k in names))

    row("E(h), middle half of D", lambda e: f"{e['middle_of_D']['error']:.6g}")
    row("distribution error", lambda e: "-" if e["middle_of_D"]["distribution_error"] is None
        else f"{e['middle_of_D']['distribution_error']:.4g}")
    row("E(h) over D", lambda e: f"{e['over_D']['error']:.6g}")
    row("  points left out", lambda e: f"{e['over_D']['excluded_fraction']:.3g}")
    row("  rule change", lambda e: "-" if "quadrature_difference" not in e["over_D"]
        else f"{e['over_D']['quadrature_difference']:.1e}")
    row("  relative", lambda e: f"{e['over_D']['relative_error']:.4g}")
    for p in ("1", "2"):
        row(f"Problem {p} velocity norm", lambda e, p=p: f"{e['table1'][p]['velocity_norm']:.6f}")
        row(f"Problem {p} |delta omega|", lambda e, p=p: f"{e['table1'][p]['delta_omega_norm']:.6f}")
    row("circle: largest drift", lambda e: f"{e['repeatability']['largest_drift']:.2e}")
    row("circle: velocity norm", lambda e: f"{e['repeatability']['velocity_norm']:.6f}")
    pinv = f["pinv_velocity_norm"]
    lines.append(f"  (pseudo-inverse: Problem 1 {pinv['1']:.6f}, Problem 2 {pinv['2']:.6f}; the distribution error "
                 "is the mean sum of sin^2 of the angles between the null spaces of [J; Dh] and of J)")
    return lines
