"""Named inverse-kinematics methods: how a name on the command line becomes a right inverse.

``pinv`` is the pseudo-inverse; ``eq28`` the extended Jacobian with the paper's printed
Eq. 28 (POLYCRANK only); ``nonoptimal`` the extended Jacobian with a seeded random
quadratic map (the paper's "non-optimal" column); a path to a ``.json`` file an
augmenter saved by extjac (e.g. by a fit).
"""

from __future__ import annotations

from pathlib import Path

from .augmenters.base import DesignInfo
from .augmenters.polynomial import load_augmenter, random_polynomial_augmenter
from .errors import InvalidValueError
from .inverses import DEFAULT_COND_MAX, ExtendedJacobian, PseudoInverse, RightInverse

__all__ = ["METHOD_NAMES", "NONOPTIMAL_SEED", "make_inverse"]

#: Method names understood besides augmenter files.
METHOD_NAMES = ("pinv", "eq28", "nonoptimal", "geometric")

#: Seed of the default "non-optimal" random map. The paper's random map is not
#: published; with this seed the map's extended Jacobian stays regular along both
#: of the paper's problems (several seeds in 0..7 run into algorithmic singularities).
NONOPTIMAL_SEED = 6


def make_inverse(
    method: str,
    task_map,
    *,
    seed: int = NONOPTIMAL_SEED,
    cond_max: float = DEFAULT_COND_MAX,
    leaf: int | None = None,
    zero_leaf=None,
    dh: str = "fd",
    steps: int = 16,
    damping: float = 0.0,
) -> RightInverse:
    """The right inverse called ``method`` for ``task_map``.

    Args:
        method: ``"pinv"``, ``"eq28"``, ``"nonoptimal"`` or the path of an augmenter JSON.
        task_map: The task the inverse will serve (its augmenter must fit it).
        seed: Seed of the ``nonoptimal`` map.
        cond_max: Singularity limit on the condition number.
        leaf, zero_leaf, dh, steps: Parameters of the ``geometric`` design: 0-based leaf
            coordinate (default x4 for POLYCRANK, else automatic), zero-leaf point
            (default the paper's for POLYCRANK, else the robot's reference
            configuration), Dh method and RK4 steps.
        damping: Damped least squares for ``pinv`` (0: off).

    Raises:
        InvalidValueError: Unknown method.
        AugmenterError: The augmenter file is malformed or made for another task.
    """
    text = str(method)
    if text != "pinv" and task_map.redundancy < 1:
        raise InvalidValueError(
            f"the task has no redundancy (n = {task_map.n} joints, task dimension {task_map.m}): "
            f"there is nothing to augment, so {text!r} does not apply; pinv is the plain inverse here"
        )
    if text == "pinv":
        inverse: RightInverse = PseudoInverse(cond_max, damping=damping)
    elif text == "eq28":
        from .polycrank import eq28_augmenter

        inverse = ExtendedJacobian(eq28_augmenter(), cond_max)
    elif text == "nonoptimal":
        robot = getattr(getattr(task_map, "robot", None), "name", "")
        info = DesignInfo(robot, getattr(task_map, "frame", ""), "")
        aug = random_polynomial_augmenter(task_map.n, 2, seed=seed, r=task_map.redundancy, info=info)
        inverse = ExtendedJacobian(aug, cond_max, name="nonoptimal")
    elif text == "geometric":
        inverse = ExtendedJacobian(_geometric(task_map, leaf, zero_leaf, dh, steps), cond_max)
    elif text.endswith(".json") or Path(text).is_file():
        aug = load_augmenter(text)
        inverse = ExtendedJacobian(aug, cond_max)
    else:
        raise InvalidValueError(
            f"unknown method {text!r}: expected one of {', '.join(METHOD_NAMES)} or an augmenter .json file"
        )
    inverse.check_task(task_map)
    return inverse


def _geometric(task_map, leaf, zero_leaf, dh, steps):
    from . import polycrank as pc
    from .augmenters.geometric import GeometricAugmenter

    robot = getattr(task_map, "robot", None)
    paper = (
        robot is not None and robot.name == "polycrank" and task_map.frame == pc.TOOL_FRAME
        and task_map.redundancy == 1 and leaf in (None, pc.LEAF_COORDINATE)
    )
    if paper:
        aug = pc.geometric_augmenter(steps=steps, dh=dh)
        if zero_leaf is not None:
            aug = GeometricAugmenter(aug.codistribution, zero_leaf, aug.k, steps, dh, info=aug.info)
        return aug
    if zero_leaf is None:
        zero_leaf = robot.x_reference if robot is not None else None
    if zero_leaf is None:
        raise InvalidValueError("the geometric design needs a zero-leaf point for this task")
    return GeometricAugmenter(task_map, zero_leaf, leaf, steps, dh)
