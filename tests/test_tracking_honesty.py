"""Honest tracking in ``extjac repeat``: the approach to a loop off the tool's pose, the
tracking error at every sample, and clamping that changed the motion.

The expected numbers come from the CSV rows, the Panda's forward kinematics through
Pinocchio and the model's joint placements and limits, never from the code under test.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import extjac
from extjac.bench.run import fitted_panda_map
from extjac.cli.main import main
from extjac.cyclic import RepeatOptions, circle, repeat
from extjac.errors import InvalidValueError
from extjac.inverses import ExtendedJacobian, PseudoInverse
from extjac.paths import ApproachPath, SampledPath
from helpers import PANDA_FINGERS

PANDA = ["--robot", "panda", "--lock", *PANDA_FINGERS, "--frame", "panda_hand"]
#: The loop: a 5 cm circle of 40 points, its first point 3 cm from the hand in x.
OFFSET, RADIUS, POINTS = 0.03, 0.05, 40


@pytest.fixture(scope="module")
def design(panda_robot):
    return fitted_panda_map(panda_robot, points=1 << 12)[0]


@pytest.fixture(scope="module")
def design_file(design, tmp_path_factory):
    return str(design.save(tmp_path_factory.mktemp("tracking") / "fit.json"))


@pytest.fixture(scope="module")
def task(panda_robot):
    return extjac.FrameTaskMap(panda_robot, "panda_hand", "log")


def _hand(robot, x):
    """The hand's placement at x by Pinocchio itself (the Panda's joint map is the identity)."""
    assert robot.joint_map.is_identity
    model = robot.model
    data, fid = model.createData(), model.getFrameId("panda_hand")
    pin.forwardKinematics(model, data, np.asarray(x, dtype=float))
    return pin.updateFramePlacement(model, data, fid)


def _loop_rows(robot, offset=OFFSET):
    """CSV rows: a horizontal circle through p0 + (offset, 0, 0), the hand's orientation at the start."""
    start = _hand(robot, robot.x_reference)
    phi = np.linspace(0.0, 2 * np.pi, POINTS, endpoint=False)
    rows = np.tile(np.concatenate([start.translation, pin.log3(start.rotation)]), (POINTS, 1))
    rows[:, 0] += offset + RADIUS * (np.cos(phi) - 1)
    rows[:, 1] += RADIUS * np.sin(phi)
    return rows


def _csv(tmp_path, rows, name="loop.csv"):
    path = tmp_path / name
    path.write_text("\n".join(",".join(f"{v:.17g}" for v in row) for row in rows) + "\n")
    return str(path)


def _repeat(capsys, *argv):
    code = main(["repeat", *PANDA, "--cycles", "2", *argv])
    out = capsys.readouterr()
    return code, out


def test_a_loop_off_the_tool_pose_gets_an_approach_and_the_design_comes_back(capsys, tmp_path, panda_robot,
                                                                              design_file):
    rows = _loop_rows(panda_robot)
    distance = float(np.linalg.norm(rows[0, :3] - _hand(panda_robot, panda_robot.x_reference).translation))
    code, out = _repeat(capsys, "--path", "csv", "--csv", _csv(tmp_path, rows), "--method", "pinv", design_file,
                        "--json")
    assert code == 0, out.err
    doc = json.loads(out.out)
    assert doc["approach"]["length"] == pytest.approx(distance, abs=1e-12) and distance == pytest.approx(OFFSET)
    # the documented rule: the minimum-jerk peak 15/8 L / T at 0.05 m per unit theta, at least 1
    assert doc["approach"]["duration"] == pytest.approx(max(1.0, 1.875 * distance / 0.05), rel=1e-12)
    for run in doc["methods"].values():
        start, ends = np.array(run["x_loop_start"]), np.array(run["x_cycle_ends"])
        assert run["status"] == "completed" and run["approach"]["status"] == "completed"
        assert np.linalg.norm(start - np.array(doc["x0"])) > 1e-2  # the approach moved the joints
        # the loops start at the loop's first point, and every loop ends there too
        for x in (start, *ends):
            assert np.linalg.norm(_hand(panda_robot, x).translation - rows[0, :3]) < 1e-8
        assert run["tracking"]["within"] and run["approach"]["tracking"]["within"]
        assert max(run["tracking"]["max_position_error"], run["tracking"]["max_orientation_error"]) <= 1e-3
    fitted = doc["methods"][design_file]
    drift = np.linalg.norm(np.array(fitted["x_cycle_ends"]) - np.array(fitted["x_loop_start"]), axis=1)
    assert drift.shape == (2,) and np.max(drift) <= 1e-9 and np.allclose(fitted["drift"], drift, atol=1e-15)
    assert doc["methods"]["pinv"]["drift"][-1] > 1e-3  # the pseudo-inverse drifts on the same loop
    code, out = _repeat(capsys, "--path", "csv", "--csv", _csv(tmp_path, rows), "--method", "pinv")
    assert code == 0 and f"added an approach of {distance:.3g} m" in out.out and "completed" in out.out


