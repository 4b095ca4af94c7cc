"""Bad-input cases: augmenter, path and description files (bounded reads, schema checks)."""

from __future__ import annotations

from corpus import Case

CASES: list[Case] = []
