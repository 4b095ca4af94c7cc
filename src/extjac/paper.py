"""The paper's experiments on POLYCRANK, end to end: ``extjac reproduce``.

:func:`reproduce` fits the variational design (not the printed coefficients),
builds the geometric design, and solves Problems 1 and 2 with the pseudo-inverse,
both designs and the non-optimal extended Jacobian (γ = 1, θmax = 10, continuous
system). It compares Table 1, Eq. 28 and ‖Δω‖ with the paper, computes the
approximation error E(h) of both designs, runs the repeatability experiment (a
closed circle tracked five times), and writes the figures, the animation pages and
``results.json`` into an output directory.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from . import polycrank as pc
from ._io import ensure_directory, to_jsonable, write_json_atomic

__all__ = ["ALGORITHMS", "reproduce", "repeatability", "format_report"]

#: The paper's four algorithms (Table 1 columns), in its order.
ALGORITHMS = ("pinv", "geometric", "variational", "nonoptimal")


def repeatability(task, inverses: dict, x0, radius: float = 0.05, period: float = 10.0, cycles: int = 5) -> dict:
    """Track a horizontal circle of the tool ``cycles`` times from x0 with each inverse.

    Returns:
        {label: :class:`~extjac.cyclic.RepeatResult`}.
    """
    from .cyclic import circle, repeat

    path = circle(task, x0, radius, period)
    return {label: repeat(task, inverse, x0, path, cycles, samples_per_cycle=50) for label, inverse in inverses.items()}


def _geometric_error_over(aug, region, rule) -> dict:
    """E(h) of the geometric design, checked for convergence in the RK4 step count."""
    from .augmenters.variational import approximation_error

    codist = pc.codistribution()
    coarse = approximation_error(aug.with_dh("sensitivity"), codist, region, rule)
    fine = approximation_error(aug.with_dh("sensitivity").with_steps(2 * aug.steps), codist, region, rule)
    converged = abs(fine.error / coarse.error - 1) < 1e-2
    return {
        "error": fine.error if converged else None,
        "relative_error": fine.relative_error if converged else None,
        "converged": converged,
        "error_by_steps": {str(aug.steps): coarse.error, str(2 * aug.steps): fine.error},
        "points": fine.points,
    }


def reproduce(
    out_dir: str | Path = "extjac-out",
    *,
    animation: bool = True,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the paper's experiments and write figures, animations and ``results.json``.

    Args:
        out_dir: Output directory (created if missing).
        animation: Also write the meshcat animation pages.
        progress: Called with a short message before each stage.

    Returns:
        Every number reported, as written to ``results.json`` (plus ``files``).

    Raises:
        Interrupted: On Ctrl-C, naming the files written and not written; every file
            is written atomically, so earlier outputs are never half-overwritten.
    """
    from .errors import Interrupted

    files: dict[str, str] = {}
    expected = ["variational.json", "problem1.png", "problem2.png", "repeatability.png"]
    expected += ["animation_problem1.html", "animation_problem2.html"] if animation else []
    expected.append("results.json")
    stage = ["starting"]

    def say(message: str) -> None:
        stage[0] = message
        if progress is not None:
            progress(message)

    try:
        return _reproduce(Path(out_dir), animation, say, files)
    except KeyboardInterrupt:
        done = {Path(p).name for p in files.values()}
        raise Interrupted(f"extjac reproduce ({stage[0]})", sorted(done),
                          [name for name in expected if name not in done]) from None


