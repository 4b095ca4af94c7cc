r"""Known tasks: what generic code may know of a registered robot's task, asked by name.

A :class:`KnownTask` is a task someone has studied: a robot and a frame with their
default chart, problems (and the default start), the region a fit integrates over, the
leaf coordinates and zero-leaf of the designs, ω in closed form (Eq. 26 on POLYCRANK),
its own named methods and the values published for it. The command line and the
designs ask :func:`known_task` / :func:`known_task_of` for these defaults instead of
testing which robot they are given; where the answer is None they use the generic
defaults (the task's regular reference configuration, ω from the task Jacobian, ...).

Registering is cheap: :func:`register_task` takes the robot's and the frame's names and
a function that builds the :class:`KnownTask` on first use, so ``import extjac`` (which
registers the paper's POLYCRANK, :mod:`extjac.paper`) loads nothing heavy.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

if TYPE_CHECKING:
    import numpy as np

    from .codistribution import Codistribution
    from .inverses import RightInverse
    from .quadrature.region import Region
    from .task_maps.base import TaskMap

__all__ = [
    "KnownTask",
    "Problem",
    "PublishedValues",
    "closed_form_codistribution",
    "known_task",
    "known_task_of",
    "known_tasks",
    "register_task",
]


class Problem(NamedTuple):
    """A point-to-point inverse-kinematics problem of a known task.

    Attributes:
        name: Its name ("1", "2").
        x0: Initial configuration, in x (rad), shape (n,).
        target: Desired task point y_d: position (m), then the chart's angles (rad).
    """

    name: str
    x0: np.ndarray
    target: np.ndarray


@dataclass(frozen=True)
class PublishedValues:
    """Values published for a known task, printed beside extjac's own.

    Attributes:
        source: Where they are printed (e.g. "Table 1").
        gamma: The gain γ of the published runs.
        theta_max: Their length in θ.
        velocity_norms: ∫‖dx/dθ‖² dθ of the continuous runs, by problem then method name.
        delta_omega_norms: ‖ω(x(θmax)) − ω(x0)‖, by method name then problem.
        fit_label: The name of the published fitted map (e.g. "Eq. 28").
        fit_degree: Its degree.
        fit_coefficients: Its coefficients by monomial name (absent monomials are zero).
    """

    source: str
    gamma: float
    theta_max: float
    velocity_norms: Mapping[str, Mapping[str, float]]
    delta_omega_norms: Mapping[str, Mapping[str, float]]
    fit_label: str
    fit_degree: int
    fit_coefficients: Mapping[str, float]

    def velocity_norm(self, problem: str, method: str, gamma: float, theta_max: float) -> float | None:
        """The published velocity norm of a continuous run of ``problem`` with ``method``
        at this γ and θmax; None where the run is not one of the published."""
        if gamma != self.gamma or theta_max != self.theta_max:
            return None
        return self.velocity_norms.get(problem, {}).get(method)


#: How a named method of a known task makes its right inverse: (task, MethodOptions).
MethodFactory = Callable[["TaskMap", Any], "RightInverse"]


@dataclass(frozen=True, eq=False)
class KnownTask:
    """What generic code needs to know of a registered task.

    The robot-level facts (problems, start, region) hold for any task of the robot; the
    task-level ones (chart, leaf, ω, zero-leaf, methods, published values) for the task
    of :attr:`frame` with :attr:`redundancy` (:meth:`applies_to`).

    Attributes:
        name: How messages name it ("the paper's POLYCRANK").
        robot: The robot's name, as :func:`~extjac.robot.load_robot` gives it.
        frame: The task's frame.
        redundancy: The task's r (task dimension n − r).
        chart: The default chart of the task.
        problems: Its problems by name.
        default_problem: The problem run when none is named (its x0 is the default start).
        region: The default region of a fit, and why (``region_reason``).
        region_reason: Said of :attr:`region` ("the paper's region D").
        geometric_region: The default region of a geometric design (None: :attr:`region`).
        geometric_region_reason: Said of :attr:`geometric_region`.
        leaf: The leaf coordinates (0-based) ω is normalised on.
        leaf_reason: Said of :attr:`leaf` ("the paper's x4").
        zero_leaf: A point of the geometric design's zero-leaf, shape (n,).
        omega: Builds ω in closed form on :attr:`leaf` (None: none known).
        omega_name: The closed form's name ("Eq. 26").
        omega_scope: Where the closed form applies, said when it is asked for elsewhere.
        methods: The task's own named methods (e.g. ``eq28``), each a factory
            (task, MethodOptions) → RightInverse.
        compare_methods: The methods an animation compares by default.
        target_near_start: Whether a run without a target may go to one invented near
            its start (False: a problem's target, or the caller's).
        published: Values published for the task (None: none).
    """

    name: str
    robot: str
    frame: str
    redundancy: int
    chart: str
    problems: Mapping[str, Problem]
    default_problem: str
    region: Region
    region_reason: str
    leaf: tuple[int, ...]
    leaf_reason: str
    zero_leaf: np.ndarray
    geometric_region: Region | None = None
    geometric_region_reason: str = ""
    omega: Callable[[], Codistribution] | None = None
    omega_name: str = ""
    omega_scope: str = ""
    methods: Mapping[str, MethodFactory] = field(default_factory=dict)
    compare_methods: tuple[str, ...] = ()
    target_near_start: bool = False
    published: PublishedValues | None = None

    @property
    def start(self) -> np.ndarray:
        """The default start: the default problem's x0 (a copy)."""
        return self.problems[self.default_problem].x0.copy()

    def applies_to(self, task: TaskMap) -> bool:
        """Whether ``task`` is this task: its robot, its frame and its redundancy."""
        identity = task.identity
        return (identity.robot, identity.frame, task.redundancy) == (self.robot, self.frame, self.redundancy)


