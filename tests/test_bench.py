"""The benchmark harness: problem sets, the Pinocchio check, every peer on a few
problems (answers re-checked here with yourdfpy's forward kinematics), the CLI.
No timing is asserted."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import extjac
from extjac.bench.peers import EXTJAC_NAMES, PEER_NAMES, PeerUnavailable, Solver, make_solver
from extjac.bench.problems import make_problems, verify
from extjac.bench.run import PANDA_LOCKED, fitted_panda_map, targets
from extjac.bench.scenarios import run_scenario
from extjac.errors import InvalidValueError

TOL = 1e-6


@pytest.fixture(scope="module")
def panda():
    return extjac.load_robot("panda", lock_joints=list(PANDA_LOCKED))


@pytest.fixture(scope="module")
def fitted(panda):
    aug, region, _ = fitted_panda_map(panda, points=1 << 12)
    return aug, region


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("bench")


def _yourdfpy_placement(robot, q):
    """The hand's placement by yourdfpy: an FK independent of Pinocchio."""
    urdf = yourdfpy.URDF.load(robot.source, load_meshes=False, build_collision_scene_graph=False,
                              build_scene_graph=True)
    names = [j for j in urdf.actuated_joint_names if j not in PANDA_LOCKED]
    cfg = dict(zip(names, q, strict=True))
    cfg.update({j: 0.0 for j in PANDA_LOCKED})
    urdf.update_cfg(cfg)
    return urdf.get_transform("panda_hand", urdf.base_link)


def test_problem_sets_are_seeded_reachable_and_within_limits(panda, fitted):
    _, region = fitted
    a = make_problems(panda, "panda_hand", "local", 30, seed=3, working_box=(region.lower, region.upper))
    b = make_problems(panda, "panda_hand", "local", 30, seed=3, working_box=(region.lower, region.upper))
    assert np.array_equal(a.targets, b.targets) and np.array_equal(a.seeds, b.seeds)
    lo, hi = panda.model.lowerPositionLimit, panda.model.upperPositionLimit
    assert np.all(a.seeds >= lo) and np.all(a.seeds <= hi)
    assert np.max(np.abs(a.seeds - a.reaching)) <= 0.3
    assert np.all(a.reaching >= region.lower) and np.all(a.reaching <= region.upper)
    fid = panda.frame_id("panda_hand")
    for q, T in zip(a.reaching, a.targets, strict=True):
        assert verify(panda, fid, q, T, 1e-12).success  # each target is reached by its configuration
    g = make_problems(panda, "panda_hand", "global", 10)
    assert np.allclose(g.seeds, (lo + hi) / 2) and np.all(g.reaching >= lo) and np.all(g.reaching <= hi)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"scenario": "regional"}, "unknown scenario 'regional'"),
        ({"count": 0}, "count must be at least 1"),
        ({"working_box": (np.zeros(7), np.full(7, 0.1))}, "nothing 0.3 rad inside the limits"),
    ],
)
def test_bad_problem_requests(panda, kwargs, fragment):
    args = {"scenario": "local", "count": 5, **kwargs}
    with pytest.raises(InvalidValueError, match=fragment):
        make_problems(panda, "panda_hand", **args)


def test_verify_counts_wrong_answers_as_failures(panda):
    fid = panda.frame_id("panda_hand")
    problems = make_problems(panda, "panda_hand", "local", 1)
    q, T = problems.reaching[0], problems.targets[0]
    assert verify(panda, fid, q, T, TOL).success
    wrong = verify(panda, fid, q + 1e-4, T, TOL)
    assert not wrong.success and wrong.reason == "error above tolerance" and wrong.position_error > TOL
    assert verify(panda, fid, None, T, TOL).reason == "no solution reported"
    assert "malformed" in verify(panda, fid, np.zeros(3), T, TOL).reason
    outside = q.copy()
    outside[0] = 3.5  # beyond joint 1's limit; its own placement as the target
    data = panda.model.createData()
    pin.framesForwardKinematics(panda.model, data, outside)
    verdict = verify(panda, fid, outside, data.oMf[fid].homogeneous, TOL)
    assert not verdict.success and verdict.reason == "outside the joint limits"


class _Liar(Solver):
    """Says it succeeded and returns the seed."""

    name, library = "liar", "test"

    def __init__(self, robot):
        self.robot, self.data = robot, robot.model.createData()

    def solve(self, prepared, seed):
        return seed

    def fk(self, q):
        pin.framesForwardKinematics(self.robot.model, self.data, q)
        return self.data.oMf[self.robot.frame_id("panda_hand")].homogeneous


class _Crasher(_Liar):
    name = "crasher"

    def solve(self, prepared, seed):
        raise RuntimeError("solver blew up")


