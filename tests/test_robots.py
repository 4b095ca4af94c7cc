"""Beyond POLYCRANK: Panda (r = 1), UR5 position-only (r = 3), xArm7; charts; URDF packages."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import extjac
from extjac.augmenters import MonomialBasis, fit_variational
from extjac.cli import main
from extjac.codistribution import TaskCodistribution
from extjac.cyclic import circle, repeat
from extjac.errors import ExtjacWarning, InvalidValueError, URDFError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.methods import MethodOptions, make_inverse
from extjac.quadrature import GaussRule, Region
from extjac.robot import polycrank_urdf_path
from extjac.solver import solve
from helpers import BOX_STL, central_difference

PANDA = ["--robot", "panda", "--lock", "panda_finger_joint1", "panda_finger_joint2", "--frame", "panda_hand"]
UR5_X0 = np.array([0.0, -1.0, 1.5, -0.5, 1.2, 0.3])


@pytest.fixture(scope="module")
def panda_task(panda_robot):
    return extjac.FrameTaskMap(panda_robot, "panda_hand", "zxz")


@pytest.fixture(scope="module")
def panda_fit(panda_robot, panda_task):
    """A degree-2 fit on a box of ±0.3 rad around the loop's start, clipped to the limits."""
    region = Region.around(panda_robot.x_reference, 0.3, panda_robot.lower_limits, panda_robot.upper_limits)
    return fit_variational(panda_task, region, MonomialBasis.full(7, 2), GaussRule(4))


@pytest.fixture(scope="module")
def panda_loops(panda_robot, panda_task, panda_fit):
    x0 = panda_robot.x_reference
    path = circle(panda_task, x0, 0.05, period=10.0)
    out = {"pinv": repeat(panda_task, PseudoInverse(), x0, path, 10),
           "fitted": repeat(panda_task, ExtendedJacobian(panda_fit.augmenter), x0, path, 10)}
    for seed in (3, 4, 5):
        inverse = make_inverse("nonoptimal", panda_task, MethodOptions(seed=seed))
        out[f"random{seed}"] = repeat(panda_task, inverse, x0, path, 10)
    return out


def test_panda_fitted_map_is_repeatable(panda_loops):
    fitted = panda_loops["fitted"]
    assert fitted.status == "completed" and fitted.drift.size == 10
    assert np.max(fitted.drift_per_cycle) <= 1e-8 and np.max(fitted.drift) <= 1e-8
    assert panda_loops["pinv"].drift[-1] > 1e-3


def test_panda_fitted_map_is_close_to_pinv_and_random_maps_are_not(panda_loops):
    pinv = panda_loops["pinv"].velocity_norm
    assert abs(panda_loops["fitted"].velocity_norm / pinv - 1) <= 0.25
    for seed in (3, 4, 5):
        r = panda_loops[f"random{seed}"]
        # a random map either runs into an algorithmic singularity or moves much more
        assert r.status == "algorithmic_singularity" or r.velocity_norm > 1.25 * pinv


def test_panda_fit_uses_the_symmetries(panda_fit):
    # rotating joint 1 or the hand's joint 7 does not change the null space of the hand task
    assert panda_fit.system.report.dependent == (1, 2, 3, 4, 5)
    assert panda_fit.augmenter.info.robot == "panda" and panda_fit.relative_error < 0.2


def test_ur5_position_only_redundancy_three():
    robot = extjac.load_robot("ur5")
    task = extjac.FrameTaskMap(robot, "tool0", "position")
    assert task.redundancy == 3
    region = Region.around(UR5_X0, 0.3, robot.lower_limits, robot.upper_limits)
    fit = fit_variational(task, region, MonomialBasis.full(6, 2), GaussRule(4))
    aug = fit.augmenter
    assert aug.r == 3
    inv = ExtendedJacobian(aug)
    X = region.lower + region.widths * np.random.default_rng(0).uniform(size=(20, 6))
    J = task.jacobian(X)
    keep = inv.condition(X, J) < 1e6
    JE = inv.matrix(X[keep], J[keep])
    assert keep.sum() > 10
    assert np.max(np.abs(J[keep] @ JE - np.eye(3))) <= 1e-10
    assert np.max(np.abs(aug.differential(X[keep]) @ JE)) <= 1e-10
    path = circle(task, UR5_X0, 0.05)
    pinv = repeat(task, PseudoInverse(), UR5_X0, path, 5)
    ext = repeat(task, inv, UR5_X0, path, 5)
    assert np.max(ext.drift) <= 1e-8 and pinv.drift[-1] > 1e-3


