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
        over_d = e["over_D"]
        if over_d.get("error") is None:
            by = ", ".join(f"{k} steps: {v:.3g}" for k, v in over_d["error_by_steps"].items())
            d_text = f"not converged ({by}): characteristics near the faces of D blow up"
        else:
            d_text = f"{over_d['error']:.6g} ({over_d['relative_error']:.4g})"
        m = e["over_middle_of_D"]
        lines.append(f"  {design:<12s} over D: {d_text}")
        lines.append(f"  {'':<12s} over the middle half of D: {m['error']:.6g} ({m['relative_error']:.4g})")
    lines += ["", "Repeatability: |x - x0| after each loop of a 5 cm circle (rad)"]
    for label, r in results["repeatability"].items():
        lines.append(f"  {label:<12s}" + " ".join(f"{d:9.2e}" for d in r["drift"]))
    lines += ["", "Files:"] + [f"  {k:<24s} {v}" for k, v in results["files"].items()]
    lines.append(f"\nTotal wall time {results['wall_time']:.1f} s")
    return "\n".join(lines)