class _OtherFrame(_Liar):
    name = "other-frame"

    def fk(self, q):
        pin.framesForwardKinematics(self.robot.model, self.data, q)
        return self.data.oMf[self.robot.frame_id("panda_hand_tcp")].homogeneous


def test_a_solver_that_lies_or_raises_fails_and_one_with_another_fk_is_refused(panda):
    problems = make_problems(panda, "panda_hand", "local", 4)
    liar, crasher = run_scenario(problems, [_Liar(panda), _Crasher(panda)])
    assert liar.success_rate == 0.0 and set(liar.reasons) == {"error above tolerance"}
    assert crasher.success_rate == 0.0 and set(crasher.reasons) == {"raised RuntimeError"}
    with pytest.raises(PeerUnavailable, match="differs from Pinocchio's"):
        run_scenario(problems, [_OtherFrame(panda)])


@pytest.mark.parametrize("name", EXTJAC_NAMES + PEER_NAMES)
def test_every_solver_on_a_few_problems_checked_independently(panda, fitted, workdir, name):
    """Each solver's verdicts agree with yourdfpy's FK of its answers, and on the local
    problems (the easy ones) every solver succeeds."""
    aug, region = fitted
    solver = make_solver(name, panda, "panda_hand", TOL, workdir, aug)
    for scenario, count in (("local", 3), ("global", 2)):
        problems = make_problems(panda, "panda_hand", scenario, count, seed=11,
                                 working_box=(region.lower, region.upper))
        (run,) = run_scenario(problems, [solver])
        assert run.fk_difference <= 1e-9
        lo, hi = panda.model.lowerPositionLimit, panda.model.upperPositionLimit
        for q, T, ok in zip(run.answers, problems.targets, run.success, strict=True):
            if np.all(np.isnan(q)):
                assert not ok
                continue
            H = _yourdfpy_placement(panda, q)
            pos = np.linalg.norm(H[:3, 3] - T[:3, 3])
            ang = np.linalg.norm(pin.log3(T[:3, :3].T @ H[:3, :3]))
            inside = np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)
            assert ok == bool(pos <= TOL + 1e-9 and ang <= TOL + 1e-9 and inside)
        if scenario == "local" and name != "ikpy":
            assert run.success_rate == 1.0, run.reasons


def test_unknown_solver_is_named(panda, workdir):
    with pytest.raises(InvalidValueError, match="unknown solver 'tracik'; solvers: extjac-pinv"):
        make_solver("tracik", panda, "panda_hand", TOL, workdir)


def test_targets_are_judged_from_the_measured_ratios():
    runs = [{"solver": "extjac-pinv", "median_us": 40.0, "success_rate": 1.0},
            {"solver": "trac-ik", "median_us": 100.0, "success_rate": 1.0},
            {"solver": "rtb-ik_LM", "median_us": 70.0, "success_rate": 1.0},
            {"solver": "ikpy", "median_us": 10.0, "success_rate": 0.5},  # not every answer right: not a peer to beat
            {"solver": "pink", "median_us": 300.0, "success_rate": 1.0}]
    steps = {"pinv_ratio": 0.25, "extended_polynomial_ratio": 0.35, "geometric_auto_ratio": 60.0}
    tracking = {"panda_pinv": {"speedup": 12.0, "cycles": 10}, "polycrank_pinv": {"speedup": 8.0, "cycles": 10}}
    out = {t["target"]: t for t in targets({"scenarios": {"local": {"runs": runs}},
                                            "steps": {"panda": steps}, "tracking": tracking})}
    fastest = out["local: extjac-pinv median / fastest peer (rtb-ik_LM) median"]
    assert not fastest["met"] and fastest["measured"] == pytest.approx(40 / 70)  # 0.57 > 0.5
    assert out["panda: pinv step / minimal Pinocchio step"]["met"]  # 0.25 <= 0.3
    assert not out["panda: extended_polynomial step / minimal Pinocchio step"]["met"]
    assert not out["panda: geometric (default Dh) step / minimal Pinocchio step"]["met"]  # 60 > 50 on the Panda
    assert out["tracking panda_pinv: Python time / core time (repeat, 10 loops)"]["met"]
    assert not out["tracking polycrank_pinv: Python time / core time (repeat, 10 loops)"]["met"]


