"""The extjac error hierarchy.

Every error extjac raises on purpose derives from :class:`ExtjacError`, so callers
can catch one class, and the command-line interface turns exactly these into a
one-line message and exit code 2. Each subclass carries the context the user needs
to fix the problem (the file, the valid names, the expected shape, ...), both in its
message and as attributes.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from .status import Singularity

__all__ = [
    "AugmenterError",
    "BackendError",
    "ChartError",
    "ClusterError",
    "CodistributionError",
    "ExtjacError",
    "ExtjacWarning",
    "FitError",
    "InputFileError",
    "Interrupted",
    "InvalidValueError",
    "NoRegularLeafError",
    "OutOfTime",
    "OutputError",
    "RankDeficientTaskError",
    "RegionError",
    "RobotLoadError",
    "ShapeError",
    "SimulationError",
    "SingularityError",
    "TrackingError",
    "URDFError",
    "UnknownFrameError",
    "UnknownJointError",
    "UnknownRobotError",
    "UnsupportedJointError",
    "ViewerError",
]


def _preview(names: Sequence[str], limit: int = 12) -> str:
    """Comma-separated list of at most ``limit`` names, with a count of the rest."""
    names = list(names)
    shown = ", ".join(names[:limit])
    if len(names) > limit:
        shown += f", ... ({len(names) - limit} more)"
    return shown


class ExtjacError(Exception):
    """Base class of every error extjac raises deliberately."""


class RobotLoadError(ExtjacError):
    """A robot could not be loaded."""


class UnknownRobotError(RobotLoadError, LookupError):
    """A robot specification is neither a known name nor an existing file.

    The message suggests the known names closest to ``spec`` ("did you mean
    'xarm7'?"), shows a few examples, and points to ``extjac robots`` for the full list.

    Attributes:
        spec: The specification as given.
        known: A few accepted robot names (the examples shown).
        close: The known names closest to ``spec``, best first (may be empty).
    """

    def __init__(self, spec: str, known: Sequence[str], close: Sequence[str] = ()):
        self.spec = spec
        self.known = list(known)
        self.close = list(close)
        hint = ""
        if self.close:
            hint = " did you mean " + " or ".join(repr(c) for c in self.close) + "?"
        examples = ", ".join(self.known[:8])
        super().__init__(
            f"unknown robot {spec!r}:{hint} expected 'polycrank', an example-robot-data name "
            f"(e.g. {examples}; `extjac robots` lists them all), the path of an existing .urdf file, "
            "or a pinocchio Model or RobotWrapper"
        )


class URDFError(RobotLoadError):
    """A URDF file is missing, malformed or refers to something that cannot be found.

    Attributes:
        path: The file.
        reason: The parser's message.
    """

    def __init__(self, path: str, reason: str):
        self.path = str(path)
        self.reason = " ".join(str(reason).split())
        super().__init__(f"cannot load URDF {self.path}: {self.reason}")


class UnsupportedJointError(RobotLoadError):
    """The model has a joint extjac's joint coordinates cannot represent.

    Attributes:
        joint: The joint's name.
        joint_type: Its Pinocchio type (``JointModelFreeFlyer``, ``JointModelMimic``, ...).
    """

    def __init__(self, joint: str, joint_type: str, advice: str | None = None):
        self.joint = joint
        self.joint_type = joint_type
        advice = advice or ("extjac needs a fixed-base chain of 1-dof joints (revolute, prismatic, unbounded "
                            "revolute); lock this joint or load the robot without a floating base")
        super().__init__(f"joint {joint!r} is of type {joint_type}: {advice}")


class _UnknownName(ExtjacError, LookupError):
    """A name (of a frame, a joint, ...) that the model does not have."""

    kind = "name"

    def __init__(self, name: str, names: Sequence[str], robot: str = ""):
        self.names = list(names)
        where = f" of robot {robot!r}" if robot else ""
        super().__init__(f"unknown {self.kind} {name!r}{where}; {self.kind}s are: {_preview(self.names, 40)}")


class UnknownFrameError(_UnknownName):
    """A frame name is not in the model.

    Attributes:
        frame: The name asked for.
        frames: The model's frame names.
    """

    kind = "frame"

    def __init__(self, frame: str, frames: Sequence[str], robot: str = ""):
        self.frame = frame
        self.frames = list(frames)
        super().__init__(frame, frames, robot)


class UnknownJointError(_UnknownName):
    """A joint name is not in the model."""

    kind = "joint"

    def __init__(self, joint: str, joints: Sequence[str], robot: str = ""):
        self.joint = joint
        self.joints = list(joints)
        super().__init__(joint, joints, robot)


class ChartError(ExtjacError, ValueError):
    """An unknown orientation chart, or a configuration where the chart is singular."""


class ShapeError(ExtjacError, ValueError):
    """An array does not have the shape the function expects.

    Attributes:
        name: What the array is (e.g. ``"x0"``).
        expected: The expected shape, as text.
        got: The shape received.
    """

    def __init__(self, name: str, expected: str, got: Iterable[int] | str):
        self.name = name
        self.expected = expected
        self.got = got if isinstance(got, str) else tuple(got)
        got_text = self.got if isinstance(self.got, str) else (
            str(self.got[0]) if len(self.got) == 1 else str(self.got)
        )
        super().__init__(f"{name}: expected {expected}, got {got_text}")


class InvalidValueError(ExtjacError, ValueError):
    """A value is of the right shape but not acceptable (NaN, inf, out of range, ...)."""


class RankDeficientTaskError(InvalidValueError):
    """A task whose components cannot all be moved independently at a configuration
    (its Jacobian loses rank there): the message names the dependent components."""


class SingularityError(ExtjacError):
    """A right inverse cannot be formed: the matrix to invert is (nearly) singular.

    Attributes:
        singularity: The :class:`~extjac.status.Singularity` record (kind, condition
            number, configuration, limit, θ), also reachable as ``x``,
            ``condition``, ``kind``, ``limit`` and ``theta``.
    """

    def __init__(self, singularity: Singularity):
        self.singularity = singularity
        self.x = singularity.x
        self.condition = singularity.condition
        self.kind = singularity.kind
        self.limit = singularity.limit
        self.theta = singularity.theta
        super().__init__(str(singularity))


class TrackingError(ExtjacError):
    """A controller's tick could not reach its target: the task error stays above the
    tracking tolerance after the iteration cap (a target beyond reach, or too far from
    the last tick's), or an iterate is not finite. The controller did not move.

    Attributes:
        tick: The tick (1-based) that failed.
        residual: max |F| where Newton stopped (m, rad).
        tolerance: The tracking tolerance it had to reach.
    """

    def __init__(self, tick: int, residual: float, tolerance: float, iterations: int):
        self.tick = tick
        self.residual = residual
        self.tolerance = tolerance
        if residual == residual and residual < float("inf"):
            why = f"the error is still {residual:.3g} after {iterations} Newton iterations (tolerance {tolerance:.3g})"
        else:
            why = f"an iterate diverged to non-finite values after {iterations} Newton iterations"
        super().__init__(f"tick {tick} cannot reach its target: {why}; the target is beyond reach or too far "
                         f"from the last tick's (lower the speed or raise the rate)")


class AugmenterError(ExtjacError, ValueError):
    """An augmenting map is malformed, of an unknown format, or made for another task."""


class InputFileError(ExtjacError, ValueError):
    """An input file is missing, unreadable, not a regular file, too large or not text.

    The loaders of URDFs and augmenter files turn it into their own error class.

    Attributes:
        path: The file.
        reason: What is wrong with it.
    """

    def __init__(self, path: object, reason: str):
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path} {reason}")


class OutputError(ExtjacError):
    """An output file or directory cannot be written."""


class CodistributionError(ExtjacError, ValueError):
    """The null-space forms cannot be normalised on the chosen leaf coordinates."""


class RegionError(ExtjacError, ValueError):
    """A region of joint space is empty, inverted, not finite, or touches a singularity."""


class NoRegularLeafError(RegionError):
    """The inspection of a region refused every leaf choice tried.

    Attributes:
        refused: (leaf coordinates, 0-based; the inspection's message) of each choice
            tried, best-scored first.
    """

    def __init__(self, message: str, refused: Sequence[tuple[tuple[int, ...], str]]):
        super().__init__(message)
        self.refused = tuple(refused)


class FitError(ExtjacError):
    """A variational fit cannot be solved (e.g. a singular Ritz matrix)."""


class ClusterError(ExtjacError):
    """A Dask scheduler cannot be reached or started, or its workers failed a fit."""


class ViewerError(ExtjacError):
    """The meshcat viewer could not be started or used."""


class SimulationError(ExtjacError):
    """A simulated robot cannot be built or run: MuJoCo is not installed (the ``sim``
    extra), a joint has no MuJoCo counterpart, or the simulation diverged."""


class OutOfTime(ExtjacError):
    """A computation was abandoned at the wall-clock deadline its solver set; the solver
    catches it and ends its run with status ``timeout`` (it does not reach callers)."""


class BackendError(ExtjacError):
    """The implementation asked for (``EXTJAC_BACKEND`` or :func:`extjac.backend.use`) is unknown or unavailable."""


class ExtjacWarning(UserWarning):
    """Something worth knowing that does not stop the computation (e.g. a motion
    leaving the region an augmenter was fitted on)."""


class Interrupted(ExtjacError):
    """The user interrupted a long computation (Ctrl-C); says what was and was not written.

    Attributes:
        written: Files completed before the interruption (intact, written atomically).
        not_written: Files that were not written (earlier versions, if any, are intact).
    """

    def __init__(self, what: str, written: Iterable[str] = (), not_written: Iterable[str] = ()):
        self.written = list(written)
        self.not_written = list(not_written)
        parts = [f"interrupted during {what}"]
        if self.written:
            parts.append(f"written: {', '.join(self.written)}")
        if self.not_written:
            parts.append(f"not written (earlier versions untouched): {', '.join(self.not_written)}")
        super().__init__("; ".join(parts))
