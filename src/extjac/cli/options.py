"""Options shared by the subcommands, and their conversion into the library's typed values.

The defaults and choices come from the library's own constants; the Namespace is
read here and in the command modules only, and the library gets typed values. The
command line is 1-based for joints and coordinates; the library's values are 0-based.
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import operator
import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path

import numpy as np

from .._io import check_output_paths
from ..augmenters.geometric import DH_METHODS, MAX_RK4_STEPS
from ..errors import Interrupted, InvalidValueError, OutputError
from ..inverses import DEFAULT_COND_MAX, MAX_DAMPING
from ..methods import METHOD_NAMES, MethodOptions
from ..paper import polycrank
from ..robot import Robot, load_robot
from ..solver import DEFAULT_GAMMA, DEFAULT_MAX_STEPS, DEFAULT_THETA_MAX, DEFAULT_TIME_BUDGET, DEFAULT_TOLERANCE
from ..solver.limit_checks import LIMIT_MODES
from ..task_maps import FrameTaskMap, TaskMap

__all__ = [
    "MAX_NUMBER_TEXT",
    "MAX_RK4_STEPS",
    "MAX_SEED",
    "MAX_SOLVER_STEPS",
    "MIN_RTOL",
    "ONE_BASED_OPTIONS",
    "Outputs",
    "add_method_options",
    "add_problem_options",
    "add_robot_options",
    "add_run_options",
    "check_output_directory",
    "check_output_files",
    "default_chart",
    "default_start",
    "integer_option",
    "interval",
    "is_numeric_value",
    "load_robot_of",
    "load_task",
    "method_options",
    "number",
    "one_based",
    "positive_option",
    "real_option",
    "task_of",
]

#: The longest text one number (or one end of an interval) may have on the command line
#: (characters): far above any number or expression typed by hand (``-3*pi/4``, a
#: float's 17 digits), far below what would overflow a float or exhaust the parser.
MAX_NUMBER_TEXT = 100
#: The largest seed (``--seed``) of the random maps and problem sets: a 32-bit seed.
MAX_SEED = 2**32 - 1
#: The largest ``--max-steps`` of a solve.
MAX_SOLVER_STEPS = 10**9
#: The smallest ``--rtol``: what the ODE solver can honour (100 machine epsilons;
#: below it, it raises the tolerance itself and warns).
MIN_RTOL = 100 * float(np.finfo(float).eps)

_OPS: dict[type, Callable[[float, float], float]] = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
}
_NAMES = {"pi": np.pi, "nan": np.nan, "inf": np.inf}


def _clip(text: str, width: int = 24) -> str:
    """``text`` shortened for a message."""
    return text if len(text) <= width else text[: width - 3] + "..."


def number(text: str) -> float:
    """A float from the command line; accepts ``pi`` and arithmetic such as ``-3*pi/4``.

    ``nan`` and ``inf`` are numbers here (the library refuses them where values must
    be finite, naming the parameter); the typed options (:func:`real_option`) refuse
    them at once.

    Raises:
        argparse.ArgumentTypeError: Not a number or an expression of numbers, ``pi``
            and ``+ - * /``, or longer than :data:`MAX_NUMBER_TEXT` characters.
    """
    accepted = "numbers, pi and + - * / are accepted"
    if len(text) > MAX_NUMBER_TEXT:
        raise argparse.ArgumentTypeError(
            f"not a number: {_clip(text)!r} ({len(text)} characters; the limit is {MAX_NUMBER_TEXT})")

    def ev(node: ast.expr) -> float:
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(
                node.value, bool):  # not True, not complex
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in _NAMES:
            return float(_NAMES[node.id])
        if isinstance(node, ast.BinOp) and type(node.op) in _OPS:
            return _OPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            return -ev(node.operand) if isinstance(node.op, ast.USub) else ev(node.operand)
        raise ValueError(text)

    try:
        return ev(ast.parse(text.strip(), mode="eval").body)
    except (SyntaxError, ValueError, ZeroDivisionError):
        raise argparse.ArgumentTypeError(f"not a number: {_clip(text)!r} ({accepted})") from None
    except (OverflowError, RecursionError, MemoryError):
        raise argparse.ArgumentTypeError(f"not a number: {_clip(text)!r} (too large or too deeply nested; "
                                         f"{accepted})") from None


def interval(text: str) -> tuple[float, float]:
    """``lo,hi`` for one coordinate (each end as :func:`number` reads it: ``-pi,pi``)."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected lo,hi for one coordinate, got {_clip(text)!r}")
    return number(parts[0]), number(parts[1])