def test_cli_writes_json_and_a_table(tmp_path):
    out = tmp_path / "b.json"
    done = subprocess.run(
        [sys.executable, "-m", "extjac", "bench", "--problems", "2", "--scenarios", "local",
         "--solvers", "extjac-pinv", "trac-ik", "--skip-steps", "--skip-design", "--skip-reproduce",
         "--skip-tracking",
         "--json", str(out)],
        capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert "local scenario" in done.stdout and "trac-ik" in done.stdout and "targets" in done.stdout
    doc = json.loads(out.read_text())
    runs = {r["solver"]: r for r in doc["scenarios"]["local"]["runs"]}
    assert set(runs) == {"extjac-pinv", "trac-ik"} and runs["extjac-pinv"]["problems"] == 2


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--solvers", "tracik"], "unknown solver 'tracik'"),
        (["--problems", "0"], "argument --problems: problems must be at least 1, got 0"),
        (["--json", "/nonexistent/dir/b.json"], "directory /nonexistent/dir does not exist"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(args, fragment):
    done = subprocess.run([sys.executable, "-m", "extjac", "bench", *args, "--skip-steps", "--skip-design",
                           "--skip-reproduce"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and "Traceback" not in done.stderr


def test_step_costs_report_every_step_and_the_baseline_is_a_newton_step(panda):
    """Structure only (no timing is asserted); the baseline must be a real IK step:
    applied once from near the goal it shrinks the placement error quadratically."""
    import pinocchio as pin

    from extjac import polycrank as pc
    from extjac.bench import costs

    robot = extjac.load_robot("polycrank")
    p1 = pc.PROBLEM_1
    out = costs.step_costs(extjac.FrameTaskMap(robot, "tool", "zxz"), np.array(p1.x0), np.array(p1.target),
                           pc.eq28_augmenter(), {"fd": pc.geometric_augmenter(dh="fd")}, repeats=2, inner=2)
    for name in ("pinv", "extended_polynomial", "geometric_fd"):
        assert out[f"{name}_us"] > 0 and out[f"{name}_ratio"] > 0
    assert set(out["geometric_over_pinv"]) == {"fd"}

    task = extjac.FrameTaskMap(panda, "panda_hand", "log")
    goal = panda.x_reference + 0.2
    target = costs._se3_of_target(task, task.value(goal))
    fid = task.frame_id
    data = panda.model.createData()

    def error(q):
        pin.framesForwardKinematics(panda.model, data, q)
        M = data.oMf[fid]
        return np.linalg.norm(M.translation - target.translation) + np.linalg.norm(
            pin.log3(target.rotation.T @ M.rotation))

    q = goal + 1e-2
    step = costs._minimal_pinocchio_step(panda, fid, q, target)
    assert error(q + step()) < 0.05 * error(q)


def test_a_missing_peer_is_skipped_with_a_note(tmp_path):
    """Without the bench extra (here: pytracik made unimportable) the run goes on."""
    out = tmp_path / "b.json"
    code = (
        "import sys; sys.modules['pytracik'] = None\n"
        "from extjac.cli import main\n"
        f"raise SystemExit(main(['bench', '--problems', '1', '--scenarios', 'local', '--solvers', 'extjac-pinv',"
        f" 'trac-ik', '--skip-steps', '--skip-design', '--skip-reproduce', '--skip-tracking',"
        f" '--json', {str(out)!r}]))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    doc = json.loads(out.read_text())
    assert "trac-ik needs pytracik" in doc["skipped"]["trac-ik"]
    assert [r["solver"] for r in doc["scenarios"]["local"]["runs"]] == ["extjac-pinv"]
    assert "skipped: trac-ik" in done.stdout


def test_the_import_time_is_measured_in_new_interpreters():
    from extjac.bench.run import _machine, format_report, time_import

    imp = time_import(runs=1)
    assert 0 < imp["interpreter"] < imp["extjac"] and imp["dependencies"] > imp["interpreter"]
    report = format_report({"machine": _machine(), "backend": "core", "scenarios": {}, "import": imp})
    assert f"import extjac: {imp['extjac']:.2f} s" in report


def test_controller_scenario_times_every_solver_on_the_same_loop(panda):
    """The controller scenario runs extjac's three designs (the fitted one as ``extjac fit``
    makes it by default), the minimal Python step and pink on one loop; the repeatable ones
    come back, the pseudo-inverse and the one-step Python loop drift."""
    from extjac.bench.controller import controller_costs, controller_report

    data = controller_costs(panda)
    assert data["fitted"]["degree"] == 2 and data["fitted"]["half_width"] > 0
    runs = data["runs"]
    assert {"pinv", "posture", "fitted", "python_step"} <= set(runs)
    assert max(runs["fitted"]["drift"]) <= 1e-9 and max(runs["posture"]["drift"]) <= 1e-9
    assert runs["pinv"]["drift"][0] > 1e-3 and runs["python_step"]["drift"][0] > 1e-3
    assert all(r["median_step_us"] > 0 and r["p999_step_us"] >= r["median_step_us"] for r in runs.values())
    assert data["ratios"]["fitted_over_python_step"] == pytest.approx(
        runs["fitted"]["median_step_us"] / runs["python_step"]["median_step_us"])
    if "pink_posture" in runs:  # pink's one QP a tick leaves a constant lag: its drift is small, not zero
        assert 1e-9 < runs["pink_posture"]["drift"][-1] < 1e-4
    assert any("controller" in line for line in controller_report(data))
