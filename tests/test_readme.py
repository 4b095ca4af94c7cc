"""The README: its Python example runs as written and prints what it says, its two
set-up commands are the ones CI runs, and it stays a five-minute read."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

#: The README is read in five minutes; the rest is on the documentation site.
MAX_LINES = 200
#: The example comes early and stays short.
EXAMPLE_BY_LINE = 60
EXAMPLE_MAX_LINES = 20


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_python_example_runs(capsys):
    blocks = _python_blocks(README.read_text())
    assert blocks, "the README has a Python example"
    namespace: dict = {}
    for block in blocks:  # later examples build on earlier ones
        exec(compile(block, str(README), "exec"), namespace)
    out = capsys.readouterr().out.split("\n")
    assert out[0] == "pinv completed 0.3874" and out[1] == "eq28 completed 0.3965"  # Table 1, Problem 2
    name, drift = out[2].split()
    assert name == "pinv" and 0.1 < float(drift) < 0.25
    name, drift = out[3].split()
    assert name == "variational" and float(drift) < 1e-8


def test_readme_is_short_and_its_example_comes_early():
    text = README.read_text()
    lines = text.splitlines()
    assert len(lines) <= MAX_LINES
    start = lines.index("```python") + 1
    assert start <= EXAMPLE_BY_LINE
    blocks = _python_blocks(text)
    assert len(blocks) == 1 and blocks[0].count("\n") <= EXAMPLE_MAX_LINES


def test_readme_has_exactly_two_setup_commands():
    text = README.read_text()
    setup = text.split("## Set up", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```sh\n(.*?)```", setup, flags=re.S)
    assert len(commands) == 2
    assert commands[0].strip().endswith("extjac reproduce")  # the main job
    ci = (README.parent / ".ci" / "run").read_text()
    assert commands[1].strip() in ci  # CI runs the README's test command


def test_readme_links_and_picture_exist():
    """Every relative link of the README (docs pages, the figure, examples/) is a file
    or folder of the repository; the picture is a small committed PNG."""
    text = README.read_text()
    targets = re.findall(r"\]\(([^)#\s]+)\)", text)
    local = [t for t in targets if "://" not in t]
    assert any(t.startswith("docs/") and t.endswith(".md") for t in local)
    for target in local:
        assert (ROOT / target).exists(), target
    pictures = re.findall(r"!\[[^\]]*\]\(([^)]+\.png)\)", text)
    assert pictures and all(p.startswith("docs/images/") for p in pictures)
    for picture in pictures:
        data = (ROOT / picture).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) < 200_000
