"""The ``extjac`` command line.

Each subcommand is a function ``cmd_NAME(args) -> int`` registered in
:func:`get_parser`; :func:`main` runs one and turns every :class:`ExtjacError` into
one line on stderr and exit code 2 (argparse does the same for malformed options).
"""

from __future__ import annotations

import argparse
import ast
import json
import operator
import sys
from collections.abc import Sequence

import numpy as np

from ._io import to_jsonable
from .errors import ExtjacError

__all__ = ["get_parser", "main", "EXIT_BAD_INPUT", "EXIT_INCOMPLETE"]

#: Exit codes: bad input (nothing computed), and a computation that stopped early
#: (a singularity, a step or time limit) whose results are still printed.
EXIT_BAD_INPUT = 2
EXIT_INCOMPLETE = 3
EXIT_INTERRUPTED = 130


def _add_robot_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--robot",
        default="polycrank",
        metavar="SPEC",
        help="'polycrank', an example-robot-data name (panda, ur5, ...) or a URDF path (default: polycrank)",
    )
    parser.add_argument("--frame", default=None, help="task frame (default: 'tool' or the model's last frame)")
    parser.add_argument(
        "--chart",
        default="zxz",
        help="orientation chart: position, zxz (the paper's), or another intrinsic Euler sequence",
    )
    parser.add_argument(
        "--lock",
        nargs="+",
        default=(),
        metavar="JOINT",
        help="joints to lock at the reference configuration (e.g. Panda's fingers)",
    )
    parser.add_argument(
        "--package-dir",
        action="append",
        default=None,
        metavar="DIR",
        help="directory for package:// URIs of a URDF (repeatable)",
    )


def _load_task_map(args):
    from .robot import load_robot
    from .task_maps import FrameTaskMap

    robot = load_robot(args.robot, lock_joints=args.lock, package_dirs=args.package_dir)
    return robot, FrameTaskMap(robot, args.frame, args.chart)


def _finite_or_none(values: np.ndarray) -> list:
    return [float(v) if np.isfinite(v) else None for v in values]


_OPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}


