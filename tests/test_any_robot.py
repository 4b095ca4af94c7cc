"""Any robot on the first try: the whole design workflow with defaults only.

For serial arms of example-robot-data nobody tuned extjac for, arms on floating bases
(talos, pr2, romeo: the base fixed by default), a URDF whose meshes are missing, a planar
arm's 2-D task and a 7-joint arm with a prismatic and a continuous joint (URDFs written
for these tests), ``info``, ``fit --path circle``, ``repeat`` (the pseudo-inverse and
the fitted map, five loops of the default circle) and ``animate`` (its default methods)
each succeed with no option but the robot, its tip or frame and, for 6-dof arms, a
position-only task (the planar arm: ``--axes x y``). The fitted map must come back to
its start within 1e-9 rad a loop, with a velocity norm within 10 % of the
pseudo-inverse's.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from extjac.cli import main

DATA = Path(__file__).parent / "data"

ARMS = {
    "panda": ["--robot", "panda", "--tip", "panda_hand"],
    "ur5-position": ["--robot", "ur5", "--frame", "tool0", "--chart", "position"],
    "xarm7": ["--robot", "xarm7"],
    "kinova-position": ["--robot", "kinova", "--frame", "j2s6s200_end_effector", "--chart", "position"],
    "z1": ["--robot", "z1"],  # the arm and its gripper joint: 7 joints, the full task
    "bravo7-position": ["--robot", "bravo7_gripper", "--tip", "grasping_poing", "--chart", "position"],
    "so100-position": ["--robot", "so100", "--tip", "gripper", "--chart", "position"],
    "baxter-left": ["--robot", "baxter", "--tip", "left_gripper"],
    "tiago-arm": ["--robot", "tiago", "--tip", "arm_tool_link", "--lock", "torso_lift_joint"],
    # written for these tests: a planar arm's 2-D task, and a prismatic and a continuous joint among seven
    "planar4-xy": ["--robot", str(DATA / "planar4.urdf"), "--chart", "position", "--axes", "x", "y"],
    "mixed7": ["--robot", str(DATA / "mixed7.urdf")],
    # floating bases, fixed at the reference pose by default
    "talos-left-arm": ["--robot", "talos", "--tip", "gripper_left_base_link"],
    "pr2-right-arm": ["--robot", "pr2", "--tip", "r_gripper_palm_link"],
    "romeo-left-arm": ["--robot", "romeo", "--tip", "l_wrist"],
}


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def workflow(capsys, tmp_path, robot: list[str]) -> dict:
    """info, fit, repeat and animate with defaults; returns repeat's JSON."""
    assert main(["info", *robot, "--json"]) == 0
    assert _json(capsys)["redundancy"] >= 1
    h = tmp_path / "h.json"
    assert main(["fit", *robot, "--path", "circle", "--out", str(h), "--json"]) == 0  # fitted for repeat's loop
    capsys.readouterr()
    assert main(["repeat", *robot, "--method", "pinv", str(h), "--json"]) == 0
    rep = _json(capsys)
    page = tmp_path / "a.html"
    assert main(["animate", *robot, "--out", str(page)]) == 0  # its defaults: pinv and a design fitted for it
    capsys.readouterr()
    assert page.stat().st_size > 10_000
    text = page.read_text()
    assert "pinv (completed)" in text and "fitted (completed)" in text
    return rep


def check_repeatable_and_close_to_pinv(rep: dict, fitted: str) -> None:
    pinv, fit = rep["methods"]["pinv"], rep["methods"][fitted]
    assert pinv["status"] == fit["status"] == "completed"
    assert rep["cycles"] == len(fit["drift"]) == 5
    per_loop = np.diff(np.concatenate([[0.0], fit["drift"]]))
    assert np.max(np.abs(per_loop)) <= 1e-9, fit["drift"]
    assert abs(fit["velocity_norm"] / pinv["velocity_norm"] - 1) <= 0.10


@pytest.mark.parametrize("name", sorted(ARMS))
def test_defaults_work_on_every_arm(capsys, tmp_path, name):
    rep = workflow(capsys, tmp_path, ARMS[name])
    check_repeatable_and_close_to_pinv(rep, str(tmp_path / "h.json"))


_ARM_WITH_MISSING_MESHES = """<robot name="nomesh">
  <link name="base"><visual><geometry><mesh filename="package://nomesh/meshes/base.stl"/></geometry></visual></link>
{links}
  <link name="tool"/>
  <joint name="tool_joint" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0 0.1 0.15" rpy="0 0 0"/></joint>
</robot>
"""
_LINK = """  <link name="l{i}"><visual><geometry><mesh filename="meshes/l{i}.dae"/></geometry></visual></link>
  <joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>
    <origin xyz="0 0 {z}" rpy="0 0 0"/><axis xyz="{axis}"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>"""


def test_a_urdf_whose_meshes_are_missing_loads_fits_and_repeats(capsys, tmp_path):
    """Four joints and a position task (r = 1); every mesh reference points nowhere."""
    axes = ["0 0 1", "0 1 0", "0 1 0", "0 1 0"]
    links = "\n".join(_LINK.format(i=i, parent="base" if i == 0 else f"l{i - 1}", z=0.1 if i == 0 else 0.25,
                                   axis=axes[i]) for i in range(4))
    urdf = tmp_path / "nomesh.urdf"
    urdf.write_text(_ARM_WITH_MISSING_MESHES.format(links=links))
    robot = ["--robot", str(urdf), "--frame", "tool", "--chart", "position"]
    assert main(["info", *robot]) == 0
    warning = capsys.readouterr().err
    assert "extjac: warning:" in warning and ("l0.dae" in warning or "base.stl" in warning)
    rep = workflow(capsys, tmp_path, robot)
    check_repeatable_and_close_to_pinv(rep, str(tmp_path / "h.json"))