def test_omega_and_h_do_not_depend_on_the_chart(panda_robot, panda_fit):
    """The null space of every chart's Jacobian is the same; one fitted h serves all charts."""
    charts = ["zxz", "zyx", "xyz", "log"]
    tasks = [extjac.FrameTaskMap(panda_robot, "panda_hand", c) for c in charts]
    rng = np.random.default_rng(4)
    X = panda_robot.x_reference + rng.uniform(-0.3, 0.3, size=(10, 7))
    ref = TaskCodistribution(tasks[0], leaf=(0,)).value(X)
    for task in tasks:
        J = task.jacobian(X)  # the chart's own Jacobian
        assert np.max(np.abs(np.einsum("nij,nrj->nri", J, ref))) < 1e-9 * np.max(np.abs(ref))
        assert np.allclose(TaskCodistribution(task, leaf=(0,)).value(X), ref, atol=1e-10)
    inv = ExtendedJacobian(panda_fit.augmenter)
    x0 = panda_robot.x_reference
    goal = x0 + np.array([0.1, 0.1, -0.1, 0.1, 0.1, -0.1, 0.1])
    finals = []
    for task in tasks:
        traj = solve(task, inv, x0, task.value(goal))
        assert traj.status == "completed" and traj.final_task_error < 1e-3
        finals.append(traj.x_final)
    # same h, same target pose: the same joint configuration whatever the chart
    assert np.max(np.abs(np.array(finals) - finals[0])) < 1e-4


def test_log_chart_regulation_on_panda(panda_robot):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "log")
    x0 = panda_robot.x_reference
    target = task.value(x0 + 0.4)
    J = task.jacobian(x0, reference=target)
    J_fd = central_difference(lambda y: task.value(y, reference=target), x0)
    assert np.max(np.abs(J - J_fd)) < 1e-7
    traj = solve(task, PseudoInverse(), x0, target)
    assert abs(traj.final_task_error / traj.initial_task_error / np.exp(-10) - 1) < 1e-3


# ----------------------------------------------------------------- the command line, end to end