def test_the_error_is_within_the_tolerance_at_every_sample(panda_robot, task, design, tmp_path):
    """The hand's position by Pinocchio at every sample against the spline, and at the
    samples on a knot against the CSV row itself."""
    rows = _loop_rows(panda_robot)
    path = SampledPath(rows, 10.0)
    res = repeat(task, ExtendedJacobian(design), panda_robot.x_reference, path, 2)
    assert res.status == "completed" and res.approach is not None
    for traj, desired in ((res.trajectory, path), (res.approach.trajectory, res.approach.plan.path)):
        hand = np.array([_hand(panda_robot, x).translation for x in traj.x])
        assert np.max(np.linalg.norm(hand - desired.sample(traj.theta)[0][:, :3], axis=1)) <= 1e-3
    theta = res.trajectory.theta
    on_knot = np.flatnonzero(np.isclose(np.mod(theta * POINTS / 10.0, 1.0), 0.0, atol=1e-9))
    assert on_knot.size >= 40
    for i in on_knot:
        k = round(theta[i] * POINTS / 10.0) % POINTS
        assert np.linalg.norm(_hand(panda_robot, res.trajectory.x[i]).translation - rows[k, :3]) <= 1e-3


def test_no_approach_is_one_line_exit_2_and_nothing_written(capsys, tmp_path, panda_robot):
    plot = tmp_path / "drift.png"
    code, out = _repeat(capsys, "--path", "csv", "--csv", _csv(tmp_path, _loop_rows(panda_robot)), "--no-approach",
                        "--plot", str(plot))
    lines = out.err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and out.out == "" and not plot.exists()
    assert "0.03 m" in lines[0] and "--no-approach" in lines[0] and "tolerance 0.001" in lines[0]
    code, out = _repeat(capsys, "--path", "csv", "--csv", _csv(tmp_path, _loop_rows(panda_robot)), "--rate", "1000")
    assert code == 2 and len(out.err.strip().splitlines()) == 1 and "--rate" in out.err


def test_a_loop_at_the_tool_pose_within_the_tolerance_gets_no_approach(capsys, tmp_path, panda_robot):
    code, out = _repeat(capsys, "--path", "csv", "--csv", _csv(tmp_path, _loop_rows(panda_robot, 4e-4)), "--json")
    assert code == 0, out.err
    doc = json.loads(out.out)
    run = doc["methods"]["pinv"]
    assert doc["approach"] is None and run["approach"] is None and run["x_loop_start"] == doc["x0"]
    # the start error (0.4 mm, from the CSV) decays from there: the largest error is the first one
    assert run["tracking"]["max_position_error"] == pytest.approx(4e-4, rel=1e-6)
    assert run["tracking"]["position_sample"] == 0 and run["status"] == "completed"


def _reach(robot):
    """An upper bound on the hand's distance from joint 2's origin, which joint 1 does not
    move: the sum of the lengths of the placements from joint 3 to the hand."""
    model = robot.model
    hand = model.frames[model.getFrameId("panda_hand")]
    links = [model.jointPlacements[j].translation for j in range(3, hand.parentJoint + 1)]
    return sum(np.linalg.norm(t) for t in links) + np.linalg.norm(hand.placement.translation)


def test_a_point_beyond_the_reach_is_not_tracking(capsys, tmp_path, panda_robot):
    rows = _loop_rows(panda_robot, 0.0)
    far = np.array([1.2, 0.0, 0.6])
    rows[10, :3] = far
    shoulder = panda_robot.model.jointPlacements[1].translation  # joint 2 turns about this point
    shortfall = np.linalg.norm(far - shoulder) - _reach(panda_robot)
    assert shortfall > 0.2
    code, out = _repeat(capsys, "--path", "csv", "--csv", _csv(tmp_path, rows), "--damping", "0.01",
                        "--limits", "ignore", "--json")
    assert code == 3 and "not_tracking (pinv)" in out.err
    run = json.loads(out.out)["methods"]["pinv"]
    tracking = run["tracking"]
    assert run["status"] == "not_tracking" and not tracking["within"]
    assert tracking["max_position_error"] >= shortfall and tracking["first_theta"] <= 10 * 10 / POINTS
    assert tracking["samples_above"] >= 2  # the far point is visited in both loops


def _near_limit(robot, gap=0.01):
    x0 = robot.x_reference.copy()
    x0[0] = robot.model.upperPositionLimit[0] - gap
    return x0