def _reproduce(out_dir: Path, animation: bool, say: Callable[[str], None], files: dict[str, str]) -> dict[str, Any]:
    from .augmenters.polynomial import MonomialBasis
    from .augmenters.variational import approximation_error, fit_variational
    from .inverses import ExtendedJacobian, PseudoInverse
    from .methods import make_inverse
    from .quadrature import GradedGaussRule, Region
    from .robot import load_robot
    from .solver import solve
    from .task_maps import FrameTaskMap
    from .viz.plots import plot_repeatability, plot_trajectories

    started = time.perf_counter()
    out = ensure_directory(out_dir)

    robot = load_robot("polycrank")
    task = FrameTaskMap(robot, pc.TOOL_FRAME, "zxz")
    D = pc.region_d()

    say("fitting the variational design over D (Ritz method, graded Gauss-Legendre)")
    fit = fit_variational(task, D, MonomialBasis.full(7, 2), codistribution=pc.codistribution())
    files["variational_augmenter"] = str(fit.augmenter.save(out / "variational.json"))
    fitted = fit.augmenter.coefficients_by_name()
    eq28 = {
        name: {
            "fitted": value,
            "printed": pc.EQ28_COEFFICIENTS.get(name, 0.0),
            "relative_difference": (value / pc.EQ28_COEFFICIENTS[name] - 1) if name in pc.EQ28_COEFFICIENTS else None,
        }
        for name, value in fitted.items()
    }

    geometric = pc.geometric_augmenter()
    inverses = {
        "pinv": PseudoInverse(),
        "geometric": ExtendedJacobian(geometric),
        "variational": ExtendedJacobian(fit.augmenter, name="variational"),
        "nonoptimal": make_inverse("nonoptimal", task),
    }

    table: dict[str, dict[str, Any]] = {}
    trajectories: dict[str, dict[str, Any]] = {}
    codist = pc.codistribution()
    for problem in pc.PROBLEMS.values():
        table[problem.name] = {}
        trajectories[problem.name] = {}
        for label, inverse in inverses.items():
            say(f"Problem {problem.name}: {label}")
            traj = solve(task, inverse, problem.x0, problem.target, gamma=1.0, theta_max=10.0)
            trajectories[problem.name][label] = traj
            w = codist.value(traj.x[[0, -1]])
            paper = pc.TABLE1[problem.name][label]
            table[problem.name][label] = {
                "velocity_norm": traj.velocity_norm,
                "paper": paper,
                "relative_difference": traj.velocity_norm / paper - 1,
                "status": traj.status,
                "final_task_error": traj.final_task_error,
                "delta_omega_norm": float(np.linalg.norm(w[1] - w[0])),
                "wall_time": traj.wall_time,
            }

    say("approximation error E(h) of both designs")
    middle = Region(D.lower + 0.25 * D.widths, D.upper - 0.25 * D.widths)
    rule = GradedGaussRule(order=3, layers=3, ratio=0.3, smooth_order=3)
    errors = {
        "variational": {
            "over_D": {"error": fit.error, "relative_error": fit.relative_error, "points": fit.system.n_points},
            "over_middle_of_D": _as_dict(approximation_error(fit.augmenter, codist, middle, rule)),
        },
        "geometric": {
            "over_D": _geometric_error_over(geometric, D, rule),
            "over_middle_of_D": _as_dict(approximation_error(geometric, codist, middle, rule)),
        },
    }

    say("repeatability: a circle of radius 5 cm tracked 5 times")
    rep = repeatability(task, {k: inverses[k] for k in ("pinv", "geometric", "variational")}, pc.PROBLEM_1.x0)

    say("figures")
    for name, trajs in trajectories.items():
        path = out / f"problem{name}.png"
        plot_trajectories(trajs, path, title=f"Problem {name}: joint trajectories and squared joint speed (γ = 1)")
        files[f"figure_problem{name}"] = str(path)
    path = out / "repeatability.png"
    plot_repeatability({k: v.drift for k, v in rep.items()}, path,
                       title="Repeatability: joint drift after each loop of a 5 cm circle (POLYCRANK)")
    files["figure_repeatability"] = str(path)

    if animation:
        from .viz.meshcat import write_animation_html

        for name, trajs in trajectories.items():
            say(f"animation of Problem {name}")
            path = out / f"animation_problem{name}.html"
            write_animation_html(robot, trajs, path, frame=pc.TOOL_FRAME)
            files[f"animation_problem{name}"] = str(path)

    results = {
        "table1": table,
        "eq28": eq28,
        "delta_omega_norm": {
            name: {"geometric": table[name]["geometric"]["delta_omega_norm"], "paper": pc.DELTA_OMEGA_NORM[name]}
            for name in table
        },
        "approximation_error": errors,
        "fit": {k: v for k, v in fit.summary().items() if k != "coefficients"},
        "repeatability": {k: v.summary() for k, v in rep.items()},
        "files": files,
    }
    results["wall_time"] = time.perf_counter() - started
    write_json_atomic(out / "results.json", to_jsonable(results))
    files["results"] = str(out / "results.json")
    return results


def _as_dict(err) -> dict:
    return {"error": err.error, "relative_error": err.relative_error, "points": err.points}


def format_report(results: dict[str, Any]) -> str:
    """The printed report of :func:`reproduce`."""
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
    lines += ["", "Eq. 28: fitted (Ritz over D) vs printed coefficients", f"{'monomial':>10s}{'fitted':>14s}{'printed':>12s}{'rel. diff':>11s}"]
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
