"""Objects that refuse assignment once made: a changed setting is a new object.

:class:`Frozen` is for the classes that hold derived state besides their settings
(a compiled twin, Pinocchio data), which a frozen dataclass would not fit: their
``__init__`` assigns as usual and ends with :meth:`Frozen._freeze`. Assignment and
deletion then raise :class:`dataclasses.FrozenInstanceError`, as for the project's
frozen dataclasses, so one ``except AttributeError`` catches both.
"""

from __future__ import annotations

from dataclasses import FrozenInstanceError

__all__ = ["Frozen"]

_FROZEN = "_frozen_"  # the instance's flag, in its __dict__


class Frozen:
    """Attributes set in ``__init__``, read-only after :meth:`_freeze`.

    A cache of something the settings fix once and for all (a reference
    configuration) may still be filled later with :func:`functools.cached_property`,
    which writes the instance's ``__dict__`` directly.
    """

    def _freeze(self) -> None:
        """Make every attribute read-only from now on (the last line of ``__init__``)."""
        object.__setattr__(self, _FROZEN, True)

    def __setattr__(self, name: str, value: object) -> None:
        if self.__dict__.get(_FROZEN, False):
            raise _refusal(self, name)
        object.__setattr__(self, name, value)

    def __delattr__(self, name: str) -> None:
        if self.__dict__.get(_FROZEN, False):
            raise _refusal(self, name)
        object.__delattr__(self, name)


def _refusal(obj: object, name: str) -> FrozenInstanceError:
    """The error of an assignment to ``name`` of a frozen ``obj``: what it is, what to do instead."""
    kind = type(obj).__name__
    return FrozenInstanceError(f"{kind} is frozen: cannot assign to {name!r}; a changed setting is a new {kind}")
