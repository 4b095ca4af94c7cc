"""What a controller must keep to carry on its loop after a restart."""

from __future__ import annotations

import json
from typing import Any, NamedTuple

import numpy as np

from ..errors import InvalidValueError

__all__ = ["ControllerState"]


class ControllerState(NamedTuple):
    """A controller's state between two ticks.

    Attributes:
        x: The joint coordinates of the last tick (rad), shape (n,).
        anchor: What the design holds fixed from the start: h₀ = h(x₀) (shape (r,)) for
            an extended Jacobian, the rest configuration x₀ (n,) for the posture
            baseline, empty for the pseudo-inverse.
        tick: Ticks taken since the start.
        owner: What the state belongs to, "robot/frame/design kind" ("" where unknown):
            a controller refuses to restore another's.
    """

    x: np.ndarray
    anchor: np.ndarray
    tick: int
    owner: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The state, JSON-ready (floats written exactly: ``repr`` round-trips)."""
        return {"x": self.x.tolist(), "anchor": self.anchor.tolist(), "tick": int(self.tick), "owner": self.owner}

    def dumps(self) -> str:
        """The state as one JSON text (:meth:`loads` reads it back exactly)."""
        return json.dumps(self.to_dict())

    @classmethod
    def loads(cls, text: str) -> ControllerState:
        """A state from :meth:`dumps`.

        Raises:
            InvalidValueError: The text is not a state (which field is missing or wrong).
        """
        try:
            doc = json.loads(text)
        except (TypeError, ValueError, RecursionError) as exc:
            raise InvalidValueError(f"a controller state must be a JSON object: {exc}") from None
        if not isinstance(doc, dict) or not {"x", "anchor", "tick"} <= set(doc) <= {"x", "anchor", "tick", "owner"}:
            raise InvalidValueError("a controller state is a JSON object with x, anchor, tick (and owner)")
        owner = doc.get("owner", "")
        if not isinstance(owner, str):
            raise InvalidValueError(f"a controller state's owner must be a string, got {owner!r}")
        if not all(isinstance(v, list) and all(type(a) in (int, float) for a in v) for v in (doc["x"], doc["anchor"])):
            raise InvalidValueError("a controller state's x and anchor must be flat lists of numbers")
        x, anchor = np.array(doc["x"], dtype=float), np.array(doc["anchor"], dtype=float)
        tick = doc["tick"]
        if type(tick) is not int or tick < 0:
            raise InvalidValueError(f"a controller state's tick must be an integer ≥ 0, got {tick!r}")
        if x.ndim != 1 or anchor.ndim != 1 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(anchor))):
            raise InvalidValueError("a controller state's x and anchor must be flat lists of finite numbers")
        return cls(x, anchor, tick, owner)