def number(text: str) -> float:
    """A float from the command line; accepts ``pi`` and arithmetic such as ``3*pi/4``."""

    def ev(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in ("pi", "nan", "inf"):
            return {"pi": np.pi, "nan": np.nan, "inf": np.inf}[node.id]
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            return -ev(node.operand) if isinstance(node.op, ast.USub) else ev(node.operand)
        raise ValueError(text)

    try:
        return ev(ast.parse(text.strip(), mode="eval").body)
    except (SyntaxError, ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(f"not a number: {text!r} (numbers, pi and + - * / are accepted)") from None


def cmd_info(args) -> int:
    """Describe a robot: dof, joints, frames, and the redundancy of a task."""
    robot, task = _load_task_map(args)
    info = {
        "robot": robot.name,
        "source": robot.source,
        "dof": robot.nx,
        "nq": robot.nq,
        "joints": robot.joint_names,
        "lower_limits": _finite_or_none(robot.lower_limits),
        "upper_limits": _finite_or_none(robot.upper_limits),
        "locked_joints": list(robot.locked_joints),
        "joint_map": "identity" if robot.joint_map.is_identity else robot.joint_map.matrix,
        "frames": robot.frame_names,
        "frame": task.frame,
        "chart": task.chart.name,
        "task_dim": task.m,
        "redundancy": task.redundancy,
    }
    if args.json:
        print(json.dumps(to_jsonable(info)))
        return 0
    print(f"robot      {info['robot']}  ({info['source']})")
    print(f"dof        {info['dof']} (nq = {info['nq']})")
    print("joints     " + ", ".join(info["joints"]))
    if info["locked_joints"]:
        print("locked     " + ", ".join(info["locked_joints"]))
    if robot.joint_map.is_identity:
        print("joint map  x = q")
    else:
        print("joint map  x = T q + c with T =")
        for row in robot.joint_map.matrix:
            print("             " + " ".join(f"{v:4g}" for v in row))
    print(f"frames     {len(info['frames'])}: " + ", ".join(info["frames"]))
    print(f"task       frame {task.frame!r}, chart {task.chart.name!r}: m = {task.m}")
    print(f"redundancy r = n - m = {robot.nx} - {task.m} = {task.redundancy}"
          + ("  (no redundancy: every method is the plain inverse)" if task.redundancy == 0 else ""))
    return 0


def _problem(args, robot, task):
    """(problem name, x0, target) from --problem / --x0 / --target."""
    from . import polycrank as pc
    from .errors import InvalidValueError

    if args.problem is not None:
        if robot.name != "polycrank":
            raise InvalidValueError(f"--problem is one of the paper's POLYCRANK problems; robot is {robot.name!r}: give --x0 and --target")
        problem = pc.PROBLEMS[args.problem]
        name, x0, target = problem.name, problem.x0, problem.target
    elif args.target is None and robot.name == "polycrank" and args.x0 is None:
        problem = pc.PROBLEM_1
        name, x0, target = problem.name, problem.x0, problem.target
    else:
        if args.target is None:
            raise InvalidValueError(f"--target is required (task dimension {task.m}: position, then {task.chart.name} angles)")
        name = "custom"
        x0 = robot.x_reference if args.x0 is None else args.x0
        target = args.target
    if args.x0 is not None:
        x0 = args.x0
    if args.target is not None:
        target = args.target
    if args.x0 is not None or args.target is not None:
        name = "custom" if args.problem is None else f"{name} (modified)"
    return name, np.asarray(x0, dtype=float), np.asarray(target, dtype=float)


def _check_output_files(args, *options: str) -> None:
    """Refuse, before any work, output files whose directory does not exist."""
    from pathlib import Path

    from .errors import OutputError

    for option in options:
        target_file = getattr(args, option)
        if target_file is not None and not Path(target_file).expanduser().resolve().parent.is_dir():
            raise OutputError(f"--{option} {target_file}: directory {Path(target_file).parent} does not exist")


def _delta_omega(robot, task, traj):
    """‖ω(x(θ_end)) − ω(x0)‖ (the paper's page-closeness measure), or None if ω is undefined."""
    from . import polycrank as pc
    from .codistribution import TaskCodistribution
    from .errors import ExtjacError

    if task.redundancy < 1:
        return None
    try:
        if robot.name == "polycrank" and task.frame == pc.TOOL_FRAME and task.redundancy == 1:
            codist = pc.codistribution()
        else:
            codist = TaskCodistribution(task)
        w = codist.value(traj.x[[0, -1]])
    except ExtjacError:
        return None
    return float(np.linalg.norm(w[1] - w[0]))


def cmd_solve(args) -> int:
    """Solve one inverse-kinematics problem with one method."""
    from . import polycrank as pc
    from .solver import solve

    _check_output_files(args, "plot", "animate")
    robot, task = _load_task_map(args)
    name, x0, target = _problem(args, robot, task)
    inverse = _inverse_for(args, args.method, task)
    traj = solve(
        task, inverse, x0, target, gamma=args.gamma, theta_max=args.theta_max,
        discrete=args.discrete, step=args.step, rtol=args.rtol, **_limits(args),
    )
    out = {"problem": name, "robot": robot.name, "frame": task.frame, "chart": task.chart.name}
    out.update(traj.summary())
    out["method"] = args.method
    delta = _delta_omega(robot, task, traj)
    if delta is not None:
        out["delta_omega_norm"] = delta
    column = {"pinv": "pinv", "eq28": "variational", "nonoptimal": "nonoptimal", "geometric": "geometric"}.get(
        args.method)
    paper = None
    if (robot.name == "polycrank" and name in pc.TABLE1 and column and not traj.discrete
            and args.gamma == 1.0 and args.theta_max == 10.0):
        paper = pc.TABLE1[name][column]
        out["paper_velocity_norm"] = paper
        out["relative_difference"] = traj.velocity_norm / paper - 1.0
    if args.plot:
        from .viz.plots import plot_trajectories

        out["plot"] = str(plot_trajectories({args.method: traj}, args.plot,
                                            title=f"{robot.name}, problem {name}: {args.method}"))
    if args.animate:
        from .viz.meshcat import write_animation_html

        out["animation"] = str(write_animation_html(robot, {args.method: traj}, args.animate, frame=task.frame))
    code = 0 if traj.status == "completed" else EXIT_INCOMPLETE
    if code:
        print(f"extjac: stopped early: {traj.message}", file=sys.stderr)
    if args.json:
        print(json.dumps(to_jsonable(out)))
        return code
    print(f"robot {robot.name}, frame {task.frame!r}, chart {task.chart.name!r}; problem {name}; method {args.method}")
    print(f"status            {traj.status}: {traj.message}")
    print(f"velocity norm     {traj.velocity_norm:.6f}" + (
        f"   (paper {paper:.6f}, {100 * out['relative_difference']:+.3f} %)" if paper is not None else ""))
    print(f"task error        {traj.initial_task_error:.3e} -> {traj.final_task_error:.3e}")
    if delta is not None:
        ref = pc.DELTA_OMEGA_NORM.get(name) if args.method == "geometric" and paper is not None else None
        print(f"|delta omega|     {delta:.6f}" + (f"   (paper {ref:.6f})" if ref else ""))
    print("x final           " + " ".join(f"{v:.6f}" for v in traj.x_final))
    print(f"wall time         {traj.wall_time:.3f} s ({traj.n_evaluations} evaluations)")
    for key in ("plot", "animation"):
        if key in out:
            print(f"{key:<17s} {out[key]}")
    return code


def _interval(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected lo,hi for one coordinate, got {text!r}")
    return number(parts[0]), number(parts[1])


def _fit_region(args, robot):
    """The region of a fit: --region, or D for POLYCRANK, or a box around a configuration."""
    from . import polycrank as pc
    from .errors import InvalidValueError
    from .quadrature import Region

    if args.region is not None:
        if len(args.region) != robot.nx:
            raise InvalidValueError(
                f"--region: expected {robot.nx} intervals lo,hi (one per joint coordinate), got {len(args.region)}"
            )
        lo, hi = zip(*args.region)
        return Region(lo, hi)
    if robot.name == "polycrank" and args.center is None:
        return pc.region_d()
    center = robot.x_reference if args.center is None else np.asarray(args.center, dtype=float)
    if center.shape != (robot.nx,):
        raise InvalidValueError(f"--center: expected {robot.nx} values, got {center.size}")
    limits = (robot.lower_limits, robot.upper_limits) if robot.joint_map.is_identity else (None, None)
    return Region.around(center, args.half_width, *limits)


def cmd_fit(args) -> int:
    """Fit an augmenting map by the variational (Ritz) method and save it."""
    from pathlib import Path

    from . import polycrank as pc
    from .augmenters.polynomial import MonomialBasis
    from .augmenters.variational import fit_variational
    from .codistribution import TaskCodistribution
    from .errors import InvalidValueError
    from .quadrature import get_rule

    out_path = Path(args.out)
    _check_output_files(args, "out")
    robot, task = _load_task_map(args)
    region = _fit_region(args, robot)
    if args.degree < 1:
        raise InvalidValueError(f"--degree must be at least 1, got {args.degree}")
    basis = MonomialBasis.full(robot.nx, args.degree, coordinates=args.basis_coordinates)
    leaf = None if args.leaf is None else [j - 1 for j in args.leaf]
    closed = robot.name == "polycrank" and task.frame == "tool" and task.redundancy == 1
    use_closed = args.omega == "closed-form" or (args.omega == "auto" and closed and leaf in (None, [3]))
    if use_closed and not closed:
        raise InvalidValueError("--omega closed-form is Eq. 26, for POLYCRANK's tool frame with a 6-D task only")
    codist = pc.codistribution() if use_closed else TaskCodistribution(task, leaf=leaf)
    rule = get_rule(args.rule, args.points)
    try:
        fit = fit_variational(task, region, basis, rule, codistribution=codist, progress=True)
    except KeyboardInterrupt:
        from .errors import Interrupted

        raise Interrupted("extjac fit", not_written=[str(out_path)]) from None
    fit.augmenter.save(out_path)
    summary = {"robot": robot.name, "frame": task.frame, "degree": args.degree, "out": str(out_path),
               "omega": "Eq. 26 (closed form)" if use_closed else "from the task Jacobian",
               "leaf": [j + 1 for j in codist.leaf]}
    summary.update(fit.summary())
    if args.json:
        print(json.dumps(to_jsonable(summary)))
        return 0
    print(f"fitted {len(basis)} monomials of degree <= {args.degree} for robot {robot.name!r}, frame {task.frame!r}")
    print(f"region     {region}")
    print(f"rule       {fit.system.rule}, {fit.system.n_points} points, {fit.wall_time:.2f} s")
    print(f"E(h)       {fit.error:.6g}  (relative to the integral of |omega|^2: {fit.relative_error:.6g})")
    print(f"cond(M)    {fit.condition:.3g}")
    coefficients = fit.augmenter.coefficients_by_name()
    paper = pc.EQ28_COEFFICIENTS if (robot.name == "polycrank" and args.degree == 2 and args.region is None
                                     and args.center is None and use_closed) else None
    header = f"{'monomial':>10s} {'coefficient':>14s}" + (f" {'Eq. 28':>12s} {'rel. diff':>10s}" if paper else "")
    print(header)
    for name, value in coefficients.items():
        if isinstance(value, list):
            print(f"{name:>10s} " + " ".join(f"{v:14.6g}" for v in value))
            continue
        line = f"{name:>10s} {value:14.6g}"
        if paper:
            ref = paper.get(name)
            line += f" {ref:12.6g} {value / ref - 1:10.2e}" if ref else f" {0:12g} {'':>10s}"
        print(line)
    print(f"saved      {out_path}")
    return 0


def _progress_printer(enabled: bool = True):
    """Progress lines on stderr ("[  3.2 s] fitting ..."), so stdout stays clean for --json."""
    import time

    started = time.perf_counter()

    def say(message: str) -> None:
        if enabled:
            print(f"[{time.perf_counter() - started:6.1f} s] {message}", file=sys.stderr, flush=True)

    return say


def cmd_reproduce(args) -> int:
    """The paper's experiments on POLYCRANK: Table 1, Eq. 28, figures, animation."""
    from .paper import format_report, reproduce

    results = reproduce(args.out, animation=not args.no_animation, progress=_progress_printer(not args.quiet))
    if args.json:
        print(json.dumps(to_jsonable(results)))
    else:
        print(format_report(results))
    return 0


def cmd_animate(args) -> int:
    """Solve one problem with several methods and animate them (static HTML or live)."""
    from ._io import ensure_directory
    from .errors import InvalidValueError
    from .solver import solve
    from .viz.meshcat import serve_animation, write_animation_html

    if not args.serve and args.out is None:
        raise InvalidValueError("give --out FILE.html for a static page, or --serve for a live viewer")
    robot, task = _load_task_map(args)
    name, x0, target = _problem(args, robot, task)
    trajectories = {}
    for method in args.methods:
        inverse = _inverse_for(args, method, task)
        trajectories[method] = solve(task, inverse, x0, target, gamma=args.gamma, theta_max=args.theta_max)
    options = {"frame": task.frame, "layout": args.layout}
    if args.serve:
        scene = serve_animation(robot, trajectories, **options)
        print(f"meshcat viewer at {scene.url} (Ctrl-C to stop)", flush=True)
        try:
            import time

            time.sleep(args.serve_seconds if args.serve_seconds is not None else 1e9)
        except KeyboardInterrupt:
            pass
        finally:
            scene.close()
        return 0
    from pathlib import Path

    ensure_directory(Path(args.out).parent)
    path = write_animation_html(robot, trajectories, args.out, **options)
    summary = {"problem": name, "out": str(path), "methods": list(trajectories),
               "status": {k: t.status for k, t in trajectories.items()}}
    print(json.dumps(summary) if args.json else f"wrote {path}")
    return 0


def _inverse_for(args, method, task):
    from .methods import make_inverse

    return make_inverse(
        method, task, seed=args.seed, cond_max=args.cond_max,
        leaf=None if args.leaf is None else args.leaf - 1, zero_leaf=args.zero_leaf, dh=args.dh, steps=args.steps,
        damping=args.damping,
    )


def _limits(args) -> dict:
    return {"max_steps": args.max_steps, "time_budget": args.time_budget}


def _add_method_options(p) -> None:
    p.add_argument("--leaf", type=int, default=None, metavar="J",
                   help="geometric: 1-based leaf coordinate (default x4 for polycrank, else automatic)")
    p.add_argument("--zero-leaf", type=number, nargs="+", default=None, metavar="C",
                   help="geometric: a point of the zero-leaf (default: the paper's for polycrank)")
    p.add_argument("--dh", choices=["fd", "sensitivity"], default="fd",
                   help="geometric: Dh by central differences or forward sensitivity (default fd)")
    p.add_argument("--steps", type=int, default=16, help="geometric: RK4 steps of the characteristic equation where RK4 is used (large "
                        "batches; one solver step uses Chebyshev collocation)")
    from .methods import NONOPTIMAL_SEED

    p.add_argument("--seed", type=int, default=NONOPTIMAL_SEED,
                   help=f"seed of the nonoptimal random map (default {NONOPTIMAL_SEED})")
    p.add_argument("--cond-max", type=number, default=1e8, help="condition number counted as singular")
    p.add_argument("--damping", type=number, default=0.0,
                   help="pinv: damped least squares with this lambda (default 0: off; breaks J J# = I)")
    p.add_argument("--max-steps", type=int, default=100_000, help="largest number of solver steps")
    p.add_argument("--time-budget", type=number, default=600.0, help="wall-clock budget of a solve (s)")


def _add_problem_options(p) -> None:
    p.add_argument("--problem", choices=["1", "2"], default=None, help="the paper's POLYCRANK problem (default 1)")
    p.add_argument("--x0", type=number, nargs="+", default=None, metavar="X", help="initial configuration (rad)")
    p.add_argument("--target", type=number, nargs="+", default=None, metavar="Y",
                   help="target task point: position (m), then chart angles (rad)")
    p.add_argument("--gamma", type=number, default=1.0, help="convergence gain (default 1)")
    p.add_argument("--theta-max", type=number, default=10.0, help="length of the run in theta (default 10)")


def cmd_repeat(args) -> int:
    """Track a closed task-space path several times and report the joint drift per cycle."""
    from . import polycrank as pc
    from ._validation import as_points
    from .cyclic import circle, repeat

    _check_output_files(args, "plot")
    robot, task = _load_task_map(args)
    if args.x0 is not None:
        x0 = np.asarray(args.x0, dtype=float)
    elif robot.name == "polycrank":
        x0 = np.array(pc.PROBLEM_1.x0)
    else:
        x0 = robot.x_reference
    as_points(x0, task.n, "x0")  # checked here, before circle() evaluates k(x0)
    path = circle(task, x0, args.radius, args.period, args.normal)
    results = {}
    for method in args.method:
        results[method] = repeat(task, _inverse_for(args, method, task), x0, path, args.cycles, gamma=args.gamma,
                                 **_limits(args))
    out = {"robot": robot.name, "frame": task.frame, "chart": task.chart.name, "path": args.path,
           "radius": args.radius, "period": args.period, "cycles": args.cycles, "x0": x0.tolist(),
           "methods": {m: r.summary() for m, r in results.items()}}
    if args.plot:
        from .viz.plots import plot_repeatability

        out["plot"] = str(plot_repeatability({m: r.drift for m, r in results.items()}, args.plot,
                                             title=f"{robot.name}: drift after each loop of a {args.radius:g} m circle"))
    code = 0 if all(r.status == "completed" for r in results.values()) else EXIT_INCOMPLETE
    for m, r in results.items():
        if r.status != "completed":
            print(f"extjac: stopped early ({m}): {r.trajectory.message}", file=sys.stderr)
    if args.json:
        print(json.dumps(to_jsonable(out)))
        return code
    print(f"robot {robot.name}, frame {task.frame!r}: {args.cycles} loops of a {args.radius:g} m circle "
          f"(period {args.period:g})")
    print(f"{'method':<14s} {'status':<10s} {'velocity norm':>14s}  distance from the start after each cycle (rad)")
    for m, r in results.items():
        print(f"{m:<14s} {r.status:<10s} {r.velocity_norm:14.6f}  " + " ".join(f"{d:.2e}" for d in r.drift))
    if "plot" in out:
        print(f"plot {out['plot']}")
    return code


def get_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``extjac`` command."""
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="extjac",
        description="Repeatable inverse kinematics: extended Jacobian algorithms that approximate the pseudo-inverse.",
    )
    parser.add_argument("--version", action="version", version=f"extjac {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("info", help="describe a robot and the redundancy of a task")
    _add_robot_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("solve", help="solve an inverse-kinematics problem with one method")
    _add_robot_options(p)
    _add_problem_options(p)
    p.add_argument("--method", default="pinv", metavar="METHOD",
                   help="pinv, eq28, nonoptimal, geometric, or an augmenter FILE.json (default pinv)")
    _add_method_options(p)
    p.add_argument("--discrete", action="store_true", help="use the discrete algorithm (Eq. 3)")
    p.add_argument("--step", type=number, default=1.0, help="theta step of the discrete algorithm (default 1)")
    p.add_argument("--rtol", type=number, default=1e-10, help="relative tolerance of the ODE solver")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="also draw the joint trajectories")
    p.add_argument("--animate", default=None, metavar="FILE.html", help="also write a static meshcat animation")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_solve)

    p = sub.add_parser("fit", help="fit an augmenting map by the variational (Ritz) method")
    _add_robot_options(p)
    p.add_argument("--degree", type=int, default=2, help="highest degree of the monomial basis (default 2)")
    p.add_argument("--basis-coordinates", type=int, nargs="+", default=None, metavar="J",
                   help="1-based coordinates the monomials use (default all)")
    p.add_argument("--region", type=_interval, nargs="+", default=None, metavar="LO,HI",
                   help="the box of joint space, one lo,hi per coordinate (default: D for polycrank)")
    p.add_argument("--center", type=number, nargs="+", default=None, metavar="X",
                   help="centre of the default box (default: the robot's reference configuration)")
    p.add_argument("--half-width", type=number, default=0.5, help="half-width of the default box (rad, default 0.5)")
    p.add_argument("--rule", choices=["graded", "sobol", "gauss"], default="graded", help="quadrature rule")
    p.add_argument("--points", type=int, default=None, help="points of the sobol rule (or gauss size)")
    p.add_argument("--leaf", type=int, nargs="+", default=None, metavar="J",
                   help="1-based leaf coordinates normalising omega (default: x4 for polycrank, else automatic)")
    p.add_argument("--omega", choices=["auto", "closed-form", "task"], default="auto",
                   help="omega from Eq. 26 (polycrank) or from the task Jacobian (default auto)")
    p.add_argument("--out", required=True, help="where to save the augmenter (JSON)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser("reproduce", help="the paper's experiments: Table 1, Eq. 28, figures, animation")
    p.add_argument("--out", default="extjac-out", help="output directory (default ./extjac-out)")
    p.add_argument("--no-animation", action="store_true", help="skip the meshcat animation pages")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("repeat", help="track a closed task path several times and report the joint drift")
    _add_robot_options(p)
    p.add_argument("--path", choices=["circle"], default="circle", help="the closed task path (default circle)")
    p.add_argument("--radius", type=number, default=0.05, help="circle radius (m, default 0.05)")
    p.add_argument("--period", type=number, default=10.0, help="theta-length of one loop (default 10)")
    p.add_argument("--normal", type=number, nargs=3, default=(0.0, 0.0, 1.0), metavar=("NX", "NY", "NZ"),
                   help="normal of the circle's plane (default 0 0 1: horizontal)")
    p.add_argument("--cycles", type=int, default=5, help="number of loops (default 5)")
    p.add_argument("--x0", type=number, nargs="+", default=None, metavar="X",
                   help="start configuration (default: Problem 1's for polycrank, else the reference)")
    p.add_argument("--gamma", type=number, default=1.0, help="gain of the error feedback (default 1)")
    p.add_argument("--method", nargs="+", default=["pinv"], metavar="METHOD",
                   help="one or more of pinv, eq28, nonoptimal, geometric, FILE.json (default pinv)")
    _add_method_options(p)
    p.add_argument("--plot", default=None, metavar="FILE.png", help="draw the drift per cycle")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_repeat)

    p = sub.add_parser("animate", help="animate several methods on one problem with meshcat")
    _add_robot_options(p)
    _add_problem_options(p)
    p.add_argument("--methods", nargs="+", default=["pinv", "eq28"], metavar="METHOD",
                   help="methods to show (default: pinv eq28)")
    _add_method_options(p)
    p.add_argument("--layout", choices=["overlay", "side-by-side"], default="overlay",
                   help="semi-transparent copies in one place, or copies side by side")
    p.add_argument("--out", default=None, metavar="FILE.html", help="write a self-contained static page")
    p.add_argument("--serve", action="store_true", help="start a meshcat server on 127.0.0.1 and play")
    p.add_argument("--serve-seconds", type=number, default=None, help=argparse.SUPPRESS)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_animate)

    from .bench.run import build_parser as bench_parser

    p = sub.add_parser("bench", help="benchmark against TRAC-IK, the Robotics Toolbox, pink, IKPy, Pinocchio")
    bench_parser(p)
    p.set_defaults(func=cmd_bench)
    return parser


def cmd_bench(args) -> int:
    """``extjac bench``: the benchmarks of extjac.bench.run (needs the ``bench`` extra)."""
    import warnings

    from ._io import to_jsonable, write_json_atomic
    from .bench.run import format_report, run

    _check_output_files(args, "json")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the peers' deprecation notes are not ours
        results = run(args)
    print(format_report(results))
    write_json_atomic(args.json, to_jsonable(results))
    print(f"wrote {args.json}", file=sys.stderr)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (0 success, 2 bad input)."""
    import warnings

    from .errors import ExtjacWarning

    parser = get_parser()
    args = parser.parse_args(argv)

    def show(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        print(f"extjac: warning: {text}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("once", ExtjacWarning)
            warnings.showwarning = show
            return args.func(args)
    except ExtjacError as exc:
        from .errors import Interrupted

        message = " ".join(str(exc).split())
        if isinstance(exc, Interrupted):
            print(f"extjac: {message}", file=sys.stderr)
            return EXIT_INTERRUPTED
        print(f"extjac: error: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("extjac: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    raise SystemExit(main())
