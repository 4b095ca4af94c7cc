"""The command line: ``extjac info`` and how bad input is reported."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import extjac
from extjac.cli import get_parser, main
from helpers import terminal_signals


def test_info_polycrank_text(capsys):
    assert main(["info"]) == 0
    out = capsys.readouterr().out
    assert "polycrank" in out and "dof        7" in out and "r = n - m = 7 - 6 = 1" in out
    assert "joint map  x = T q + c" in out


def test_info_json_panda(capsys):
    argv = ["info", "--robot", "panda", "--frame", "panda_hand", "--lock", "panda_finger_joint1",
            "panda_finger_joint2", "--json"]
    assert main(argv) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dof"] == 7 and info["redundancy"] == 1 and info["task_dim"] == 6
    assert info["frame"] == "panda_hand" and "panda_hand" in info["frames"]
    assert info["joints"][0] == "panda_joint1" and len(info["lower_limits"]) == 7
    assert info["joint_map"] == "identity"


def test_info_position_chart_ur5(capsys):
    assert main(["info", "--robot", "ur5", "--frame", "tool0", "--chart", "position", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["dof"] == 6 and info["task_dim"] == 3 and info["redundancy"] == 3


def test_info_json_polycrank_joint_map(capsys):
    assert main(["info", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["joint_map"][2] == [1, 1, 1, 0, 0, 0, 0]


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["info", "--robot", "nosuchrobot"], "unknown robot 'nosuchrobot'"),
        (["info", "--robot", "/nonexistent/robot.urdf"], "/nonexistent/robot.urdf: file not found"),
        (["info", "--frame", "gripper"], "unknown frame 'gripper'"),
        (["info", "--chart", "zxq"], "unknown chart 'zxq'; valid charts: position, zxz"),
        (["info", "--robot", "panda", "--lock", "finger"], "unknown joint 'finger'"),
        (["info", "--robot", "talos", "--free-base"], "FreeFlyer: it is the floating base"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, fragment):
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("extjac: error: ") and fragment in lines[0]


def test_malformed_urdf_from_the_command_line_has_no_traceback(tmp_path):
    """A real process: C++ parser output must not leak to stderr either."""
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r"><link name="a"/><joint name="j" type="revolute"></robot>')
    out = subprocess.run(
        [sys.executable, "-m", "extjac", "info", "--robot", str(bad)],
        capture_output=True, text=True, env=dict(os.environ),
    )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert str(bad) in lines[0] and "Traceback" not in out.stderr


def test_missing_mesh_from_the_command_line(tmp_path):
    bad = tmp_path / "mesh.urdf"
    bad.write_text('<robot name="r"><link name="a"><visual><geometry><mesh filename="package://p/x.stl"/>'
                   "</geometry></visual></link></robot>")
    out = subprocess.run([sys.executable, "-m", "extjac", "info", "--robot", str(bad)],
                         capture_output=True, text=True)
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert "package://p/x.stl could not be found" in out.stderr


def test_console_script_is_installed():
    import shutil

    exe = shutil.which("extjac", path=os.path.dirname(sys.executable))
    assert exe is not None
    out = subprocess.run([exe, "info", "--json"], capture_output=True, text=True)
    assert out.returncode == 0 and json.loads(out.stdout)["robot"] == "polycrank"


@pytest.mark.parametrize("argv, line", [
    (["info", "--bogus"], "extjac: error: info: unrecognized arguments: --bogus (see extjac info --help)"),
    ([], "extjac: error: the following arguments are required: COMMAND (see extjac --help)"),
    (["solve", "--limits", "loose"], "extjac: error: solve: argument --limits: invalid choice: 'loose' "
                                     "(choose from 'report', 'clamp', 'ignore') (see extjac solve --help)"),
    (["fit", "--memory", "0"], "extjac: error: fit: argument --memory: invalid memory size '0': give a size from "
                               "1M to 1T such as 512M or 2G (MiB without a unit) (see extjac fit --help)"),
    (["solve", "--x0"], "extjac: error: solve: argument --x0: expected at least one argument "
                        "(see extjac solve --help)"),
    (["solve", "--gamma", "-1"], "extjac: error: solve: argument --gamma: gamma must be positive and finite, "
                                 "got -1 (see extjac solve --help)"),
])
def test_argparse_errors_are_one_line_and_exit_2(capsys, argv, line):
    """No usage dump: one line naming the command and the option, and where the help is."""
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == line + "\n"


def test_help_and_version_exit_0(capsys):
    assert main(["solve", "--help"]) == 0
    assert "usage: extjac solve" in capsys.readouterr().out
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("extjac ")


def test_the_console_script_reports_a_parse_error_in_one_line():
    out = subprocess.run([sys.executable, "-m", "extjac", "solve", "--seed", "-1"], capture_output=True, text=True)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr == "extjac: error: solve: argument --seed: seed must be at least 0, got -1 " \
                         "(see extjac solve --help)\n"


def test_parser_lists_info():
    assert "info" in get_parser().format_help()


# --------------------------------------------------------------------------------- solve


def test_solve_json_problem1(capsys):
    assert main(["solve", "--problem", "1", "--method", "pinv", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("method", "problem", "velocity_norm", "final_task_error", "x_final", "theta_max", "gamma", "status"):
        assert key in out
    assert out["method"] == "pinv" and out["problem"] == "1" and out["status"] == "completed"
    assert abs(out["velocity_norm"] / 0.645166 - 1) < 1e-5
    assert out["paper_velocity_norm"] == 0.645166 and len(out["x_final"]) == 7


def test_solve_text_eq28_problem2(capsys):
    assert main(["solve", "--problem", "2", "--method", "eq28"]) == 0
    out = capsys.readouterr().out
    assert "status            completed" in out and "(paper 0.393712" in out


def test_solve_with_an_augmenter_file_and_custom_problem(capsys, tmp_path):
    from extjac import polycrank as pc

    path = pc.eq28_augmenter().save(tmp_path / "h.json")
    argv = ["solve", "--method", str(path), "--x0", "0.8", "3*pi/4", "pi/2", "0.1", "2*pi/3", "pi/6", "pi/2",
            "--target", "0.30", "0.51", "1.60", "pi/2", "pi/2", "pi/2", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["problem"] == "custom" and abs(out["velocity_norm"] / 0.647332 - 1) < 1e-4


def test_solve_discrete_and_other_robot(capsys):
    assert main(["solve", "--problem", "1", "--discrete", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["discrete"] is True
    argv = ["solve", "--robot", "panda", "--lock", "panda_finger_joint1", "panda_finger_joint2", "--frame",
            "panda_hand", "--chart", "position", "--target", "0.4", "0.1", "0.5", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "completed" and out["final_task_error"] < 1e-4 * out["initial_task_error"] * 10


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["solve", "--method", "magic"], "unknown method 'magic'"),
        (["solve", "--x0", "1", "2", "3", "--target", "0", "0", "1", "0", "0", "0"], "x0: expected 7 values, got 3"),
        (["solve", "--problem", "1", "--target", "0", "0"], "target: expected 6 values, got 2"),
        (["solve", "--problem", "1", "--x0", "nan", "0", "0", "0", "0", "0", "0"], "x0: all values must be finite"),
        (["solve", "--gamma", "-1"], "gamma must be positive"),
        (["solve", "--theta-max", "0"], "theta_max must be positive"),
        (["solve", "--problem", "1", "--x0", "0.8", "2.3", "1.5", "0", "0", "0.5", "0.2"], "kinematic singularity"),
        (["solve", "--robot", "panda", "--method", "eq28", "--target", "0.4", "0", "0.5", "0", "3", "0"],
         "made for robot 'polycrank'"),
        (["solve", "--robot", "panda", "--problem", "1"], "--problem is one of the paper's POLYCRANK problems"),
        (["solve", "--robot", "panda"], "--target is required"),
    ],
)
def test_solve_bad_input(capsys, argv, fragment):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    # one error line, after the line naming the joints left out where some move no task frame (Panda's fingers)
    err = [line for line in err if not line.startswith("extjac solve: left out ")]
    assert len(err) == 1 and fragment in err[0]


def test_solve_augmenter_for_another_robot(capsys, tmp_path):
    from extjac.augmenters import DesignInfo, random_polynomial_augmenter

    path = random_polynomial_augmenter(7, info=DesignInfo("panda", "panda_hand")).save(tmp_path / "p.json")
    assert main(["solve", "--method", str(path)]) == 2
    assert "made for robot 'panda'" in capsys.readouterr().err
    path6 = random_polynomial_augmenter(6).save(tmp_path / "six.json")
    assert main(["solve", "--method", str(path6)]) == 2
    assert "joint count" in capsys.readouterr().err


def test_bad_number_is_an_argparse_error(capsys):
    assert main(["solve", "--gamma", "fast"]) == 2
    assert "argument --gamma: not a number: 'fast'" in capsys.readouterr().err


# ----------------------------------------------------------------------------------- fit


def test_fit_json_and_solve_with_it(capsys, tmp_path):
    out = tmp_path / "h.json"
    argv = ["fit", "--robot", "polycrank", "--degree", "2", "--rule", "graded", "--out", str(out), "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) >= {"coefficients", "error", "relative_error", "rule", "points", "wall_time"}
    assert doc["rule"]["rule"] == "graded" and doc["points"] > 10**6 and out.is_file()
    assert abs(doc["coefficients"]["x5"] / 11.1985 - 1) < 1e-3
    assert main(["solve", "--problem", "1", "--method", str(out), "--json"]) == 0
    solved = json.loads(capsys.readouterr().out)
    assert abs(solved["velocity_norm"] / 0.647332 - 1) < 1e-3


def test_fit_text_lists_eq28_beside(capsys, tmp_path):
    argv = ["fit", "--degree", "1", "--rule", "sobol", "--points", "4096", "--out", str(tmp_path / "h1.json")]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "E(h)" in out and "monomial" in out and "saved" in out


def test_fit_panda_position_box_around_reference(capsys, tmp_path):
    argv = ["fit", "--robot", "panda", "--lock", "panda_finger_joint1", "panda_finger_joint2", "--frame",
            "panda_hand", "--chart", "position", "--rule", "sobol", "--points", "2048", "--half-width", "0.3",
            "--out", str(tmp_path / "p.json"), "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["leaf"]) == 4 and len(doc["coefficients"]["x1"]) == 4


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--degree", "0"], "argument --degree: degree must be at least 1, got 0"),
        (["--region"] + ["1,0"] * 7, "region is inverted in x1"),
        (["--region", "0,1", "0,1"], "expected 7 intervals lo,hi"),
        (["--region"] + ["0.1,1.5", "1.6,3.1", "0,3.1", "0.1,1.5", "1.6,3.141592653589793", "0,1", "0,1"],
         "touches a singularity of omega on"),
        (["--region"] + ["0.1,1.5", "1.6,3.1", "0,3.1", "0.1,1.5", "2,4", "0,1", "0,1"],
         "contains a singular configuration"),
        (["--region"] + ["nan,1"] * 7, "must be finite"),
        (["--leaf", "9"], "--leaf must be in 1..7 (1-based joint coordinates), got 9"),
        (["--leaf", "0"], "--leaf must be in 1..7 (1-based joint coordinates), got 0"),
    ],
)
def test_fit_bad_input(capsys, tmp_path, extra, fragment):
    out = tmp_path / "h.json"
    assert main(["fit", "--rule", "sobol", "--points", "1024", "--out", str(out)] + extra) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_fit_out_into_a_missing_directory(capsys, tmp_path):
    assert main(["fit", "--out", str(tmp_path / "no" / "h.json")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_solve_geometric_json(capsys):
    assert main(["solve", "--problem", "1", "--method", "geometric", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "completed" and abs(out["velocity_norm"] / 0.645883 - 1) < 1e-3
    assert abs(out["delta_omega_norm"] - 0.490342) < 1e-4 and out["paper_velocity_norm"] == 0.645883


def test_solve_geometric_bad_input(capsys):
    argv = ["solve", "--robot", "panda", "--lock", "panda_finger_joint1", "panda_finger_joint2", "--frame",
            "panda_hand", "--chart", "position", "--method", "geometric", "--target", "0.4", "0.1", "0.5"]
    assert main([*argv, "--leaf", "3"]) == 2  # r = 4: four leaf coordinates, or the default ones
    assert "need 4 distinct leaf coordinate(s) (the redundancy), got [2]" in capsys.readouterr().err
    assert main(["solve", "--method", "geometric", "--zero-leaf", "1", "2"]) == 2
    assert "zero_leaf: expected 7 values, got 2" in capsys.readouterr().err
    assert main(["solve", "--method", "geometric", "--leaf", "3"]) == 2
    assert "x3" in capsys.readouterr().err


# ------------------------------------------------------------------------ plot / animate


def test_solve_with_plot_and_animation(capsys, tmp_path):
    png, html = tmp_path / "s.png", tmp_path / "s.html"
    assert main(["solve", "--problem", "1", "--method", "eq28", "--plot", str(png), "--animate", str(html),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plot"] == str(png) and png.stat().st_size > 10_000
    assert out["animation"] == str(html) and "extjac-viewer" in html.read_text()


def test_solve_plot_into_a_missing_directory(capsys, tmp_path):
    assert main(["solve", "--plot", str(tmp_path / "no" / "s.png")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_animate_static_page(capsys, tmp_path):
    html = tmp_path / "a.html"
    assert main(["animate", "--problem", "2", "--methods", "pinv", "geometric", "--layout", "side-by-side",
                 "--out", str(html), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["methods"] == ["pinv", "geometric"] and html.is_file()
    assert out["layout"] == "side-by-side" and out["page_bytes"] == html.stat().st_size
    assert out["page_budget_bytes"] == 1_000_000 and out["within_budget"] is True and out["mesh_triangles"] == 0


def test_animate_says_the_page_size_against_its_budget(capsys, tmp_path):
    html = tmp_path / "a.html"
    assert main(["animate", "--methods", "pinv", "--out", str(html)]) == 0
    line = capsys.readouterr().out.strip()
    size = html.stat().st_size / 1e6
    assert line == f"wrote {html} ({size:.2f} MB of a 1 MB budget, overlay)"


def test_animate_frame_rate_and_length(capsys, tmp_path):
    """--fps and --seconds set the animation's frames (the slider's range on the page)."""
    html = tmp_path / "a.html"
    assert main(["animate", "--methods", "pinv", "--fps", "10", "--seconds", "2", "--out", str(html)]) == 0
    capsys.readouterr()
    assert "max='19'" in html.read_text()
    for flag, value, said in (("--fps", "0", "fps must be at least 1, got 0"),
                              ("--seconds", "1e9", "seconds must be finite and in [0.1, 600], got 1e+09")):
        assert main(["animate", flag, value, "--out", str(tmp_path / "b.html")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and said in err[0] and not (tmp_path / "b.html").exists()


def test_animate_serve_prints_a_loopback_url(capsys):
    assert main(["animate", "--methods", "pinv", "--serve", "--serve-seconds", "0"]) == 0
    assert "meshcat viewer at http://127.0.0.1:" in capsys.readouterr().out


def test_animate_refuses_its_output_before_any_work(capsys, tmp_path):
    assert main(["animate", "--out", str(tmp_path)]) == 2
    assert "is a directory; outputs must be regular files" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_animate_reports_a_run_that_stopped_early(capsys, tmp_path):
    page = tmp_path / "a.html"
    assert main(["animate", "--methods", "pinv", "--max-steps", "2", "--out", str(page), "--json"]) == 3
    captured = capsys.readouterr()
    assert json.loads(captured.out)["status"] == {"pinv": "max_steps"} and page.is_file()
    assert "extjac: pinv: max_steps:" in captured.err


def test_animate_needs_an_output(capsys):
    assert main(["animate"]) == 2
    assert "--out FILE.html" in capsys.readouterr().err


def test_fit_basis_coordinates_are_checked_as_the_1_based_flag(capsys):
    assert main(["fit", "--basis-coordinates", "0", "8", "--out", "/tmp/never.json"]) == 2
    assert "--basis-coordinates must be in 1..7 (1-based joint coordinates), got 0, 8" in capsys.readouterr().err


def test_fit_on_polycrank_defaults_to_region_d_for_any_frame(capsys, tmp_path):
    from extjac import polycrank as pc

    out = tmp_path / "h.json"
    argv = ["fit", "--frame", "link7", "--rule", "sobol", "--points", "1024", "--out", str(out), "--json"]
    assert main(argv) == 0
    region = json.loads(capsys.readouterr().out)["region"]
    assert region["lower"] == pc.REGION_D_LOWER.tolist() and region["upper"] == pc.REGION_D_UPPER.tolist()


@pytest.mark.parametrize("argv, status, fragment", [
    # the two runs a new user was told had "completed" (exit 0), with the chart they had
    (["--robot", "kinova", "--frame", "j2s6s200_end_effector", "--x0", "0", "3", "1", "0", "1", "0",
      "--target", "0.1", "-0.4", "0.5", "0", "0", "0", "--discrete", "--chart", "zxz"], "outside_limits",
     "above the tolerance 0.001"),
    (["--robot", "xarm7", "--chart", "log", "--x0", "0.3", "0.2", "0.1", "1.2", "0.2", "-0.6", "0.3",
      "--target", "0.2", "-0.4", "0.3", "0", "1.5", "0", "--discrete"], "outside_limits",
     "joint 'joint7' leaves its limits at theta = 2"),
    (["--robot", "kinova", "--frame", "j2s6s200_end_effector", "--x0", "0", "3", "1", "0", "1", "0",
      "--target", "0.1", "-0.4", "0.5", "0", "0", "0", "--discrete", "--chart", "zxz", "--limits", "ignore"],
     "not_converged",
     "the task error ends at 2.14, above the tolerance 0.001"),
])
def test_wrong_answers_are_not_completed(capsys, argv, status, fragment):
    assert main(["solve", *argv, "--json"]) == 3
    captured = capsys.readouterr()
    out = json.loads(captured.out)  # the partial results are printed all the same
    assert out["status"] == status and fragment in out["message"] and len(out["x_final"]) in (6, 7)
    assert f"extjac: {status}: " in captured.err


@pytest.mark.parametrize("path_args", [
    ["--path", "figure8", "--radius", "0.04"],
    ["--path", "polygon", "--waypoints", "0.35", "0.5", "1.6", "0.3", "0.55", "1.62"],
])
def test_repeat_other_closed_paths_and_animate(capsys, tmp_path, path_args):
    page = tmp_path / "loops.html"
    argv = ["repeat", "--method", "pinv", "eq28", "--cycles", "2", *path_args, "--animate", str(page), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["path"] == path_args[1] and out["animation"] == str(page) and page.stat().st_size > 100_000
    eq28, pinv = out["methods"]["eq28"], out["methods"]["pinv"]
    assert eq28["drift"][-1] < 1e-8 < pinv["drift"][-1] and len(eq28["x_cycle_ends"]) == 2
    assert eq28["status"] == "completed" and len(eq28["x_final"]) == 7


def test_repeat_a_csv_path(capsys, tmp_path):
    from extjac import polycrank as pc

    start = pc.kinematics(pc.PROBLEM_1.x0)
    phi = np.linspace(0, 2 * np.pi, 13)[:-1]
    rows = np.repeat(start[None], phi.size, axis=0)
    rows[:, 0] += 0.03 * (np.cos(phi) - 1)
    rows[:, 2] += 0.03 * np.sin(phi)
    csv = tmp_path / "loop.csv"
    csv.write_text("\n".join(",".join(f"{v:.12g}" for v in row) for row in rows) + "\n")
    assert main(["repeat", "--method", "eq28", "--cycles", "2", "--path", "csv", "--csv", str(csv), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["methods"]["eq28"]["drift"][-1] < 1e-8
    assert main(["repeat", "--path", "polygon", "--waypoints", "1", "2"]) == 2
    assert "three numbers a corner, got 2" in capsys.readouterr().err


# ------------------------------------------------------------------ negative values, -- and =
def test_negative_values_and_expressions_are_values_not_options():
    args = get_parser().parse_args(["solve", "--x0", "-pi/2", "-3*pi/4", "-1e-3", "-1", "0", "+2", "pi",
                                    "--target", "-1", "0", "0", "0", "0", "0", "--gamma=2"])
    assert args.x0 == [-np.pi / 2, -3 * np.pi / 4, -1e-3, -1.0, 0.0, 2.0, np.pi]
    assert args.target == [-1.0, 0, 0, 0, 0, 0] and args.gamma == 2.0
    fit = get_parser().parse_args(["fit", "--region", "-2,-1", "-pi,pi", "-1e-3,0.5", "--out", "h.json",
                                   "--center", "-0.5", "-pi/4"])
    assert fit.region == [(-2.0, -1.0), (-np.pi, np.pi), (-1e-3, 0.5)] and fit.out == "h.json"
    assert fit.center == [-0.5, -np.pi / 4]


def test_options_and_the_double_dash_still_work():
    assert get_parser().parse_args(["robots", "--", "--json", "-pi"]).names == ["--json", "-pi"]
    args = get_parser().parse_args(["solve", "--damping=-0", "--x0", "-1", "--json"])
    assert args.x0 == [-1.0] and args.json is True and args.damping == 0.0


def test_a_solve_from_a_configuration_with_negative_joints(capsys, panda_robot):
    from extjac import FrameTaskMap

    x0 = [0.0, -np.pi / 8, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4]
    target = [0.4, 0.1, 0.5]
    argv = ["solve", "--robot", "panda", "--lock", "panda_finger_joint1", "panda_finger_joint2", "--frame",
            "panda_hand", "--chart", "position", "--x0", "0", "-pi/8", "0", "-3*pi/4", "0", "pi/2", "pi/4",
            "--target", *map(str, target), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    start = FrameTaskMap(panda_robot, "panda_hand", "position").value(np.array(x0))
    assert out["status"] == "completed"
    assert out["initial_task_error"] == pytest.approx(np.linalg.norm(start - target), rel=1e-9)


def test_the_time_budget_counts_the_set_up(capsys):
    """The budget (and the reported wall time) counts from the start of the command's
    work: loading the Panda and building its geometric design included. The bounds on
    the overshoot catch a budget that ignores the set-up or the final sampling (seconds
    over), not a busy machine: the set-up is timed here first, on the same machine."""
    from extjac import backend
    from extjac.methods import make_inverse
    from extjac.robot import load_robot

    budget = 0.4 if backend.available() else 2.0  # the core solves it in about a second
    begin = time.monotonic()
    panda = load_robot("panda", lock_joints=["panda_finger_joint1", "panda_finger_joint2"])
    make_inverse("geometric", extjac.FrameTaskMap(panda, "panda_hand", "log"))
    set_up = time.monotonic() - begin
    argv = ["solve", "--robot", "panda", "--lock", "panda_finger_joint1", "panda_finger_joint2", "--frame",
            "panda_hand", "--method", "geometric", "--target", "0.3896363962", "0.1534307566", "0.6776526738",
            "-3.006360939", "-0.7150696626", "-0.4524269004", "--time-budget", f"{budget:g}", "--json"]
    begin = time.monotonic()
    assert main(argv) == 3
    elapsed = time.monotonic() - begin
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "timeout" and f"the wall-clock budget of {budget:g} s ran out" in out["message"]
    slack = 1.5 + set_up  # a step and the final sampling, slower where the set-up was slower
    assert budget <= out["wall_time"] < max(budget, set_up) + slack and elapsed < out["wall_time"] + slack


# ------------------------------------------------------------------------------- warnings
def test_only_extjacs_warnings_are_labelled_extjac(capsys):
    import numpy.linalg

    import extjac.solver
    from extjac.cli.main import _show_warning
    from extjac.errors import ExtjacWarning

    _show_warning(RuntimeWarning("invalid value\n   encountered in divide"), RuntimeWarning,
                  numpy.linalg.__file__, 10)
    _show_warning(ExtjacWarning("the motion leaves the region"), ExtjacWarning, extjac.solver.__file__, 10)
    _show_warning(UserWarning("odd"), UserWarning, extjac.solver.__file__, 10)
    assert capsys.readouterr().err.splitlines() == [
        "extjac: warning from numpy (RuntimeWarning): invalid value encountered in divide",
        "extjac: warning: the motion leaves the region",
        "extjac: warning from extjac.solver.__init__ (UserWarning): odd",
    ]


# ------------------------------------------------------------------- signals, interruptions
def _start(argv, folder):
    return subprocess.Popen([sys.executable, "-m", "extjac", *argv], cwd=folder, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=terminal_signals)


def _wait_for(path, proc, timeout=300.0):
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the command never wrote " + str(path)
        time.sleep(0.005)


@pytest.mark.parametrize("sig, code, says", [
    (signal.SIGINT, 130, "extjac: interrupted during extjac solve"),
    (signal.SIGTERM, 143, "extjac: terminated by SIGTERM: interrupted during extjac solve"),
    (signal.SIGHUP, 129, "extjac: terminated by SIGHUP: interrupted during extjac solve"),
])
def test_an_interrupted_solve_names_what_was_written(tmp_path, sig, code, says):
    """The signal arrives while the animation is written (the plot is done): the
    message names both, the page is not left half-written, no temporary file stays.
    The Panda's page (its meshes decimated for display) takes seconds to make, so the
    signal sent once the plot is there arrives during it, on a loaded machine too."""
    panda = ["--robot", "panda", "--lock", "panda_finger_joint1", "panda_finger_joint2", "--frame", "panda_hand",
             "--target", "0.3896363962", "0.1534307566", "0.6776526738", "-3.006360939", "-0.7150696626",
             "-0.4524269004"]
    proc = _start(["solve", *panda, "--method", "pinv", "--plot", "p.png", "--animate", "a.html"], tmp_path)
    _wait_for(tmp_path / "p.png", proc)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert err.splitlines() == [f"{says}; written: p.png; not written (earlier versions untouched): a.html"]
    assert out == "" and sorted(p.name for p in tmp_path.iterdir()) == ["p.png"]


def test_main_restores_the_signal_handlers(capsys):
    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP)}
    assert main(["info"]) == 0
    assert {s: signal.getsignal(s) for s in before} == before


def test_a_closed_stdout_is_no_traceback(tmp_path):
    """``extjac info | head -1``: the reader goes away; no traceback, SIGPIPE's exit code."""
    read, write = os.pipe()
    os.close(read)
    try:
        out = subprocess.run([sys.executable, "-m", "extjac", "info"], stdout=write, stderr=subprocess.PIPE,
                             text=True, cwd=tmp_path)
    finally:
        os.close(write)
    assert out.stderr == "" and out.returncode == 141


def test_animate_moves_a_robot_with_unbounded_joints():
    """Kinova's continuous joints have no middle: animate's default target still moves
    the tool (it used to stay put, its step NaN), and no warning is raised."""
    import warnings

    from extjac.cli.animate import default_target

    robot = extjac.load_robot("kinova")
    task = extjac.FrameTaskMap(robot, robot.default_frame, "log")
    box = task.joint_limits
    assert not np.all(np.isfinite(box.lower))  # the case at hand
    x0 = robot.x_reference
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        target = default_target(task, x0)
    assert np.all(np.isfinite(target)) and np.linalg.norm(target - task.value(x0)) > 0.05