_TASKS: dict[tuple[str, str], Callable[[], KnownTask]] = {}


def register_task(robot: str, frame: str, load: Callable[[], KnownTask]) -> None:
    """Register the known task of ``robot``'s ``frame``; ``load()`` builds it when first
    asked for (it may import what it needs then; it should return the same object each time).

    Raises:
        InvalidValueError: A name that is not a non-empty string, or a task registered already.
    """
    if not all(isinstance(s, str) and s for s in (robot, frame)):
        from .errors import InvalidValueError

        raise InvalidValueError(f"a known task needs a robot and a frame name, got {robot!r}, {frame!r}")
    if (robot, frame) in _TASKS:
        from .errors import InvalidValueError

        raise InvalidValueError(f"the task of robot {robot!r}, frame {frame!r} is registered already")
    _TASKS[(robot, frame)] = load


def _load(key: tuple[str, str]) -> KnownTask:
    """The registered task of ``key``, built; it must say it is that robot's and frame's."""
    task = _TASKS[key]()
    if (task.robot, task.frame) != key:
        from .errors import InvalidValueError

        raise InvalidValueError(f"the task registered for robot {key[0]!r}, frame {key[1]!r} is "
                                f"{task.robot!r}, {task.frame!r}")
    return task


def known_tasks() -> tuple[KnownTask, ...]:
    """Every registered task, in the order registered."""
    return tuple(_load(key) for key in _TASKS)


def known_task(robot: str | Any, frame: str | None = None) -> KnownTask | None:
    """The known task of a robot (a name, or anything with a ``name``, e.g. a
    :class:`~extjac.robot.Robot`): of its ``frame``, or without one, the first registered
    for the robot (for the robot-level facts: problems, start, region). None if unknown."""
    name = robot if isinstance(robot, str) else getattr(robot, "name", None)
    for key in _TASKS:
        if key[0] == name and (frame is None or key[1] == frame):
            return _load(key)
    return None


def known_task_of(task: TaskMap) -> KnownTask | None:
    """The known task that ``task`` is (:meth:`KnownTask.applies_to`), or None."""
    known = known_task(task.identity.robot, task.identity.frame)
    return known if known is not None and known.applies_to(task) else None


def closed_form_codistribution(task: TaskMap, leaf: int | Sequence[int] | None = None) -> Codistribution | None:
    """ω in closed form where a known task has one: ``task`` is that task and ``leaf``
    (0-based; None, an integer or a sequence) is its leaf; None elsewhere."""
    import numpy as np

    known = known_task_of(task)
    if known is None or known.omega is None:
        return None
    leaves = None if leaf is None else tuple(int(j) for j in np.atleast_1d(leaf))
    return known.omega() if leaves in (None, known.leaf) else None
