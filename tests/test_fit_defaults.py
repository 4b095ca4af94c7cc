"""``extjac fit`` where the user does not choose: the centre, the half-width, the leaf
coordinates and the rule it chose, and why, on stderr and in the JSON."""

from __future__ import annotations

import json

import numpy as np
import pytest

import extjac
from extjac.cli import main
from helpers import PANDA_FINGERS

Z1_OLD_REFERENCE = ["0", "0.2618", "-0.2618", "0", "0", "0", "-0.2"]  # 0.37 rad from its straight posture


def _fit(capsys, tmp_path, *argv: str) -> tuple[int, dict, str]:
    out = tmp_path / "h.json"
    code = main(["fit", *argv, "--out", str(out), "--json"])
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if code == 0 else {}), captured.err


def test_xarm7_defaults_only(capsys, tmp_path):
    """xArm7's reference (all zeros) is singular: the fit centres its box on the task's
    regular reference and says so; every key of before is still there."""
    code, doc, _ = _fit(capsys, tmp_path, "--robot", "xarm7")
    assert code == 0
    task = extjac.FrameTaskMap(extjac.load_robot("xarm7"), "link_eef", "zxz")
    assert np.allclose(doc["center"], task.reference, rtol=0, atol=1e-12) and doc["half_width"] == 0.5
    assert set(doc) >= {"robot", "frame", "degree", "out", "omega", "leaf", "coefficients", "error",
                        "relative_error", "omega_norm_sq", "condition", "rule", "points", "region", "inspection",
                        "wall_time", "center", "half_width", "choices"}
    choices = doc["choices"]
    assert choices["center"]["reason"].startswith("the task's reference configuration: the robot's reference")
    assert "> 100 within 0.25 of it: moved" in choices["center"]["reason"]  # its zero posture is singular
    assert choices["half_width"] == {"value": 0.5, "reason": "the default: the box is regular", "tried": []}
    assert choices["leaf"]["leaf"] == doc["leaf"] and "failed the region's inspection" in choices["leaf"]["reason"]
    assert choices["leaf"]["choice"]["exhaustive"] and choices["rule"]["rule"] == "graded"
    assert 0 < doc["relative_error"] < 0.5


def test_the_default_box_is_halved_until_it_is_regular_and_fit_says_so(capsys, tmp_path):
    """Z1 (7 joints with the gripper) centred 0.37 rad from its straight posture: the
    box of 0.5 rad contains a singular set for every leaf choice, 0.25 does not."""
    argv = ["--robot", "z1", "--center", *Z1_OLD_REFERENCE, "--rule", "sobol", "--points", "1024"]
    code, doc, _ = _fit(capsys, tmp_path, *argv)
    assert code == 0 and doc["half_width"] == 0.25 and doc["center"] == [float(v) for v in Z1_OLD_REFERENCE]
    half = doc["choices"]["half_width"]
    assert [t["half_width"] for t in half["tried"]] == [0.5]
    assert "singular configuration of omega" in half["tried"][0]["reason"]
    assert half["reason"].startswith("the default 0.5 rad halved 1 time(s)")
    assert doc["choices"]["center"]["reason"] == "--center" and doc["choices"]["rule"]["reason"] == "--rule"
    # text mode: the same on stderr, one line each
    assert main(["fit", *argv, "--out", str(tmp_path / "t.json")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert any(line.startswith("extjac fit: half-width  0.25 rad: the default 0.5 rad halved 1 time(s)")
               for line in err)
    assert any(line.startswith("extjac fit: leaf        x") for line in err)
    assert any(line.startswith("extjac fit: centre      [0.0, 0.2618") for line in err)


def test_a_given_half_width_is_not_halved(capsys, tmp_path):
    argv = ["--robot", "z1", "--center", *Z1_OLD_REFERENCE, "--half-width", "0.5", "--rule", "sobol"]
    code, _, err = _fit(capsys, tmp_path, *argv)
    assert code == 2 and "singular configuration of omega" in err and "half-widths" not in err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "h.json").exists()


def test_no_regular_box_after_the_halvings_is_one_clear_error(capsys, tmp_path):
    """Centred on xArm7's singular zero posture, no box is regular."""
    code, _, err = _fit(capsys, tmp_path, "--robot", "xarm7", "--center", *["0"] * 7)
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "not regular at half-widths 0.5, 0.25, 0.125, 0.0625 rad" in err
    assert "give --region, --center, --half-width or --leaf" in err


def test_a_given_leaf_is_used_and_checked_before_any_halving(capsys, tmp_path):
    argv = ["--robot", "panda", "--lock", *PANDA_FINGERS, "--frame", "panda_hand", "--rule", "sobol",
            "--points", "1024"]
    code, doc, _ = _fit(capsys, tmp_path, *argv, "--leaf", "7")
    assert code == 0 and doc["leaf"] == [7] and doc["choices"]["leaf"]["reason"] == "--leaf"
    code, _, err = _fit(capsys, tmp_path, *argv, "--leaf", "9")
    assert code == 2 and "--leaf must be in 1..7 (1-based joint coordinates), got 9" in err
    assert "half-widths" not in err


def test_polycrank_keeps_the_papers_defaults(capsys, tmp_path):
    code, doc, _ = _fit(capsys, tmp_path, "--rule", "sobol", "--points", "1024")
    assert code == 0 and doc["leaf"] == [4] and doc["center"] is None and doc["half_width"] is None
    assert doc["choices"]["region"] == "the paper's region D"
    assert doc["choices"]["leaf"]["reason"] == "the paper's x4 (Eq. 26 in closed form)"
    code, doc, _ = _fit(capsys, tmp_path, "--omega", "task", "--rule", "sobol", "--points", "1024")
    assert code == 0 and doc["leaf"] == [4] and doc["choices"]["leaf"]["reason"] == "the paper's x4"


def test_a_fifteen_joint_chain_with_defaults_only(capsys, tmp_path):
    """The graded tensor rule over its 13 dependent coordinates would have 1e10 points:
    fit takes Sobol points instead and says so; the inspection runs on lines."""
    from chain_robot import write_chain

    code, doc, _ = _fit(capsys, tmp_path, "--robot", str(write_chain(tmp_path)), "--degree", "1")
    assert code == 0 and doc["rule"]["rule"] == "sobol" and doc["inspection"]["design"] == "lines"
    assert "Sobol points instead" in doc["choices"]["rule"]["reason"]
    assert not doc["choices"]["leaf"]["choice"]["exhaustive"] and len(doc["leaf"]) == 9


@pytest.mark.parametrize("argv", [
    ["--robot", "xarm7"],
    ["--robot", "kinova", "--frame", "j2s6s200_end_effector", "--chart", "position"],
    ["--robot", "panda", "--lock", *PANDA_FINGERS, "--frame", "panda_hand"],
    ["--robot", "z1"],
    ["--robot", "ur5", "--frame", "tool0", "--chart", "position"],
])
def test_any_robot_on_the_first_try(capsys, tmp_path, argv):
    code, doc, err = _fit(capsys, tmp_path, *argv)
    assert code == 0, err
    assert doc["half_width"] in (0.5, 0.25) and doc["relative_error"] < 0.5
    assert extjac.load_robot(argv[1], lock_joints=PANDA_FINGERS if "panda" in argv else ()).joint_limits.contains(
        np.array(doc["center"]))
