"""The documentation site: it builds in strict mode (a broken link or reference, or any
warning, fails), every Python block of every page runs and prints what the page says,
and the generated command-line reference lists every subcommand."""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.glob("*.md"))


def _python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


PAGES_WITH_CODE = [page for page in PAGES if _python_blocks(page)]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built once with ``mkdocs build --strict`` into a temporary directory."""
    out = tmp_path_factory.mktemp("site")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]),
               NO_MKDOCS_2_WARNING="1")
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)], cwd=ROOT,
                          env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return out


def test_every_page_is_in_the_site(site):
    for page in PAGES:
        built = site / ("index.html" if page.stem == "index" else f"{page.stem}/index.html")
        assert built.is_file(), page.name


def test_cli_reference_lists_every_subcommand(site):
    from extjac.cli.main import COMMANDS, get_parser

    html = (site / "cli" / "index.html").read_text()
    parser = get_parser()
    names = next(a.choices for a in parser._actions if a.choices and isinstance(a.choices, dict))
    assert len(names) == len(COMMANDS) >= 9
    for name, sub in names.items():
        assert f'id="extjac-{name}"' in html, name  # its own section
        for action in sub._actions:  # every option its --help shows is listed
            if action.help == argparse.SUPPRESS:
                continue
            for flag in action.option_strings:
                assert flag in html, (name, flag)


def test_api_reference_renders_the_top_level_names(site):
    html = (site / "api" / "index.html").read_text()
    for name in ("load_robot", "Robot", "FrameTaskMap", "fit_variational", "GeometricAugmenter", "solve", "repeat",
                 "regulate", "Status"):
        assert f'id="extjac.{name}"' in html, name
    assert "::: extjac" not in html  # every directive was rendered


#: What each page's Python prints (the checks of the examples the README used to hold).
def _getting_started(out: list[str]) -> None:
    assert out[0] == "True" and out[1] == "True"  # Eq. 24 agrees; J ω = 0
    assert out[2] == "1 (6, 7)"
    assert out[3] == "pinv completed 0.3874" and out[4] == "eq28 completed 0.3965"
    assert out[5] == "11.199"  # Eq. 28's x5 coefficient, fitted
    status, iterations = out[6].split()
    assert status == "converged" and 1 <= int(iterations) <= 6  # Newton from 0.2 rad
    name, status, drift = out[7].split()
    assert name == "pinv" and status == "completed" and 0.05 < float(drift) < 0.5
    name, status, drift = out[8].split()
    assert name == "variational" and status == "completed" and float(drift) < 1e-8


EXPECTED = {
    "getting-started": _getting_started,
    "paper": lambda out: out == ["0.645166 0.645166"],
    "designs": lambda out: out == ["(1,) (1, 7)", "True (1,)"],
    "robots": lambda out: out == ["7 tool", "('root_joint',) 9", "3 4", "('x', 'y', 'z', 'rz') 3"],
    "scale": lambda out: out == ["True"],
    "controller": lambda out: out == ["True", "completed True"],
    "troubleshooting": lambda out: out == ["['completed', 'converged']", "False"],
    "extending": lambda out: out == ["zxz (3,)"],
    "pink": lambda out: out == ["True"],  # the rest of the page checks itself with asserts
}


def test_every_page_with_code_is_checked():
    assert {page.stem for page in PAGES_WITH_CODE} == set(EXPECTED)


@pytest.mark.parametrize("page", PAGES_WITH_CODE, ids=[p.stem for p in PAGES_WITH_CODE])
def test_page_python_runs(page, tmp_path):
    """A page's blocks, which build on each other, run as one script in a new interpreter:
    a page that registers a method or a chart leaves the registries of this process alone;
    anything a block writes stays in the test's directory."""
    script = "\n".join(_python_blocks(page))
    done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    out = done.stdout.strip().split("\n")
    check = EXPECTED[page.stem]
    result = check(out)
    assert result is None or result, out
