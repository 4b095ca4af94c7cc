r"""What a fit runs on, decided once: the region, ω and its leaf coordinates, the rule.

:func:`plan_fit` takes a task and the caller's choices (:class:`PlanOptions`: any of a
region, a centre, a half-width, leaf coordinates, ω's source, a rule) and decides the
rest, saying what and why in a frozen :class:`FitPlan`:

* the region: the given one; else a known task's (:mod:`extjac.known_tasks`; the
  paper's D on POLYCRANK, the middle half of D for a geometric design on its task);
  else the box centre ± half-width clipped to the joint limits, centred on the given
  centre or the task's regular reference configuration;
* the half-width: the given one; else :data:`DEFAULT_HALF_WIDTH`, halved up to
  :data:`HALVINGS` times while the box is not regular for any leaf choice (each
  half-width tried and why it failed is kept);
* the leaf coordinates: the given ones; else a known task's (ω in closed form where it
  has one: Eq. 26 on the paper's x4); else the choice that stays best conditioned over
  the region and passes its inspection (:func:`~extjac.augmenters.region_check.regular_codistribution`);
* the rule (variational fits): the given one; else the graded Gauss rule, unless it
  would exceed :data:`MAX_DEFAULT_RULE_POINTS` over the coordinates ω depends on, then
  :data:`DEFAULT_SOBOL_POINTS` Sobol points.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, NamedTuple

import numpy as np

from ..codistribution import Codistribution, TaskCodistribution
from ..errors import CodistributionError, InvalidValueError, NoRegularLeafError, RegionError
from ..known_tasks import KnownTask, PublishedValues, closed_form_codistribution, known_task, known_task_of, known_tasks
from ..leaf_choice import LeafChoice, leaf_names
from ..quadrature import RULE_NAMES, GradedGaussRule, QuadratureRule, Region, SobolRule, get_rule
from ..task_maps import RobotTask
from .region_check import RegionReport, RegularCodistribution, inspect_region, regular_codistribution

__all__ = [
    "DEFAULT_DEGREE",
    "DEFAULT_HALF_WIDTH",
    "DEFAULT_SOBOL_POINTS",
    "DESIGNS",
    "HALVINGS",
    "MAX_DEFAULT_RULE_POINTS",
    "OMEGA_CHOICES",
    "Decision",
    "FitPlan",
    "HalfWidthTry",
    "PlanOptions",
    "plan_fit",
]

#: Where ω comes from: Eq. 26-like closed forms where known, else the task (auto), or one of them.
OMEGA_CHOICES = ("auto", "closed-form", "task")
#: What a fit designs.
DESIGNS = ("variational", "geometric")
#: Degree of the monomial basis of a variational fit.
DEFAULT_DEGREE = 2
#: Half-width (rad) of the default box around the centre.
DEFAULT_HALF_WIDTH = 0.5
#: How many times the default half-width is halved while the box is not regular
#: (0.5 → 0.0625 rad at most).
HALVINGS = 3
#: Largest size of the default (graded Gauss) rule: a tensor rule over the d
#: coordinates ω depends on has 6^d points or more (Eq. 28's: 4.7e6 for d = 5);
#: beyond this the default is a Sobol rule.
MAX_DEFAULT_RULE_POINTS = 1 << 23
#: Points of that Sobol rule, unless given.
DEFAULT_SOBOL_POINTS = 1 << 16


@dataclass(frozen=True)
class PlanOptions:
    """The caller's choices for a fit; None (or ``"auto"``) leaves a choice to :func:`plan_fit`.

    Attributes:
        region: The box D (None: chosen).
        center: Centre of the default box, shape (n,) (None: chosen); stored as a tuple.
        half_width: Half-width of the default box (rad; None: chosen).
        leaf: 0-based leaf coordinates, as many as the redundancy (None: chosen); a tuple.
        omega: One of :data:`OMEGA_CHOICES`.
        rule: A quadrature rule's name (None: chosen); variational fits only.
        points: Points of the rule (Sobol points, or the Gauss rule's size).
        degree: Degree of the monomial basis (None: :data:`DEFAULT_DEGREE`).
        design: One of :data:`DESIGNS`.

    Raises:
        InvalidValueError: ``omega`` or ``design`` not one of their choices.
    """

    region: Region | None = None
    center: tuple[float, ...] | None = None
    half_width: float | None = None
    leaf: tuple[int, ...] | None = None
    omega: str = OMEGA_CHOICES[0]
    rule: str | None = None
    points: int | None = None
    degree: int | None = None
    design: str = DESIGNS[0]

    def __post_init__(self) -> None:
        """Check the choices and store sequences as tuples."""
        for name, choices in (("omega", OMEGA_CHOICES), ("design", DESIGNS)):
            if getattr(self, name) not in choices:
                raise InvalidValueError(f"{name} must be one of {', '.join(choices)}, got {getattr(self, name)!r}")
        if self.center is not None:
            object.__setattr__(self, "center", tuple(float(v) for v in np.ravel(self.center)))
        if self.leaf is not None:
            object.__setattr__(self, "leaf", tuple(int(j) for j in np.atleast_1d(self.leaf)))


class Decision(NamedTuple):
    """One choice of a plan: whether the caller gave it, and why it was made otherwise."""

    given: bool
    reason: str


class HalfWidthTry(NamedTuple):
    """A half-width of the default box that failed.

    Attributes:
        half_width: The half-width (rad).
        reason: Why the box was refused (the error's message, one line).
        first: The best-scored leaf choice's refusal (the whole reason where one leaf was tried).
    """

    half_width: float
    reason: str
    first: str

    def to_dict(self) -> dict[str, Any]:
        """``{"half_width", "reason"}``."""
        return {"half_width": self.half_width, "reason": self.reason}


def _named(name: str) -> str:
    return f"given {name}"


@dataclass(frozen=True, eq=False)
class FitPlan:
    """What a fit runs on, each part with why (:func:`plan_fit`).

    Attributes:
        region: The box D, and ``region_why``.
        region_why: Given, or why this box.
        codistribution: ω.
        closed: Whether ω is a known task's closed form.
        omega_name: How a report names ω ("Eq. 26 (closed form)", "from the task Jacobian").
        inspection: The region's inspection for ω.
        leaf_why: Given, or why ω's leaf coordinates (``codistribution.leaf``).
        leaf_choice: The automatic leaf choice it came from (None when not chosen so).
        center: Centre of the default box (None for a given or a known region).
        center_why: Given, or why that centre (None with ``center``).
        half_width: Half-width of the default box (rad; None as ``center``).
        half_width_why: Given, or why that half-width (None as ``center``).
        tried: The larger default half-widths that failed, in the order tried.
        rule: The quadrature rule of a variational fit (None: a geometric design).
        rule_why: Given, or why that rule (None as ``rule``).
        degree: Degree of a variational fit's basis (None: a geometric design).
        published: The known task's published values where the plan is its published
            fit (its closed-form ω on its region, at the published degree), else None.
    """

    region: Region
    region_why: Decision
    codistribution: Codistribution
    closed: bool
    omega_name: str
    inspection: RegionReport
    leaf_why: Decision
    leaf_choice: LeafChoice | None = None
    center: np.ndarray | None = None
    center_why: Decision | None = None
    half_width: float | None = None
    half_width_why: Decision | None = None
    tried: tuple[HalfWidthTry, ...] = ()
    rule: QuadratureRule | None = None
    rule_why: Decision | None = None
    degree: int | None = None
    published: PublishedValues | None = None

    @property
    def fit_codistribution(self) -> Codistribution | RegularCodistribution:
        """ω as a fit takes it: with the region's inspection, which its points are checked against."""
        if self.inspection is None:
            return self.codistribution
        return RegularCodistribution(self.codistribution, self.inspection)

    def choices(self, given_as: Callable[[str], str] = _named) -> dict[str, Any]:
        """What was chosen and why, JSON-ready; a given choice's reason is
        ``given_as(name)`` (name: ``region``, ``center``, ``half_width``, ``leaf``, ``rule``)."""
        def why(name: str, d: Decision) -> str:
            return given_as(name) if d.given else d.reason

        out: dict[str, Any] = {"region": why("region", self.region_why)}
        if self.center is not None and self.center_why is not None:
            out["center"] = {"x": self.center.tolist(), "reason": why("center", self.center_why)}
        if self.half_width is not None and self.half_width_why is not None:
            out["half_width"] = {"value": self.half_width, "reason": why("half_width", self.half_width_why),
                                 "tried": [t.to_dict() for t in self.tried]}
        leaf: dict[str, Any] = {"leaf": [j + 1 for j in self.codistribution.leaf], "reason": why("leaf", self.leaf_why)}
        if self.leaf_choice is not None:
            leaf["choice"] = self.leaf_choice.to_dict()
        out["leaf"] = leaf
        if self.rule is not None and self.rule_why is not None:
            out["rule"] = {"rule": self.rule.name, "reason": why("rule", self.rule_why)}
        return out


class _Omega(NamedTuple):
    """ω on one region, and why its leaf."""

    codistribution: Codistribution
    closed: bool
    name: str
    inspection: RegionReport
    why: Decision
    choice: LeafChoice | None


def plan_fit(task: RobotTask, options: PlanOptions | None = None) -> FitPlan:
    """The region, ω, its leaf coordinates and the rule of a fit of ``task``, each from
    ``options`` or chosen (the module's docstring says how).

    Raises:
        InvalidValueError: A region, centre or leaf that does not fit the task; a
            closed-form ω asked for where none is known.
        RegionError, CodistributionError: No regular region or leaf (the default box
            after its halvings, naming the half-widths tried).
    """
    opts = PlanOptions() if options is None else options
    rule = None if opts.design != "variational" else get_rule(opts.rule or RULE_NAMES[0], opts.points)
    if opts.region is not None:
        if opts.region.n != task.n:
            raise InvalidValueError(f"region: expected {task.n} intervals lo,hi (one per joint coordinate), "
                                    f"got {opts.region.n}")
        plan = _plan_on(task, opts, opts.region, Decision(True, ""))
    elif (known := _known_region(task, opts)) is not None:
        region, reason = known
        plan = _plan_on(task, opts, region, Decision(False, reason))
    else:
        plan = _plan_box(task, opts)
    if rule is None:
        return plan
    chosen, why = _rule(opts, plan, rule)
    degree = DEFAULT_DEGREE if opts.degree is None else opts.degree
    published = _published(task, plan, degree)
    return replace(plan, rule=chosen, rule_why=why, degree=degree, published=published)


def _known_region(task: RobotTask, opts: PlanOptions) -> tuple[Region, str] | None:
    """A known task's region without a given centre: the geometric design's on the task
    itself where it has one, else the robot's fit region."""
    if opts.center is not None:
        return None
    own = known_task_of(task)
    if opts.design == "geometric" and own is not None and own.geometric_region is not None:
        return own.geometric_region, own.geometric_region_reason
    robot = known_task(task.identity.robot)
    return None if robot is None else (robot.region, robot.region_reason)


def _published(task: RobotTask, plan: FitPlan, degree: int) -> PublishedValues | None:
    """The known task's published values where the plan is its published fit."""
    known = known_task_of(task)
    if known is None or known.published is None or not plan.closed or plan.region_why.given:
        return None
    if plan.center is not None or degree != known.published.fit_degree:
        return None
    return known.published


def _plan_box(task: RobotTask, opts: PlanOptions) -> FitPlan:
    """The default box around the centre, its half-width halved while it is not regular."""
    if opts.center is None:
        center = task.reference
        center_why = Decision(False, f"the task's reference configuration: {task.reference_choice.reason}")
    else:
        center, center_why = np.asarray(opts.center, dtype=float), Decision(True, "")
    if center.shape != (task.n,):
        raise InvalidValueError(f"center: expected {task.n} values, got {center.size}")
    given = opts.half_width is not None
    half_width = float(opts.half_width) if opts.half_width is not None else DEFAULT_HALF_WIDTH
    if opts.leaf is not None:
        TaskCodistribution(task, leaf=opts.leaf)  # bad leaf coordinates: an error now, not a reason to shrink
    limits = task.joint_limits
    tried: list[HalfWidthTry] = []
    why = Decision(False, "the box centre +- half-width, clipped to the joint limits")
    for halving in range(HALVINGS + 1):
        region = Region.around(center, half_width, limits.lower, limits.upper)
        try:
            plan = _plan_on(task, opts, region, why)
        except (RegionError, CodistributionError) as exc:
            if given or halving == HALVINGS or task.redundancy < 1:
                if not tried:
                    raise
                raise _no_regular_box(exc, tried, half_width) from None
            tried.append(_failed(half_width, exc))
            half_width /= 2
            continue
        return replace(plan, center=center, center_why=center_why, half_width=half_width,
                        half_width_why=_half_width_why(given, tried), tried=tuple(tried))
    raise AssertionError("unreachable")  # pragma: no cover


def _failed(half_width: float, exc: Exception) -> HalfWidthTry:
    """A refused half-width: the whole refusal, and the best leaf choice's own."""
    first = exc.refused[0][1] if isinstance(exc, NoRegularLeafError) and exc.refused else str(exc)
    return HalfWidthTry(half_width, " ".join(str(exc).split()), " ".join(first.split()))


def _half_width_why(given: bool, tried: list[HalfWidthTry]) -> Decision:
    if given:
        return Decision(True, "")
    if not tried:
        return Decision(False, "the default: the box is regular")
    return Decision(False, f"the default {DEFAULT_HALF_WIDTH:g} rad halved {len(tried)} time(s): the larger boxes "
                           f"were not regular (at {tried[0].half_width:g} rad: {tried[0].first})")


def _no_regular_box(exc: Exception, tried: list[HalfWidthTry], last: float) -> Exception:
    """The error of a default box regular at no half-width tried, naming them."""
    widths = ", ".join(f"{w:g}" for w in [t.half_width for t in tried] + [last])
    kind = RegionError if isinstance(exc, RegionError) else CodistributionError
    return kind(f"{exc} (the default box around the centre was not regular at half-widths {widths} rad; "
                "give --region, --center, --half-width or --leaf)")


def _plan_on(task: RobotTask, opts: PlanOptions, region: Region, region_why: Decision) -> FitPlan:
    """The plan on one region, without centre, half-width or rule."""
    omega = _omega_on(task, opts, region)
    return FitPlan(region, region_why, omega.codistribution, omega.closed, omega.name, omega.inspection, omega.why,
                   omega.choice)


def _omega_on(task: RobotTask, opts: PlanOptions, region: Region) -> _Omega:
    """ω and its inspection on one region: a known task's closed form where it applies,
    else the task's ω on the given leaf, the known task's leaf, or leaf coordinates chosen."""
    closed = closed_form_codistribution(task, opts.leaf) if opts.omega != "task" else None
    if opts.omega == "closed-form" and closed is None:
        scopes = "; ".join(f"{k.omega_name}: {k.omega_scope}" for k in known_tasks() if k.omega is not None)
        raise InvalidValueError(f"--omega closed-form is {scopes or 'not known for any registered task'}")
    known: KnownTask | None = known_task_of(task)
    if closed is not None and known is not None:
        why = Decision(False, f"{known.leaf_reason} ({known.omega_name} in closed form)")
        return _Omega(closed, True, f"{known.omega_name} (closed form)", inspect_region(closed, region), why, None)
    leaf, why = opts.leaf, Decision(True, "")
    if leaf is None and known is not None:
        leaf, why = known.leaf, Decision(False, known.leaf_reason)
    chosen = regular_codistribution(task, region, leaf)
    codist = chosen.codistribution
    if chosen.choice is not None:
        reason = chosen.choice.reason
        if chosen.rejected:
            refused = "; ".join(f"{leaf_names(c)}: {' '.join(m.split())}" for c, m in chosen.rejected)
            reason = (f"the best-scored choice(s) failed the region's inspection ({refused}); "
                      f"{leaf_names(codist.leaf)} is the next best: {chosen.choice.reason}")
        why = Decision(False, reason)
    return _Omega(codist, False, "from the task Jacobian", chosen.report, why, chosen.choice)


def _rule(opts: PlanOptions, plan: FitPlan, rule: QuadratureRule) -> tuple[QuadratureRule, Decision]:
    """The given rule, else the graded rule unless it is too large for the coordinates ω
    depends on, then Sobol points."""
    if opts.rule is not None:
        return rule, Decision(True, "")
    report = plan.inspection
    dep = list(report.dependent)
    sized = rule
    if isinstance(rule, GradedGaussRule) and rule.faces is None:
        sized = rule.with_faces(report.graded_faces)  # as the fit will grade it
    size = sized.size(plan.region, dep)
    if size <= MAX_DEFAULT_RULE_POINTS:
        return rule, Decision(False, f"the default: {size} points over {len(dep)} coordinates")
    sobol = SobolRule(DEFAULT_SOBOL_POINTS if opts.points is None else opts.points)
    return sobol, Decision(False, f"the graded rule would have {size:.3g} points over the {len(dep)} coordinates "
                                  f"omega depends on (> {MAX_DEFAULT_RULE_POINTS}): {sobol.points} Sobol points "
                                  "instead")
