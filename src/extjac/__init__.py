"""extjac: repeatable inverse kinematics for redundant robots, for any URDF through Pinocchio.
The curated public API: robots, task maps, augmenting-map designs, right inverses, solvers, errors."""

# Names are loaded on first use (PEP 562): `import extjac` is quick, so the command line
# can catch a Ctrl-C while it loads its dependencies (numpy, scipy, Pinocchio).

from __future__ import annotations

from . import paper  # noqa: F401  (registers the paper's POLYCRANK as a known task; light)

TYPE_CHECKING = False  # not typing's: nothing here may take time before the command line's guard
if TYPE_CHECKING:
    from typing import Any

    from .augmenters import (
        Augmenter,
        FoliationDesign,
        GeometricAugmenter,
        MonomialBasis,
        PolynomialAugmenter,
        fit_variational,
        load_augmenter,
        optimise_foliation,
        save_design,
    )
    from .batch import Regulations, regulate_many
    from .charts import CHART_NAMES, Chart, EulerChart, LogChart, PositionChart, get_chart
    from .codistribution import Codistribution, DirectedCodistribution, TaskCodistribution
    from .cyclic import RepeatOptions, RepeatResult, circle, repeat
    from .errors import (
        AugmenterError,
        BackendError,
        ChartError,
        ClusterError,
        CodistributionError,
        ExtjacError,
        ExtjacWarning,
        FitError,
        InputFileError,
        Interrupted,
        InvalidValueError,
        OutOfTime,
        OutputError,
        RegionError,
        RobotLoadError,
        ShapeError,
        SingularityError,
        UnknownFrameError,
        UnknownJointError,
        UnknownRobotError,
        UnsupportedJointError,
        URDFError,
        ViewerError,
    )
    from .inverses import ExtendedJacobian, PseudoInverse, RightInverse
    from .methods import MethodOptions, load_design, make_inverse
    from .paper import polycrank
    from .paths import CirclePath, ConstantTarget, FunctionPath, TaskPath
    from .quadrature import Region
    from .regulation import RegulateOptions, Regulation, regulate
    from .robot import (
        JointLimits,
        JointMap,
        Robot,
        keep_moving_joints,
        known_robot_names,
        load_robot,
        polycrank_urdf_path,
    )
    from .solver import SolveOptions, Trajectory, solve
    from .status import LimitViolation, Singularity, Status
    from .task_maps import FrameKinematics, FrameTaskMap, MultiFrameTaskMap, RobotTask, TaskIdentity, TaskMap

__version__ = "0.1.0"

# where each public name lives, by module (and the one public submodule)
_EXPORTS: dict[str, tuple[str, ...]] = {
    ".augmenters": (
        "Augmenter", "FoliationDesign", "GeometricAugmenter", "MonomialBasis", "PolynomialAugmenter",
        "fit_variational", "load_augmenter", "optimise_foliation", "save_design"
    ),
    ".batch": ("Regulations", "regulate_many"),
    ".charts": ("CHART_NAMES", "Chart", "EulerChart", "LogChart", "PositionChart", "get_chart"),
    ".codistribution": ("Codistribution", "DirectedCodistribution", "TaskCodistribution"),
    ".cyclic": ("RepeatOptions", "RepeatResult", "circle", "repeat"),
    ".errors": (
        "AugmenterError", "BackendError", "ChartError", "ClusterError", "CodistributionError", "ExtjacError",
        "ExtjacWarning", "FitError", "InputFileError", "Interrupted", "InvalidValueError", "OutOfTime", "OutputError",
        "RegionError", "RobotLoadError", "ShapeError", "SingularityError", "UnknownFrameError", "UnknownJointError",
        "UnknownRobotError", "UnsupportedJointError", "URDFError", "ViewerError"
    ),
    ".inverses": ("ExtendedJacobian", "PseudoInverse", "RightInverse"),
    ".methods": ("MethodOptions", "load_design", "make_inverse"),
    ".paths": ("CirclePath", "ConstantTarget", "FunctionPath", "TaskPath"),
    ".quadrature": ("Region",),
    ".regulation": ("RegulateOptions", "Regulation", "regulate"),
    ".robot": (
        "JointLimits", "JointMap", "Robot", "keep_moving_joints", "known_robot_names", "load_robot",
        "polycrank_urdf_path"
    ),
    ".solver": ("SolveOptions", "Trajectory", "solve"),
    ".status": ("LimitViolation", "Singularity", "Status"),
    ".task_maps": ("FrameKinematics", "FrameTaskMap", "MultiFrameTaskMap", "RobotTask", "TaskIdentity", "TaskMap"),
}
_SUBMODULES = {"polycrank": ".paper.polycrank"}
_MODULE_OF = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = [
    "CHART_NAMES",
    "Augmenter",
    "AugmenterError",
    "BackendError",
    "Chart",
    "ChartError",
    "CirclePath",
    "ClusterError",
    "Codistribution",
    "CodistributionError",
    "ConstantTarget",
    "DirectedCodistribution",
    "EulerChart",
    "ExtendedJacobian",
    "ExtjacError",
    "ExtjacWarning",
    "FitError",
    "FoliationDesign",
    "FrameKinematics",
    "FrameTaskMap",
    "FunctionPath",
    "GeometricAugmenter",
    "InputFileError",
    "Interrupted",
    "InvalidValueError",
    "JointLimits",
    "JointMap",
    "LimitViolation",
    "LogChart",
    "MethodOptions",
    "MonomialBasis",
    "MultiFrameTaskMap",
    "OutOfTime",
    "OutputError",
    "PolynomialAugmenter",
    "PositionChart",
    "PseudoInverse",
    "Region",
    "RegionError",
    "RegulateOptions",
    "Regulation",
    "Regulations",
    "RepeatOptions",
    "RepeatResult",
    "RightInverse",
    "Robot",
    "RobotLoadError",
    "RobotTask",
    "ShapeError",
    "Singularity",
    "SingularityError",
    "SolveOptions",
    "Status",
    "TaskCodistribution",
    "TaskIdentity",
    "TaskMap",
    "TaskPath",
    "Trajectory",
    "URDFError",
    "UnknownFrameError",
    "UnknownJointError",
    "UnknownRobotError",
    "UnsupportedJointError",
    "ViewerError",
    "__version__",
    "circle",
    "fit_variational",
    "get_chart",
    "keep_moving_joints",
    "known_robot_names",
    "load_augmenter",
    "load_design",
    "load_robot",
    "make_inverse",
    "optimise_foliation",
    "polycrank",
    "polycrank_urdf_path",
    "regulate",
    "regulate_many",
    "repeat",
    "save_design",
    "solve",
]


def __getattr__(name: str) -> Any:
    """A public name, imported from its module on first use (then kept); or one of the
    package's modules (``extjac.solver``), imported."""
    import importlib
    import importlib.util

    if name in _SUBMODULES:
        value: Any = importlib.import_module(_SUBMODULES[name], __name__)
    elif name in _MODULE_OF:
        value = getattr(importlib.import_module(_MODULE_OF[name], __name__), name)
    elif not name.startswith("__") and importlib.util.find_spec(f"{__name__}.{name}") is not None:
        return importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module 'extjac' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The module's names and every public one, loaded or not."""
    return sorted(set(globals()) | set(__all__))
