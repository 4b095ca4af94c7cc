"""Regenerate the figure shown in the README (docs/images/repeatability.png).

    python scripts/make_readme_figure.py

It runs ``extjac reproduce`` into a temporary directory and copies its
repeatability figure there (the README and the documentation show it).
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from extjac.paper.experiments import reproduce

HERE = Path(__file__).resolve().parents[1] / "docs" / "images"


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        results = reproduce(tmp, animation=False)
        shutil.copy(results["files"]["figure_repeatability"], HERE / "repeatability.png")
    print(f"wrote {HERE / 'repeatability.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
