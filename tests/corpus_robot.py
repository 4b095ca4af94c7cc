"""Bad-input cases: URDFs and robot loading (run by tests/test_bad_inputs.py)."""

from __future__ import annotations

from corpus import Case

CASES: list[Case] = []
