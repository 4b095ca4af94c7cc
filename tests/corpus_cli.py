"""Bad-input cases: the command line's parsing and messages (run by tests/test_bad_inputs.py)."""

from __future__ import annotations

from corpus import Case

CASES: list[Case] = []
