"""The README's Python example runs as written."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a Python example"
    namespace: dict = {}
    for block in blocks:  # later examples build on earlier ones
        exec(compile(block, str(README), "exec"), namespace)
    out = capsys.readouterr().out.split("\n")
    assert out[0] == "True" and out[1] == "True"  # Eq. 24 agrees; J ω = 0
    assert out[2] == "1 (6, 7)"
    assert out[3] == "pinv completed 0.3874" and out[4] == "eq28 completed 0.3965"
    assert out[5] == "11.199"
    status, iterations = out[6].split()
    assert status == "converged" and 1 <= int(iterations) <= 6  # Newton from 0.2 rad
    name, drift = out[7].split()
    assert name == "pinv" and 0.1 < float(drift) < 0.25
    name, drift = out[8].split()
    assert name == "variational" and float(drift) < 1e-8


def test_readme_has_exactly_two_setup_commands():
    text = README.read_text()
    setup = text.split("## Set up", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```sh\n(.*?)```", setup, flags=re.S)
    assert len(commands) == 2
    assert commands[0].strip().endswith("extjac reproduce")  # the main job
    ci = (README.parent / ".ci" / "run").read_text()
    assert commands[1].strip() in ci  # CI runs the README's test command
