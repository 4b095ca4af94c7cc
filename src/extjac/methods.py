"""Named inverse-kinematics methods: how a method's name becomes a right inverse.

Each name is registered once (:func:`register_method`) with a factory
(task, :class:`MethodOptions`) → :class:`~extjac.inverses.RightInverse`: ``pinv`` the
pseudo-inverse; ``fitted`` the extended Jacobian of the variational design ``extjac fit``
makes with its defaults, fitted when the method is made; ``nonoptimal`` the extended
Jacobian with a seeded random quadratic map (the paper's "non-optimal" column, a
baseline: it meets algorithmic singularities); ``geometric`` the differential-geometric
design.
A known task adds its own (:attr:`extjac.known_tasks.KnownTask.methods`: the paper's
``eq28``, the extended Jacobian with the printed Eq. 28). A path to a ``.json`` file is
an augmenter saved by extjac (e.g. by a fit).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ._registry import Registry, RegistryNames
from ._validation import as_point, describe, integer
from .augmenters.augmenter_file import read_document
from .augmenters.base import Augmenter, DesignInfo
from .augmenters.fit_plan import FitPlan
from .augmenters.geometric import GeometricAugmenter
from .augmenters.geometric_file import geometric_fields
from .augmenters.geometric_settings import DH_CHOICES, MAX_RK4_STEPS, GeometricSettings
from .augmenters.polynomial import NONOPTIMAL_SEED, augmenter_from_document, nonoptimal_augmenter
from .codistribution import Codistribution, TaskCodistribution
from .errors import AugmenterError, InvalidValueError
from .inverses import DEFAULT_COND_MAX, ExtendedJacobian, PseudoInverse, RightInverse, check_cond_max, check_damping
from .known_tasks import closed_form_codistribution, known_task_of, known_tasks
from .quadrature.region import check_coordinate_bound
from .task_maps import TaskMap

__all__ = ["MAX_RK4_STEPS", "METHOD_NAMES", "MethodFactory", "MethodOptions", "default_fit", "load_design",
           "make_inverse", "register_method"]

#: Largest leaf coordinate (0-based) accepted before the task is known: the task
#: then checks it against its own number of joints.
_MAX_LEAF = 10_000


@dataclass(frozen=True)
class MethodOptions:
    """The settings of the named methods, each checked when the options are made.

    Attributes:
        seed: Seed of the ``nonoptimal`` random map, an integer ≥ 0 (default: one
            that stays regular on the paper's problems,
            :data:`~extjac.augmenters.polynomial.NONOPTIMAL_SEED`).
        cond_max: Condition number counted as singular, a finite number > 1.
        leaf: ``geometric``: 0-based leaf coordinate(s), an integer ≥ 0 or one per
            redundant dimension (checked against the task when the method is made;
            default: a known task's leaf, else chosen automatically); stored as a tuple.
        zero_leaf: ``geometric``: a point of the zero-leaf, finite numbers within
            ±:data:`~extjac.quadrature.region.MAX_COORDINATE` (one per joint coordinate;
            default: a known task's zero-leaf, else the task's reference configuration).
        dh: ``geometric``: how Dh is computed, one of ``DH_CHOICES`` ("auto": the
            sensitivity in the compiled core, else differences).
        steps: ``geometric``: RK4 steps of the characteristic equation where RK4 is
            used, 1 to :data:`~extjac.augmenters.geometric.MAX_RK4_STEPS`.
        damping: ``pinv``: damped least squares with this λ (0: off), 0 to
            :data:`~extjac.inverses.MAX_DAMPING`.

    Raises:
        InvalidValueError: A field of the wrong type or outside its range, naming it.
    """

    seed: int = NONOPTIMAL_SEED
    cond_max: float = DEFAULT_COND_MAX
    leaf: int | tuple[int, ...] | None = None
    zero_leaf: tuple[float, ...] | None = None
    dh: str = "auto"
    steps: int = 16
    damping: float = 0.0

    def __post_init__(self) -> None:
        """Check every field, naming it and its valid range.

        Raises:
            InvalidValueError: A field of the wrong type or outside its range.
        """
        fields = {
            "seed": integer(self.seed, "seed", minimum=0),
            "cond_max": check_cond_max(self.cond_max),
            "leaf": None if self.leaf is None else _leaf(self.leaf),
            "zero_leaf": None if self.zero_leaf is None else _zero_leaf(self.zero_leaf),
            "steps": integer(self.steps, "steps", minimum=1, maximum=MAX_RK4_STEPS),
            "damping": check_damping(self.damping),
        }
        if not isinstance(self.dh, str) or self.dh not in DH_CHOICES:
            raise InvalidValueError(f"dh must be one of {', '.join(DH_CHOICES)}, got {describe(self.dh)}")
        for name, value in fields.items():  # normalised (plain int / float / tuple): frozen, so through object
            object.__setattr__(self, name, value)


def _leaf(value: object) -> tuple[int, ...]:
    """Leaf coordinates as a tuple of integers in 0.._MAX_LEAF (one integer: r = 1)."""
    items = value if isinstance(value, (list, tuple)) else [value]
    if not items:
        raise InvalidValueError("leaf must name at least one coordinate")
    return tuple(integer(j, "leaf", minimum=0, maximum=_MAX_LEAF) for j in items)


def _zero_leaf(value: object) -> tuple[float, ...]:
    """A zero-leaf point as a tuple of finite floats within ±MAX_COORDINATE (its length is
    checked against the task later; a huge one would overflow the characteristic equation)."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise InvalidValueError(f"zero_leaf must be a sequence of numbers (one per joint coordinate), "
                                f"got {describe(value)}")
    point = check_coordinate_bound(as_point(value, len(value), "zero_leaf"), "zero_leaf")  # type: ignore[arg-type]
    return tuple(float(v) for v in point)


