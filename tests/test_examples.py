"""The numbered examples run with their small setting (``--quick``), write only into
the directory they are given, and print what their docstrings promise."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("[0-9][0-9]_*.py"))


def _run(script: Path, tmp_path: Path, *extra: str) -> tuple[str, Path]:
    """Run an example from an empty working directory; (its stdout, its output directory)."""
    cwd, out = tmp_path / "cwd", tmp_path / "out"
    cwd.mkdir()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]),
               MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(script), "--quick", "--out", str(out), *extra], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert not any(cwd.iterdir()), "an example wrote outside its --out directory"
    return done.stdout, out


def test_examples_are_numbered_in_order():
    numbers = [int(script.name[:2]) for script in EXAMPLES]
    assert numbers == list(range(1, len(EXAMPLES) + 1)) and len(EXAMPLES) >= 8


def _script(number: int) -> Path:
    return next(s for s in EXAMPLES if s.name.startswith(f"{number:02d}_"))


def test_01_reproduce_paper(tmp_path):
    out, where = _run(_script(1), tmp_path)
    assert "0.645166 (paper 0.645166)" in out  # the pseudo-inverse, Problem 1, all six digits
    table = json.loads((where / "table1.json").read_text())
    for method, value in table["extjac"]["1"].items():
        assert value == pytest.approx(table["paper"]["1"][method], rel=1e-3)  # geometric: 0.043 %


def test_02_fit_panda_loop(tmp_path):
    out, where = _run(_script(2), tmp_path)
    assert (where / "panda_h.json").is_file() and out.splitlines()[1].startswith("completed")
    drifts = [float(d) for d in out.split("[", 1)[1].split("]")[0].replace("'", "").split(",")]
    assert len(drifts) == 2 and max(drifts) < 1e-8


def test_03_compare_pinv(tmp_path):
    out, where = _run(_script(3), tmp_path)
    rows = {line.split()[0]: line.split()[1:] for line in out.splitlines()[1:4]}
    assert set(rows) == {"pinv", "variational", "geometric"}
    assert all(status == "completed" for status, _, _ in rows.values())
    assert float(rows["pinv"][2]) > 0.05  # the pseudo-inverse drifts
    assert float(rows["variational"][2]) < 1e-8 and float(rows["geometric"][2]) < 1e-8
    norm = float(rows["pinv"][1])  # the fitted designs move about as little as the pseudo-inverse
    assert float(rows["variational"][1]) == pytest.approx(norm, rel=0.01)
    assert (where / "drift.png").read_bytes().startswith(b"\x89PNG")


def test_04_animate(tmp_path):
    out, where = _run(_script(4), tmp_path)
    page = (where / "animation.html").read_text()
    assert "wrote" in out and "<html" in page.lower() and "20 frames" in out  # 10 fps for 2 s


def test_05_position_only(tmp_path):
    out, where = _run(_script(5), tmp_path)
    assert out.splitlines()[0] == "task m = 3 on n = 7 joints: r = 4"
    report = json.loads((where / "position_only.json").read_text())
    assert report["pinv"]["status"] == report["variational"]["status"] == "completed"
    assert report["pinv"]["drift"][-1] > 1e-3 and report["variational"]["drift"][-1] < 1e-8


def test_06_fixed_rate_loop(tmp_path):
    _, where = _run(_script(6), tmp_path)
    report = json.loads((where / "fixed_rate.json").read_text())
    assert report["rate_hz"] == 100 and report["loops"] == 2
    pinv, posture, fitted = report["pinv"], report["posture"], report["fitted"]
    assert pinv["status"] == posture["status"] == fitted["status"] == "completed"
    # with feedback on h every tick, the fitted design comes back; the pseudo-inverse drifts
    assert max(fitted["drift"]) <= 1e-9 and max(posture["drift"]) <= 1e-9 and pinv["drift"][0] > 1e-3
    assert fitted["max_position_error"] <= 1e-6


def test_07_dask_fit(tmp_path):
    out, where = _run(_script(7), tmp_path, "--workers", "2")
    difference = float(out.split("largest coefficient difference ")[1].split()[0])
    assert difference <= 1e-12  # the chunks' sums are added in order: the same fit
    assert (where / "panda_h_dask.json").is_file()


def test_08_mujoco_loop(tmp_path):
    pytest.importorskip("mujoco")  # the sim extra
    out, where = _run(_script(8), tmp_path)
    report = json.loads((where / "mujoco_loop.json").read_text())
    assert report["rate_hz"] == 1000 and report["loops"] == 3
    assert [line.split()[0] for line in out.splitlines()] == ["fitted", "pinv", "posture"]
    # the simulated joints come back for the repeatable designs, not for the pseudo-inverse
    assert report["fitted"][-1] <= 1e-5 and report["posture"][-1] <= 1e-5 and report["pinv"][-1] > 1e-2