def is_numeric_value(text: str) -> bool:
    """Whether a command-line word starting with ``-`` is a value (``-pi/2``, ``-1e-3``,
    ``-2,-1``) rather than an option: it reads as a number or an interval, or it starts
    like one (``-1,0,1``, ``-pi/0``: then the option's converter says what is wrong).

    Words starting with ``--`` are always options (or ``--`` itself).
    """
    if not text.startswith("-") or text.startswith("--"):
        return False
    if text[1:2] and (text[1] in "0123456789.(" or text[1:].startswith(tuple(_NAMES))):
        return True
    try:
        interval(text) if "," in text else number(text)
    except argparse.ArgumentTypeError:
        return False
    return True


def _range_words(low: float | None, low_open: bool, high: float | None, high_open: bool) -> str:
    """"positive and finite", "finite and at least 0", "finite and in [a, b)", ..."""
    if low == 0 and low_open and high is None:
        return "positive and finite"
    if high is None and low is not None:
        return f"finite and {'above' if low_open else 'at least'} {low:g}"
    if low is None and high is not None:
        return f"finite and {'below' if high_open else 'at most'} {high:g}"
    if low is None or high is None:
        return "finite"
    return f"finite and in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


def real_option(name: str, *, low: float | None = None, low_open: bool = False, high: float | None = None,
                high_open: bool = False) -> Callable[[str], float]:
    """The ``type=`` of a numeric option: :func:`number`, then finite and in range.

    Args:
        name: The parameter the option sets (the library's name, e.g. ``theta_max``),
            for the message; argparse puts the flag in front of it.
        low, high: The bounds (None: unbounded).
        low_open, high_open: Whether the bound itself is excluded.

    Returns:
        A converter raising :class:`argparse.ArgumentTypeError` with, e.g.,
        ``theta_max must be positive and finite, got -10``.
    """
    words = _range_words(low, low_open, high, high_open)

    def convert(text: str) -> float:
        value = number(text)
        bad = not np.isfinite(value)
        bad = bad or (low is not None and (value <= low if low_open else value < low))
        bad = bad or (high is not None and (value >= high if high_open else value > high))
        if bad:
            raise argparse.ArgumentTypeError(f"{name} must be {words}, got {value:g}")
        return value

    convert.__name__ = name
    return convert


def positive_option(name: str) -> Callable[[str], float]:
    """The ``type=`` of an option that must be a positive finite number (see :func:`real_option`)."""
    return real_option(name, low=0.0, low_open=True)