#: How a named method makes its right inverse for a task, with the methods' settings.
MethodFactory = Callable[[TaskMap, MethodOptions], RightInverse]

_METHODS: Registry[MethodFactory] = Registry("method")


def register_method(name: str, factory: MethodFactory) -> None:
    """Register the method ``name``: ``factory(task, options)`` makes its right inverse.

    Raises:
        InvalidValueError: ``name`` is not a lower-case name, or is registered already.
    """
    _METHODS.register(name, factory)


def _methods() -> dict[str, MethodFactory]:
    """Every named method: the pseudo-inverse, the known tasks' own methods, then the
    designs of any task, in the order registered."""
    registered = _METHODS.entries()
    out = {"pinv": registered.pop("pinv")}
    for known in known_tasks():
        for name, factory in known.methods.items():
            out.setdefault(name, factory)
    for name, factory in registered.items():
        out.setdefault(name, factory)
    return out


#: The method names understood besides augmenter files (a live view of the registry).
METHOD_NAMES = RegistryNames(lambda: _methods())


def make_inverse(method: str, task_map: TaskMap, options: MethodOptions | None = None) -> RightInverse:
    """The right inverse called ``method`` for ``task_map``.

    Args:
        method: One of :data:`METHOD_NAMES` or the path of an augmenter JSON file.
        task_map: The task the inverse will serve (its augmenter must fit it).
        options: The methods' settings (default :class:`MethodOptions`).

    Raises:
        InvalidValueError: Unknown method, or a method that needs redundancy on a task
            without it.
        AugmenterError: The augmenter file is malformed or made for another task.
    """
    opts = MethodOptions() if options is None else options
    text = str(method)
    if text != "pinv" and task_map.redundancy < 1:
        raise InvalidValueError(
            f"the task has no redundancy (n = {task_map.n} joints, task dimension {task_map.m}): "
            f"there is nothing to augment, so {text!r} does not apply; pinv is the plain inverse here"
        )
    methods = _methods()
    inverse: RightInverse
    if text in methods:
        inverse = methods[text](task_map, opts)
    elif text.endswith(".json") or Path(text).is_file():
        inverse = ExtendedJacobian(load_design(text, task_map), opts.cond_max)
    else:
        raise InvalidValueError(
            f"unknown method {describe(text)}: expected one of {', '.join(methods)} or an augmenter .json file"
        )
    inverse.check_task(task_map)
    return inverse


def _pinv(task_map: TaskMap, opts: MethodOptions) -> RightInverse:
    return PseudoInverse(opts.cond_max, damping=opts.damping)


def _fitted(task_map: TaskMap, opts: MethodOptions) -> RightInverse:
    return ExtendedJacobian(default_fit(task_map), opts.cond_max, name="fitted")


