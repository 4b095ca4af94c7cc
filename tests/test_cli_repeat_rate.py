"""``extjac repeat --rate``: the fixed-rate controller from the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from extjac.bench.run import fitted_panda_map
from extjac.cli.main import main
from helpers import PANDA_FINGERS

PANDA = ["--robot", "panda", "--lock", *PANDA_FINGERS, "--frame", "panda_hand"]


@pytest.fixture(scope="module")
def design_file(panda_robot, tmp_path_factory):
    return str(fitted_panda_map(panda_robot, points=1 << 12)[0].save(tmp_path_factory.mktemp("rate") / "fit.json"))


def _run(capsys, argv):
    code = main(argv)
    out = capsys.readouterr()
    return code, out


def test_json_reports_each_method_at_the_rate(capsys, design_file):
    code, out = _run(capsys, ["repeat", *PANDA, "--rate", "1000", "--cycles", "2", "--period", "1", "--json",
                              "--method", "pinv", "posture", design_file])
    assert code == 0, out.err
    doc = json.loads(out.out)
    assert doc["rate"] == 1000.0 and set(doc["methods"]) == {"pinv", "posture", design_file}
    fitted = doc["methods"][design_file]
    for key in ("drift", "velocity_norm", "max_position_error", "max_orientation_error", "median_step_us",
                "p999_step_us", "loop_durations", "duration", "status"):
        assert key in fitted
    assert fitted["status"] == "completed" and len(fitted["drift"]) == 2 and max(fitted["drift"]) <= 1e-9
    assert fitted["max_position_error"] <= 1e-6 and fitted["max_orientation_error"] <= 1e-6
    assert fitted["loop_durations"] == [1.0, 1.0] and fitted["median_step_us"] > 0
    assert doc["methods"]["pinv"]["drift"][0] > 1e-3
    # velocity norm Σ‖Δx‖²/Δt: recomputed from nothing but the joint path would need the ticks; the ODE's
    # ∫‖ẋ‖² of the same loop is the same quantity, so the three methods are within a few per cent of each other
    norms = [m["velocity_norm"] for m in doc["methods"].values()]
    assert max(norms) <= 1.05 * min(norms)


def test_too_fast_is_exit_3_naming_the_joint_and_scale_fixes_it(capsys, design_file):
    argv = ["repeat", *PANDA, "--rate", "1000", "--cycles", "1", "--period", "1", "--radius", "0.15", "--json",
            "--method", design_file]
    code, out = _run(capsys, argv)
    assert code == 3 and "velocity limit" in out.err and "panda_joint" in out.err
    violation = json.loads(out.out)["methods"][design_file]["velocity_violation"]
    assert violation["factor"] > 1.2 and violation["joint"].startswith("panda_joint")
    code, out = _run(capsys, argv + ["--limits", "scale"])
    assert code == 0, out.err
    fitted = json.loads(out.out)["methods"][design_file]
    assert fitted["status"] == "completed" and fitted["duration"] > 1.05 and fitted["velocity_violation"] is None


@pytest.mark.parametrize("argv, message", [
    (["--rate", "0"], "rate"), (["--rate", "nan"], "rate"), (["--rate", "-3"], "rate"), (["--rate", "2e6"], "rate"),
    (["--limits", "scale"], "--rate"), (["--limits", "qp"], "--rate"), (["--method", "posture"], "--rate"),
    (["--rate", "100", "--limits", "clamp"], "clamp"), (["--rate", "100", "--animate", "a.html"], "--animate"),
    (["--rate", "100", "--posture-gain", "2"], "posture"), (["--rate", "1", "--period", "1"], "ticks"),
    (["--rate", "100", "--gamma", "2"], "--gamma"), (["--rate", "1e6", "--period", "1000"], "ticks"),
])
def test_bad_rate_options_are_one_line_and_exit_2(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code = main(["repeat", *PANDA, "--cycles", "1", *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) <= 2 and list(tmp_path.iterdir()) == []


def test_table_and_plot(capsys, tmp_path):
    plot = tmp_path / "loops.png"
    code, out = _run(capsys, ["repeat", *PANDA, "--rate", "500", "--cycles", "2", "--period", "0.5",
                              "--method", "pinv", "posture", "--plot", str(plot)])
    assert code == 0, out.err
    assert "500 Hz" in out.out and "posture" in out.out and plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = [line for line in out.out.splitlines() if line.startswith(("pinv", "posture"))]
    assert len(rows) == 2 and all("completed" in r for r in rows)
    assert np.isfinite(float(rows[0].split()[2]))
