"""Bad-input cases: inverses, task maps, quadrature, region checks, method options."""

from __future__ import annotations

from corpus import Case

CASES: list[Case] = []
