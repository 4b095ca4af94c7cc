"""A design fitted for one loop (:mod:`extjac.loop_fit`, ``extjac fit --path``).

On the Unitree Z1 and the Panda: the design fitted around the default circle's joint
trajectory completes five loops of it and comes back within 1e-9 rad a loop, inside the
box it was fitted on, at most 1.10 times the pseudo-inverse's velocity norm; the file
records the loop, and ``repeat`` warns when it runs another."""

from __future__ import annotations

import json

import numpy as np
import pytest

import extjac
from extjac.cli import main
from extjac.cyclic import repeat
from extjac.default_loop import DEFAULT_NORMAL, DEFAULT_SIZE, loop_path
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.loop_fit import fit_for_loop, loop_mismatch


@pytest.mark.parametrize(("name", "options"), [("z1", {}), ("panda", {"tip": "panda_hand"})])
def test_the_loop_design_is_repeatable_on_its_loop_inside_its_box(name, options):
    robot = extjac.load_robot(name, **options)
    task = extjac.FrameTaskMap(robot, robot.tip if isinstance(robot.tip, str) else None, "log")
    x0 = task.reference
    path = loop_path(task, x0, "circle", DEFAULT_SIZE, 10.0, DEFAULT_NORMAL)
    loop = {"path": "circle", "radius": DEFAULT_SIZE}
    fit = fit_for_loop(task, x0, path, loop)
    assert fit.augmenter.metadata["loop"] == loop
    design = repeat(task, ExtendedJacobian(fit.augmenter), x0, path, 5)
    pinv = repeat(task, PseudoInverse(), x0, path, 5)
    assert design.status.success and max(design.drift) <= 1e-9, design.drift
    assert pinv.drift[-1] > 1e-4
    assert design.velocity_norm <= 1.10 * pinv.velocity_norm
    box = fit.system.region
    assert np.all(box.contains(design.trajectory.x))


def test_loop_mismatch_names_what_differs():
    a = {"path": "circle", "radius": 0.05, "normal": [0.0, 0.0, 1.0]}
    assert loop_mismatch(a, dict(a)) is None and loop_mismatch(None, a) is None
    assert loop_mismatch(a, dict(a, radius=0.03)) == "its radius was 0.05, this loop's is 0.03"
    assert loop_mismatch(a, dict(a, normal=[0.0, 1.0, 0.0])).startswith("its normal was")


def test_cli_fit_path_records_the_loop_and_repeat_warns_on_another(capsys, tmp_path):
    h = tmp_path / "h.json"
    assert main(["fit", "--robot", "z1", "--path", "circle", "--out", str(h), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["loop"]["radius"] == DEFAULT_SIZE
    assert json.loads(h.read_text())["metadata"]["loop"]["path"] == "circle"
    assert main(["repeat", "--robot", "z1", "--method", str(h), "--cycles", "1"]) == 0
    assert "fitted for another loop" not in capsys.readouterr().err
    assert main(["repeat", "--robot", "z1", "--method", str(h), "--cycles", "1", "--radius", "0.03"]) == 0
    assert "fitted for another loop (its radius was 0.05, this loop's is 0.03)" in capsys.readouterr().err


@pytest.mark.parametrize(("extra", "words"), [
    (["--radius", "0.1"], "--radius shapes the loop of --path"),
    (["--path", "circle", "--half-width", "0.2"], "--half-width gives the fit's box"),
    (["--path", "circle", "--design", "geometric"], "--path fits a variational design"),
    (["--path", "circle", "--csv", "a.csv"], "--csv is for --path csv"),
])
def test_cli_fit_path_refuses_what_does_not_go_with_it(capsys, tmp_path, extra, words):
    out = tmp_path / "h.json"
    assert main(["fit", "--robot", "z1", *extra, "--out", str(out)]) == 2
    assert words in capsys.readouterr().err and not out.exists()