def integer_option(name: str, minimum: int | None = None, maximum: int | None = None) -> Callable[[str], int]:
    """The ``type=`` of an integer option: decimal digits (or an integral number such as
    ``1e6``), in [minimum, maximum].

    Raises (from the converter):
        argparse.ArgumentTypeError: ``name must be an integer``, ``name must be at
            least 1, got 0``, ``name must be at most ..., got ...``.
    """

    def convert(text: str) -> int:
        if len(text) > MAX_NUMBER_TEXT:
            raise argparse.ArgumentTypeError(
                f"{name} must be an integer, got {_clip(text)!r} ({len(text)} characters; the limit is "
                f"{MAX_NUMBER_TEXT})")
        try:
            value = int(text)
        except ValueError:
            try:
                real = number(text)
            except argparse.ArgumentTypeError:
                real = float("nan")
            if not (np.isfinite(real) and real.is_integer()):
                raise argparse.ArgumentTypeError(f"{name} must be an integer, got {_clip(text)!r}") from None
            value = int(real)
        if minimum is not None and value < minimum:
            raise argparse.ArgumentTypeError(f"{name} must be at least {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise argparse.ArgumentTypeError(f"{name} must be at most {maximum}, got {value}")
        return value

    convert.__name__ = name
    return convert


#: The options that take 1-based joint coordinates {Namespace attribute: option}:
#: checked against the robot's n by :func:`load_task`, before any work.
ONE_BASED_OPTIONS = {"leaf": "--leaf", "basis_coordinates": "--basis-coordinates"}


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    """--robot, --frame, --chart, --lock, --package-dir, --tip."""
    parser.add_argument(
        "--robot",
        default="polycrank",
        metavar="SPEC",
        help="'polycrank', an example-robot-data name (panda, ur5, ...) or a URDF path (default: polycrank)",
    )
    parser.add_argument("--frame", default=None, help="task frame (default: 'tool' or the model's last frame)")
    parser.add_argument(
        "--chart",
        default=None,
        help="orientation chart: log (rotation vector), position, zxz (the paper's) or another intrinsic Euler "
             "sequence (default: zxz for POLYCRANK's tool, the paper's task; log otherwise, singular nowhere)",
    )
    parser.add_argument(
        "--lock",
        nargs="+",
        action="extend",
        default=None,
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
    parser.add_argument(
        "--tip",
        default=None,
        metavar="FRAME",
        help="keep only the joints from the base to this frame, lock the others at the reference "
             "configuration; the default task frame (e.g. baxter's left_gripper)",
    )


def load_robot_of(args: argparse.Namespace) -> Robot:
    """The robot the robot options describe."""
    return load_robot(args.robot, tip=args.tip, lock_joints=args.lock or (), package_dirs=args.package_dir)


def task_of(args: argparse.Namespace, robot: Robot) -> FrameTaskMap:
    """The task the robot options describe, on ``robot``."""
    chart = default_chart(robot, args.frame) if args.chart is None else args.chart
    return FrameTaskMap(robot, args.frame, chart)


def load_task(args: argparse.Namespace) -> tuple[Robot, FrameTaskMap]:
    """The robot and the task the robot options describe; the 1-based coordinate
    options (:data:`ONE_BASED_OPTIONS`) are checked against the robot's n here.

    Raises:
        InvalidValueError: A coordinate option outside 1..n (``--leaf must be in 1..7, got 0``).
    """
    robot = load_robot_of(args)
    for dest, option in ONE_BASED_OPTIONS.items():
        value = getattr(args, dest, None)
        if value is not None:
            one_based(value if isinstance(value, (list, tuple)) else [value], robot.nx, option)
    return robot, task_of(args, robot)


def default_chart(robot: Robot, frame: str | None) -> str:
    """The chart without --chart: the paper's ZXZ on its task, else ``log``, whose only
    singularity is at rotations by π from the target (the Euler charts have gimbal
    locks at common poses, e.g. a tool pointing down)."""
    paper = polycrank.is_paper_robot(robot) and (frame or robot.default_frame) == polycrank.TOOL_FRAME
    return "zxz" if paper else "log"


def default_start(robot: Robot, task: TaskMap) -> np.ndarray:
    """Where a run starts without --x0: Problem 1's x0 on POLYCRANK, else the task's
    reference configuration (regular for the task, inside the joint limits)."""
    if polycrank.is_paper_robot(robot):
        return np.array(polycrank.PROBLEM_1.x0)
    return np.array(task.reference)


def add_problem_options(p: argparse.ArgumentParser) -> None:
    """--problem, --x0, --target, --gamma, --theta-max."""
    p.add_argument("--problem", choices=sorted(polycrank.PROBLEMS), default=None,
                   help="the paper's POLYCRANK problem (default 1)")
    p.add_argument("--x0", type=number, nargs="+", default=None, metavar="X", help="initial configuration (rad)")
    p.add_argument("--target", type=number, nargs="+", default=None, metavar="Y",
                   help="target task point: position (m), then chart angles (rad)")
    p.add_argument("--gamma", type=positive_option("gamma"), default=DEFAULT_GAMMA,
                   help=f"convergence gain (default {DEFAULT_GAMMA:g})")
    p.add_argument("--theta-max", type=positive_option("theta_max"), default=DEFAULT_THETA_MAX,
                   help=f"length of the run in theta (default {DEFAULT_THETA_MAX:g})")


def add_method_options(p: argparse.ArgumentParser) -> None:
    """The settings of the named methods (:class:`~extjac.methods.MethodOptions`) and
    the solver's limits."""
    defaults = MethodOptions()
    p.add_argument("--leaf", type=integer_option("leaf"), default=None, metavar="J",
                   help="geometric: 1-based leaf coordinate (default x4 for polycrank, else automatic)")
    p.add_argument("--zero-leaf", type=number, nargs="+", default=None, metavar="C",
                   help="geometric: a point of the zero-leaf (default: the paper's for polycrank)")
    p.add_argument("--dh", choices=DH_METHODS, default=defaults.dh,
                   help=f"geometric: Dh by central differences or forward sensitivity (default {defaults.dh})")
    p.add_argument("--steps", type=integer_option("steps", 1, MAX_RK4_STEPS), default=defaults.steps,
                   help="geometric: RK4 steps of the characteristic equation where RK4 is used (large "
                        "batches; one solver step uses Chebyshev collocation)")
    p.add_argument("--seed", type=integer_option("seed", 0, MAX_SEED), default=defaults.seed,
                   help=f"seed of the nonoptimal random map (default {defaults.seed})")
    p.add_argument("--cond-max", type=real_option("cond_max", low=1.0, low_open=True), default=DEFAULT_COND_MAX,
                   help=f"condition number counted as singular (> 1, default {DEFAULT_COND_MAX:g})")
    p.add_argument("--damping", type=real_option("damping", low=0.0, high=MAX_DAMPING), default=defaults.damping,
                   help="pinv: damped least squares with this lambda (default 0: off; breaks J J# = I)")
    p.add_argument("--max-steps", type=integer_option("max_steps", 1, MAX_SOLVER_STEPS), default=DEFAULT_MAX_STEPS,
                   help=f"largest number of solver steps (default {DEFAULT_MAX_STEPS})")
    p.add_argument("--time-budget", type=positive_option("time_budget"), default=DEFAULT_TIME_BUDGET,
                   help=f"wall-clock budget of the command's work, set-up included (s, default "
                        f"{DEFAULT_TIME_BUDGET:g})")


def add_run_options(p: argparse.ArgumentParser) -> None:
    """--tolerance and --limits: what a run must achieve to be ``completed``."""
    p.add_argument("--tolerance", type=positive_option("tolerance"), default=DEFAULT_TOLERANCE,
                   help=f"task error (m and rad) a run must end within (default {DEFAULT_TOLERANCE:g})")
    p.add_argument("--limits", choices=LIMIT_MODES, default=LIMIT_MODES[0],
                   help="joint limits: report a motion that leaves them (default), clamp the motion, or ignore them")


def method_help(default: str) -> str:
    """The help of a --method option."""
    return f"{', '.join(METHOD_NAMES)}, or an augmenter FILE.json (default {default})"


def method_options(args: argparse.Namespace) -> MethodOptions:
    """The :class:`~extjac.methods.MethodOptions` of the method options (0-based leaf)."""
    return MethodOptions(
        seed=args.seed,
        cond_max=args.cond_max,
        leaf=None if args.leaf is None else args.leaf - 1,
        zero_leaf=None if args.zero_leaf is None else tuple(args.zero_leaf),
        dh=args.dh,
        steps=args.steps,
        damping=args.damping,
    )


def one_based(values: Sequence[int], n: int, option: str) -> list[int]:
    """1-based joint coordinates from the command line as the library's 0-based ones.

    Raises:
        InvalidValueError: A value outside 1..n, naming the option and the 1-based range.
    """
    bad = [v for v in values if not 1 <= v <= n]
    if bad:
        raise InvalidValueError(f"{option} must be in 1..{n} (1-based joint coordinates), "
                                f"got {', '.join(str(v) for v in bad)}")
    return [v - 1 for v in values]


def check_output_files(**files: str | None) -> None:
    """Refuse, before any work, outputs that cannot be written as asked.

    Args:
        files: {option name with underscores: path or None}.

    Raises:
        OutputError: A path is empty, in a missing directory, a device, a FIFO, a
            directory, or the same file as another output (see
            :func:`extjac._io.check_output_paths`).
    """
    check_output_paths({"--" + option.replace("_", "-"): path for option, path in files.items()})


def check_output_directory(option: str, path: str) -> Path:
    """Refuse, before any work, an output directory that cannot be created or written.

    Nothing is created: the directory (and its missing parents) is made by the command.

    Args:
        option: The option, for the message (``--out``).
        path: The directory.

    Returns:
        The directory as a :class:`~pathlib.Path`.

    Raises:
        OutputError: The path is empty, exists and is not a directory, or its nearest
            existing ancestor is not a writable directory.
    """
    if not path.strip():
        raise OutputError(f"{option}: the path is empty; give a directory name")
    folder = Path(path).expanduser()
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{option} {path}: exists and is not a directory; give a directory")
    ancestor = folder
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"cannot create output directory {path}: {ancestor} is not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"cannot create output directory {path}: {ancestor} is not writable")
    return folder


class Outputs:
    """The files a command was asked to write, and those written so far.

    An interruption (Ctrl-C, or SIGTERM/SIGHUP, which :func:`extjac.cli.main.main`
    raises as a :class:`KeyboardInterrupt`) inside :meth:`interruptible` becomes an
    :class:`~extjac.errors.Interrupted` that names both lists. The writers are atomic,
    so a file is either complete or untouched.

    Example::

        outputs = Outputs("extjac solve", args.plot, args.animate)
        with outputs.interruptible():
            ...
            outputs.wrote(args.plot)
    """

    def __init__(self, what: str, *paths: str | None) -> None:
        """Args:
            what: The command (``extjac solve``), for the message.
            paths: The output files asked for (None: not asked for).
        """
        self.what = what
        self.asked = [str(p) for p in paths if p]
        self.written: list[str] = []

    def wrote(self, path: str | os.PathLike) -> str:
        """Record ``path`` as written; returns it as text."""
        text = os.fspath(path)
        self.written.append(text)
        return text

    @contextlib.contextmanager
    def interruptible(self) -> Iterator[None]:
        """Turn a :class:`KeyboardInterrupt` into an :class:`~extjac.errors.Interrupted`."""
        try:
            yield
        except KeyboardInterrupt:
            done = set(self.written)
            raise Interrupted(self.what, written=self.written,
                              not_written=[p for p in self.asked if p not in done]) from None
