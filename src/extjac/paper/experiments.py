"""The paper's experiments on POLYCRANK, end to end: ``extjac reproduce``.

:func:`reproduce` fits the variational design (not the printed coefficients),
builds the geometric design, and solves Problems 1 and 2 with the pseudo-inverse,
both designs and the non-optimal extended Jacobian (γ = 1, θmax = 10, continuous
system). It compares Table 1, Eq. 28 and ‖Δω‖ with the paper, computes the
approximation error E(h) of both designs, runs the repeatability experiment (a
closed circle tracked five times), and writes the figures, the animation pages and
``results.json`` into an output directory. Each step is a function of its own.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._io import ensure_directory, to_jsonable, write_json_atomic
from ..augmenters import (
    GeometricAugmenter,
    MonomialBasis,
    VariationalFit,
    fit_variational,
    nonoptimal_augmenter,
)
from ..augmenters.polynomial import NONOPTIMAL_SEED
from ..cyclic import RepeatOptions, RepeatResult, circle, repeat
from ..errors import Interrupted
from ..inverses import ExtendedJacobian, PseudoInverse, RightInverse
from ..robot import Robot, load_robot
from ..solver import SolveOptions, Trajectory, solve
from ..task_maps import FrameTaskMap, TaskMap
from . import polycrank as pc
from .foliation import foliation_comparison

__all__ = ["ALGORITHMS", "repeatability", "reproduce"]

#: The paper's four algorithms (Table 1 columns), in its order.
ALGORITHMS = ("pinv", "geometric", "variational", "nonoptimal")

#: What :func:`reproduce` writes, in order (the animation pages unless turned off).
OUTPUT_FILES = ("variational.json", "problem1.png", "problem2.png", "repeatability.png",
                "animation_problem1.html", "animation_problem2.html", "results.json")

Say = Callable[[str], None]


def repeatability(
    task: TaskMap, inverses: Mapping[str, RightInverse], x0: ArrayLike, radius: float = 0.05, period: float = 10.0,
    cycles: int = 5,
) -> dict[str, RepeatResult]:
    """Track a horizontal circle of the tool ``cycles`` times from x0 with each inverse."""
    path = circle(task, x0, radius, period)
    options = RepeatOptions(samples_per_cycle=50)
    return {label: repeat(task, inverse, x0, path, cycles, options) for label, inverse in inverses.items()}


def reproduce(
    out_dir: str | Path = "extjac-out",
    *,
    animation: bool = True,
    progress: Say | None = None,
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
    files: dict[str, str] = {}
    expected = [f for f in OUTPUT_FILES if animation or not f.startswith("animation")]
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


def _reproduce(out_dir: Path, animation: bool, say: Say, files: dict[str, str]) -> dict[str, Any]:
    started = time.perf_counter()
    out = ensure_directory(out_dir)
    robot = load_robot(pc.ROBOT_NAME)
    task = FrameTaskMap(robot, pc.TOOL_FRAME, "zxz")

    say("fitting the variational design over D (Ritz method, graded Gauss-Legendre)")
    fit = fit_variational(task, pc.region_d(), MonomialBasis.full(7, 2), codistribution=pc.codistribution())
    files["variational_augmenter"] = str(fit.augmenter.save(out / "variational.json"))
    geometric = pc.geometric_augmenter()
    inverses = paper_inverses(task, fit, geometric)
    table, trajectories = table1(task, inverses, say)

    say("repeatability: a circle of radius 5 cm tracked 5 times")
    rep = repeatability(task, {k: inverses[k] for k in ("pinv", "geometric", "variational")}, pc.PROBLEM_1.x0)
    foliation = foliation_comparison(task, fit, geometric, {p: table[p]["pinv"]["velocity_norm"] for p in table},
                                     lambda invs: repeatability(task, invs, pc.PROBLEM_1.x0), say)
    say("figures")
    write_figures(out, trajectories, rep, files)
    if animation:
        write_animations(out, robot, trajectories, files, say)

    from .report_page import REPORT_PAGE, write_report_page

    files["report"] = str(out / REPORT_PAGE)
    results = {
        "table1": table,
        "eq28": eq28_comparison(fit),
        "delta_omega_norm": {
            name: {"geometric": table[name]["geometric"]["delta_omega_norm"], "paper": pc.DELTA_OMEGA_NORM[name]}
            for name in table
        },
        "approximation_error": approximation_errors(foliation),
        "foliation": foliation,
        "fit": {k: v for k, v in fit.to_dict().items() if k != "coefficients"},
        "repeatability": {k: v.to_dict() for k, v in rep.items()},
        "files": files,
        "wall_time": time.perf_counter() - started,
    }
    write_report_page(results, out)
    write_json_atomic(out / "results.json", to_jsonable(results))
    files["results"] = str(out / "results.json")
    return results


def paper_inverses(task: TaskMap, fit: VariationalFit, geometric: GeometricAugmenter) -> dict[str, RightInverse]:
    """The paper's four algorithms, by Table 1 column."""
    return {
        "pinv": PseudoInverse(),
        "geometric": ExtendedJacobian(geometric),
        "variational": ExtendedJacobian(fit.augmenter, name="variational"),
        "nonoptimal": ExtendedJacobian(nonoptimal_augmenter(task, NONOPTIMAL_SEED), name="nonoptimal"),
    }


