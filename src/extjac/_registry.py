"""A registry of named entries, in the order registered: the one place a family
(charts, methods, known tasks) keeps its names and what each name makes.

Registering is cheap and imports nothing heavy (``import extjac`` registers the
paper's task before numpy is loaded); an entry is looked up by name, and the live
:attr:`Registry.names` view lists every name registered so far.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Generic, TypeVar, overload

__all__ = ["Registry", "RegistryNames"]

T = TypeVar("T")


class RegistryNames(Sequence[str]):
    """Names read when used (a name registered later is listed too).

    Args:
        source: Gives the names, in order (e.g. a registry's :meth:`Registry.entries`).
    """

    def __init__(self, source: Callable[[], Iterable[str]]) -> None:
        self._source = source

    @overload
    def __getitem__(self, index: int) -> str: ...

    @overload
    def __getitem__(self, index: slice) -> Sequence[str]: ...

    def __getitem__(self, index: int | slice) -> str | Sequence[str]:
        return tuple(self._source())[index]

    def __len__(self) -> int:
        return len(tuple(self._source()))

    def __iter__(self) -> Iterator[str]:
        return iter(tuple(self._source()))

    def __repr__(self) -> str:
        return repr(tuple(self))


class Registry(Generic[T]):
    """Named entries of one family.

    Args:
        family: What an entry is, for messages ("method", "chart").
    """

    def __init__(self, family: str) -> None:
        self.family = family
        self._entries: dict[str, T] = {}

    def register(self, name: str, entry: T) -> None:
        """Add ``entry`` under ``name``.

        Raises:
            InvalidValueError: ``name`` is not a non-empty lower-case string, or is
                registered already (a second design of one name would be ambiguous).
        """
        if not isinstance(name, str) or not name or name != name.strip().lower():
            from .errors import InvalidValueError

            raise InvalidValueError(f"a {self.family} name must be a non-empty lower-case string, got {name!r}")
        if name in self._entries:
            from .errors import InvalidValueError

            raise InvalidValueError(f"{self.family} {name!r} is registered already; registered: "
                                    f"{', '.join(self._entries)}")
        self._entries[name] = entry

    def get(self, name: str) -> T | None:
        """The entry of ``name``, or None."""
        return self._entries.get(name)

    def entries(self) -> dict[str, T]:
        """A copy of the entries, by name, in the order registered."""
        return dict(self._entries)

    @property
    def names(self) -> RegistryNames:
        """The live view of the registered names."""
        return RegistryNames(self.entries)