def default_fit(task_map: TaskMap, plan: FitPlan | None = None) -> Augmenter:
    """The variational design ``extjac fit`` makes for ``task_map`` with its defaults
    (:func:`~extjac.augmenters.fit_plan.plan_fit`'s box, rule, degree and ω), or on
    ``plan`` where the caller has made it already.

    Raises:
        InvalidValueError: Not a robot's task (no joint limits or reference to plan on).
        RegionError, CodistributionError: No regular box around the task's reference.
    """
    from .augmenters import MonomialBasis, fit_variational
    from .augmenters.fit_plan import PlanOptions, plan_fit
    from .task_maps import RobotTask

    if not isinstance(task_map, RobotTask):
        raise InvalidValueError(f"the fitted method plans its fit on a robot's task, got {type(task_map).__name__}; "
                                f"fit a design with extjac.augmenters.fit_variational and pass it as a file")
    plan = plan_fit(task_map, PlanOptions()) if plan is None else plan
    assert plan.rule is not None and plan.degree is not None  # a variational plan
    basis = MonomialBasis.full(task_map.n, plan.degree)
    return fit_variational(task_map, plan.region, basis, plan.rule, codistribution=plan.fit_codistribution).augmenter


def _nonoptimal(task_map: TaskMap, opts: MethodOptions) -> RightInverse:
    return ExtendedJacobian(nonoptimal_augmenter(task_map, opts.seed), opts.cond_max, name="nonoptimal")


def _geometric(task_map: TaskMap, opts: MethodOptions) -> RightInverse:
    return ExtendedJacobian(geometric_augmenter(task_map, opts), opts.cond_max)


register_method("pinv", _pinv)
register_method("fitted", _fitted)
register_method("nonoptimal", _nonoptimal)
register_method("geometric", _geometric)


def geometric_augmenter(task_map: TaskMap, options: MethodOptions | None = None) -> GeometricAugmenter:
    """The differential-geometric design for ``task_map`` (any r ≥ 1).

    On a known task with ω in closed form on its leaf coordinates (the paper's, Section
    5.1: Eq. 26, leaf x4) ω is that closed form and the zero-leaf the known task's;
    elsewhere ω comes from the task Jacobian and the zero-leaf passes through the task's
    reference configuration.
    """
    opts = MethodOptions() if options is None else options
    closed = closed_form_codistribution(task_map, opts.leaf)
    known = known_task_of(task_map)
    if closed is not None and known is not None:
        point = np.array(known.zero_leaf) if opts.zero_leaf is None else opts.zero_leaf
        return GeometricAugmenter(closed, point, known.leaf, GeometricSettings(steps=opts.steps, dh=opts.dh),
                                  info=DesignInfo(known.robot, known.frame, known.chart))
    zero_leaf = task_map.reference if opts.zero_leaf is None else np.asarray(opts.zero_leaf, dtype=float)
    return GeometricAugmenter(task_map, zero_leaf, opts.leaf, GeometricSettings(steps=opts.steps, dh=opts.dh))


def load_design(path: str | os.PathLike, task_map: TaskMap) -> Augmenter:
    """An augmenter file for ``task_map``: a polynomial map, or a geometric design whose ω
    comes from the task (in closed form on a known task with its leaf: the paper's Eq. 26, x4).

    Raises:
        AugmenterError: The file is unreadable or malformed (one line naming it and the
            field), or made for another robot, frame, n or r.
    """
    doc, source = read_document(path)
    if doc.get("type") != "geometric":
        return augmenter_from_document(doc, source)
    fields = geometric_fields(doc, source)
    if (fields.info.n, fields.info.r) != (task_map.n, task_map.redundancy):
        raise AugmenterError(f"{source}: the design is for n = {fields.info.n}, r = {fields.info.r}; the task has "
                             f"n = {task_map.n}, r = {task_map.redundancy}")
    cod: Codistribution | None = closed_form_codistribution(task_map, fields.leaf)
    if cod is None:
        cod = TaskCodistribution(task_map, leaf=fields.leaf)
    try:
        settings = GeometricSettings(steps=fields.steps, dh=fields.dh)
        design = GeometricAugmenter(cod, fields.zero_leaf, fields.leaf, settings, fields.info, fields.direction)
    except (AugmenterError, InvalidValueError) as exc:  # a field the constructor checks (direction, zero_leaf)
        raise AugmenterError(f"{source}: {exc}") from None
    design.check_compatible(task_map)
    return design