def test_panda_end_to_end_from_the_command_line(tmp_path, capsys):
    assert main(["info"] + PANDA + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["redundancy"] == 1
    h = tmp_path / "panda.json"
    assert main(["fit"] + PANDA + ["--degree", "2", "--rule", "gauss", "--points", "1024", "--half-width", "0.3",
                                   "--out", str(h), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["points"] == 1024
    target = ["--target", "0.45", "0.1", "0.45", "0.2", "2.9", "0.3", "--chart", "zxz"]  # ZXZ angles
    for method in ("pinv", str(h), "geometric"):
        assert main(["solve"] + PANDA + target + ["--method", method, "--json"]) == 0
        out = json.loads(capsys.readouterr().out)
        assert out["status"] == "completed" and out["final_task_error"] < 1e-4, method
    assert main(["repeat"] + PANDA + ["--method", "pinv", str(h), "--cycles", "2", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)["methods"]
    assert rep[str(h)]["drift"][-1] < 1e-8 and rep["pinv"]["drift"][-1] > 1e-3
    page = tmp_path / "panda.html"
    capsys.readouterr()
    assert main(["animate"] + PANDA + target + ["--methods", "pinv", str(h), "--out", str(page)]) == 0
    assert "MB of a 5 MB budget" in capsys.readouterr().out  # drawn from its meshes
    assert 500_000 < page.stat().st_size < 5_000_000  # the meshes in it, decimated, once for both copies


def test_xarm7_end_to_end(tmp_path, capsys):
    robot = ["--robot", "xarm7", "--frame", "link_eef"]
    x0 = ["--x0", "0", "0.3", "0", "0.8", "0", "0.5", "0"]
    h = tmp_path / "xarm.json"
    assert main(["fit"] + robot + ["--center", "0", "0.3", "0", "0.8", "0", "0.5", "0", "--half-width", "0.25",
                                   "--rule", "gauss", "--points", "1024", "--out", str(h)]) == 0
    capsys.readouterr()
    # (the geometric design through Pinocchio integrates the characteristics at every
    # step, which is slow: it is exercised on Panda above, not here)
    assert main(["repeat"] + robot + x0 + ["--method", "pinv", str(h), "--cycles", "2",
                                          "--plot", str(tmp_path / "x.png"), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)["methods"]
    assert rep[str(h)]["drift"][-1] < 1e-8 and rep["pinv"]["drift"][-1] > 1e-4
    assert (tmp_path / "x.png").stat().st_size > 10_000


# ------------------------------------------------------------------------------ bad input


def test_frame_fixed_to_the_base(panda_robot):
    with pytest.raises(InvalidValueError, match="frame 'panda_link0' is fixed to the base"):
        extjac.FrameTaskMap(panda_robot, "panda_link0")


def test_task_larger_than_the_robot():
    robot = extjac.load_robot(polycrank_urdf_path(), lock_joints=["joint6", "joint7"])
    with pytest.raises(InvalidValueError, match="dimension 6 .* only 5 joints"):
        extjac.FrameTaskMap(robot, "tool", "zxz")


def test_no_redundancy_is_said(capsys):
    assert main(["info", "--robot", "ur5", "--frame", "tool0"]) == 0
    assert "no redundancy" in capsys.readouterr().out
    assert main(["fit", "--robot", "ur5", "--frame", "tool0", "--out", "/tmp/never.json"]) == 2
    assert "no redundancy" in capsys.readouterr().err


def test_start_outside_the_joint_limits(panda_robot, panda_task):
    x0 = panda_robot.x_reference.copy()
    x0[3] = 0.0  # panda_joint4 must stay below -0.0698
    with pytest.raises(InvalidValueError, match="joint 'panda_joint4' would be 0, above its upper limit"):
        solve(panda_task, PseudoInverse(), x0, panda_task.value(panda_robot.x_reference))


def test_leaving_the_fitted_region_warns_once(panda_robot, panda_task, panda_fit, capsys):
    x0 = panda_robot.x_reference
    far = panda_task.value(x0 + np.array([0.6, 0.0, 0.0, 0.3, 0.0, 0.0, 0.0]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        traj = solve(panda_task, ExtendedJacobian(panda_fit.augmenter), x0, far)
    mine = [w for w in caught if issubclass(w.category, ExtjacWarning)]
    assert len(mine) == 1 and "leaves the region" in str(mine[0].message) and "rad" in str(mine[0].message)
    assert traj.outside_region["by"] > 0


def test_urdf_with_package_meshes(tmp_path):
    pkg = tmp_path / "pkgs" / "tinybot" / "meshes"
    pkg.mkdir(parents=True)
    (pkg / "box.stl").write_text(BOX_STL)
    robots = tmp_path / "robots"
    robots.mkdir()
    urdf = robots / "tinybot.urdf"
    urdf.write_text(_TINYBOT)
    robot = extjac.load_robot(urdf, package_dirs=[tmp_path / "pkgs"])
    assert robot.nx == 4 and robot.visual_model.ngeoms == 4
    task = extjac.FrameTaskMap(robot, "tip", "position")
    assert task.redundancy == 1
    with pytest.raises(URDFError, match=r"package://tinybot/meshes/box.stl could not be found; searched"):
        extjac.load_robot(urdf, meshes="required")




def _link(name):
    return (f'<link name="{name}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" '
            f'iyz="0" izz="0.01"/></inertial><visual><geometry><mesh filename="package://tinybot/meshes/box.stl"/>'
            f"</geometry></visual></link>")


def _joint(i, parent, child, xyz, axis):
    return (f'<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>')


_TINYBOT = (
    '<robot name="tinybot"><link name="base"/>'
    + "".join(_link(f"l{i}") for i in range(1, 5))
    + _joint(1, "base", "l1", "0 0 0.1", "0 0 1")
    + _joint(2, "l1", "l2", "0 0 0.1", "0 1 0")
    + _joint(3, "l2", "l3", "0.3 0 0", "0 1 0")
    + _joint(4, "l3", "l4", "0.3 0 0", "0 1 0")
    + '<joint name="tipj" type="fixed"><parent link="l4"/><child link="tip"/><origin xyz="0.2 0 0"/></joint>'
    + '<link name="tip"/></robot>'
)


def test_worked_example_script(tmp_path, capsys):
    import importlib.util
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "panda_pick_and_place.py"
    spec = importlib.util.spec_from_file_location("panda_pick_and_place", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--out", str(tmp_path), "--cycles", "2"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split() for line in out.splitlines() if line.split()[:1] in (["pinv"], ["fitted"])}
    assert float(rows["fitted"][-2]) < 1e-8 < 1e-3 < float(rows["pinv"][-2])  # drift after the last cycle (rad)
    assert {p.name for p in tmp_path.iterdir()} >= {"panda_loop.json", "panda_drift.png", "panda_loop.html"}


def test_ur5_position_only_from_the_command_line(tmp_path, capsys):
    robot = ["--robot", "ur5", "--frame", "tool0", "--chart", "position"]
    x0 = ["0", "-1.0", "1.5", "-0.5", "1.2", "0.3"]
    assert main(["info"] + robot + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["redundancy"] == 3
    h = tmp_path / "ur5.json"
    assert main(["fit"] + robot + ["--center"] + x0 + ["--half-width", "0.3", "--rule", "gauss", "--points",
                                                       "256", "--out", str(h), "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["leaf"]) == 3
    target = ["--target", "0.3", "0.2", "0.5"]
    for method in ("pinv", str(h)):
        assert main(["solve"] + robot + ["--x0"] + x0 + target + ["--method", method, "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["status"] == "completed"
    page = tmp_path / "ur5.html"
    capsys.readouterr()
    assert main(["animate"] + robot + ["--x0"] + x0 + target + ["--methods", "pinv", str(h), "--out", str(page)]) == 0
    assert "MB of a 5 MB budget" in capsys.readouterr().out  # drawn from its meshes
    assert 500_000 < page.stat().st_size < 5_000_000
    # the geometric design for r = 3 (Python reference), its zero-leaf through the start: a run to the target
    capsys.readouterr()  # what animate printed
    assert main(["solve"] + robot + ["--x0"] + x0 + target + ["--method", "geometric", "--zero-leaf"] + x0
                + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "completed"