def eq28_comparison(fit: VariationalFit) -> dict[str, dict[str, Any]]:
    """Each fitted coefficient beside the printed Eq. 28 (0 where Eq. 28 has none)."""
    printed = pc.EQ28_COEFFICIENTS
    fitted = dict(zip(fit.augmenter.basis.names, fit.augmenter.coefficients[0].tolist(), strict=True))
    return {
        name: {
            "fitted": value,
            "printed": printed.get(name, 0.0),
            "relative_difference": (value / printed[name] - 1) if name in printed else None,
        }
        for name, value in fitted.items()
    }


def table1(
    task: TaskMap, inverses: Mapping[str, RightInverse], say: Say
) -> tuple[dict[str, dict[str, Any]], dict[str, dict[str, Trajectory]]]:
    """Problems 1 and 2 with every algorithm: Table 1's rows and the trajectories."""
    codist = pc.codistribution()
    table1 = SolveOptions(gamma=pc.TABLE1_GAMMA, theta_max=pc.TABLE1_THETA_MAX)
    table: dict[str, dict[str, Any]] = {}
    trajectories: dict[str, dict[str, Trajectory]] = {}
    for problem in pc.PROBLEMS.values():
        table[problem.name], trajectories[problem.name] = {}, {}
        for label, inverse in inverses.items():
            say(f"Problem {problem.name}: {label}")
            traj = solve(task, inverse, problem.x0, problem.target, table1)
            trajectories[problem.name][label] = traj
            w = codist.value(traj.x[[0, -1]])
            paper = pc.TABLE1[problem.name][label]
            table[problem.name][label] = {
                "velocity_norm": traj.velocity_norm,
                "paper": paper,
                "relative_difference": traj.velocity_norm / paper - 1,
                "status": traj.status.value,
                "final_task_error": traj.final_task_error,
                "delta_omega_norm": float(np.linalg.norm(w[1] - w[0])),
                "wall_time": traj.wall_time,
            }
    return table, trajectories


def approximation_errors(foliation: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """E(h) of the paper's two designs over D and over the middle half of D (from the
    foliation comparison, which computes them for every design)."""
    return {
        label: {"over_D": foliation[key]["over_D"], "over_middle_of_D": foliation[key]["middle_of_D"]}
        for label, key in (("variational", "variational"), ("geometric", "paper_foliation"))
    }


def write_figures(out: Path, trajectories: Mapping[str, Mapping[str, Trajectory]],
                  rep: Mapping[str, RepeatResult], files: dict[str, str]) -> None:
    """Figs 3–4 (one per problem) and the repeatability figure."""
    from ..viz.plots import plot_repeatability, plot_trajectories

    for name, trajs in trajectories.items():
        path = out / f"problem{name}.png"
        plot_trajectories(trajs, path, title=f"Problem {name}: joint trajectories and squared joint speed (γ = 1)")
        files[f"figure_problem{name}"] = str(path)
    path = out / "repeatability.png"
    plot_repeatability({k: v.drift for k, v in rep.items()}, path,
                       title="Repeatability: joint drift after each loop of a 5 cm circle (POLYCRANK)")
    files["figure_repeatability"] = str(path)


def write_animations(out: Path, robot: Robot, trajectories: Mapping[str, Mapping[str, Trajectory]],
                     files: dict[str, str], say: Say) -> None:
    """One meshcat page per problem with every algorithm."""
    from ..viz.meshcat import write_animation_html

    for name, trajs in trajectories.items():
        say(f"animation of Problem {name}")
        path = out / f"animation_problem{name}.html"
        write_animation_html(robot, trajs, path, frame=pc.TOOL_FRAME)
        files[f"animation_problem{name}"] = str(path)
