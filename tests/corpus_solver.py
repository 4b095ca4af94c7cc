"""Bad-input cases: solve, repeat, paths and their numeric options (run by tests/test_bad_inputs.py)."""

from __future__ import annotations

from corpus import Case

CASES: list[Case] = []