def test_clamping_that_holds_a_joint_is_clamped(capsys, panda_robot, task):
    x0 = _near_limit(panda_robot)
    code, out = _repeat(capsys, "--x0", *map(repr, x0.tolist()), "--radius", "0.05", "--normal", "0", "0", "1",
                        "--limits", "clamp", "--json")
    assert code == 3 and "clamped (pinv)" in out.err and "panda_joint1" in out.err
    run = json.loads(out.out)["methods"]["pinv"]
    clamp = run["clamp"]
    assert run["status"] == "clamped" and clamp["joint"] == "panda_joint1" and clamp["coordinate"] == 0
    assert clamp["bound"] == pytest.approx(panda_robot.model.upperPositionLimit[0], abs=1e-12)
    # until the joint reaches its limit the clamped motion is the free one: where the free
    # motion first passes the limit, between two samples, is where clamping starts
    free = repeat(task, PseudoInverse(), x0, circle(task, x0, 0.05), 2, RepeatOptions(limits="ignore"))
    over = np.flatnonzero(free.trajectory.x[:, 0] > panda_robot.model.upperPositionLimit[0])
    assert over.size and over[0] > 0
    assert free.trajectory.theta[over[0] - 1] <= clamp["theta"] <= free.trajectory.theta[over[0]]


def test_clamping_that_never_engages_leaves_completed(capsys, panda_robot, task):
    x0 = panda_robot.x_reference
    code, out = _repeat(capsys, "--radius", "0.05", "--normal", "0", "0", "1", "--limits", "clamp", "--json")
    assert code == 0, out.err
    run = json.loads(out.out)["methods"]["pinv"]
    assert run["status"] == "completed" and run["clamp"] is None
    free = repeat(task, PseudoInverse(), x0, circle(task, x0, 0.05), 2, RepeatOptions(limits="ignore"))
    model = panda_robot.model
    margin = np.minimum(free.trajectory.x - model.lowerPositionLimit, model.upperPositionLimit - free.trajectory.x)
    assert np.min(margin) > 1e-2  # the free loop stays well inside every limit
    assert np.allclose(run["drift"], free.drift, rtol=1e-6)


def test_the_library_refuses_a_loop_off_the_pose_without_the_approach(panda_robot, task):
    path = SampledPath(_loop_rows(panda_robot), 10.0)
    with pytest.raises(InvalidValueError, match=r"the loop starts 0.03 m .* approach=False runs no approach"):
        repeat(task, PseudoInverse(), panda_robot.x_reference, path, 1, RepeatOptions(approach=False))
    with pytest.raises(InvalidValueError, match="approach must be True or False"):
        RepeatOptions(approach="no")


def test_the_approach_path_is_a_straight_line_at_rest_at_both_ends():
    start, end, T = np.array([0.1, 0.2, 0.3, 0.0]), np.array([0.13, 0.16, 0.3, 0.2]), 2.0
    path = ApproachPath(start, end, T)
    theta = np.linspace(0.0, T, 2001)
    y, dy = path.sample(theta)
    assert np.allclose(y[0], start, atol=1e-15) and np.allclose(y[-1], end, atol=1e-15)
    assert np.allclose(y[1000], 0.5 * (start + end), atol=1e-15)
    assert np.allclose(dy[0], 0.0, atol=1e-15) and np.allclose(dy[-1], 0.0, atol=1e-15)
    # on the line: y - start is parallel to end - start everywhere
    step = end - start
    residual = (y - start) - np.outer((y - start) @ step / (step @ step), step)
    assert np.max(np.abs(residual)) < 1e-15
    # the peak rate of 10τ³ − 15τ⁴ + 6τ⁵ is 15/8 at τ = 1/2
    assert np.max(np.linalg.norm(dy, axis=1)) == pytest.approx(1.875 * np.linalg.norm(step) / T, rel=1e-12)
    h = 1e-6
    central = (path.sample(theta[1:-1] + h)[0] - path.sample(theta[1:-1] - h)[0]) / (2 * h)
    assert np.allclose(central, dy[1:-1], atol=1e-8)
    assert np.allclose(path(T + 1.0)[0], end) and np.allclose(path(T + 1.0)[1], 0.0)


def test_the_error_is_split_into_each_frames_position_and_angles(panda_robot):
    """Rows as the tasks name them: (x, y, z, yaw) is 3 positions and 1 angle; two frames
    are a block each; the largest over the frames is reported."""
    from extjac.solver.tracking_checks import error_blocks, frame_errors

    partial = extjac.FrameTaskMap(panda_robot, "panda_hand", "zyx", axes=("x", "y", "z", "yaw"))
    assert error_blocks(partial) == ([slice(0, 3)], [slice(3, 4)])
    position, orientation = frame_errors(partial, np.array([[3e-3, 0.0, 4e-3, -0.01]]))
    assert np.allclose(position, [5e-3], atol=1e-15) and np.allclose(orientation, [0.01], atol=1e-15)
    two = extjac.MultiFrameTaskMap(panda_robot, ["panda_hand", "panda_link5"], "position")
    assert error_blocks(two) == ([slice(0, 3), slice(3, 6)], [])
    e = np.zeros((2, 6))
    e[0, 3:6] = [3e-3, 4e-3, 0.0]  # the second frame 5 mm off at the first sample
    e[1, 0:3] = [0.0, 0.0, -2e-3]  # the first frame 2 mm off at the second
    position, orientation = frame_errors(two, e)
    assert np.allclose(position, [5e-3, 2e-3], atol=1e-15) and not np.any(orientation)
