"""meshcat animations: the static page, the live server, and a real headless browser."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import signal
import subprocess

import numpy as np
import psutil
import pytest
from PIL import Image

import extjac
from extjac import polycrank as pc
from extjac.inverses import PseudoInverse
from extjac.solver import solve
from extjac.viz.meshcat import build_animation, write_animation_html
from extjac.viz.server import MeshcatServer


def chromium():
    """The headless browser, or skip (fail when EXTJAC_REQUIRE_BROWSER=1, as in CI)."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("EXTJAC_REQUIRE_BROWSER") == "1":
            pytest.fail("EXTJAC_REQUIRE_BROWSER=1 but no chromium executable was found")
        pytest.skip("no chromium on this machine (install Debian's chromium package to run browser tests)")
    return exe


def screenshot(exe, page, png, tmp_path, budget_ms=3000):
    profile = tmp_path / f"profile-{png.stem}"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
           "--use-angle=swiftshader", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", "--no-first-run", f"--user-data-dir={profile}", f"--virtual-time-budget={budget_ms}",
           "--window-size=800,600", f"--screenshot={png}", page.as_uri()]
    subprocess.run(cmd, capture_output=True, timeout=120, check=False)
    assert png.is_file(), f"chromium wrote no screenshot of {page}"
    return np.asarray(Image.open(png).convert("RGB")).astype(int)


def changed(a, b):
    return int(np.count_nonzero(np.abs(a - b).sum(axis=2) > 30))


@pytest.fixture(scope="module")
def problem1(problem1_trajectories):
    return problem1_trajectories


@pytest.fixture(scope="module")
def pages(polycrank_robot, problem1, tmp_path_factory):
    folder = tmp_path_factory.mktemp("pages")
    robot_page = write_animation_html(polycrank_robot, problem1, folder / "anim.html")
    # the same robot standing at another configuration (a one-sample "trajectory")
    other = {"pinv": _still(problem1["pinv"], np.array(pc.PROBLEM_2.x0))}
    other_page = write_animation_html(polycrank_robot, other, folder / "other.html")
    return robot_page, other_page, _empty_page(folder / "empty.html")


def _still(traj, x):
    import dataclasses

    return dataclasses.replace(traj, theta=np.array([0.0, 1.0]), x=np.stack([x, x]))


def _empty_page(path):
    import meshcat

    with MeshcatServer() as server:
        with contextlib.redirect_stdout(io.StringIO()):
            vis = meshcat.Visualizer(zmq_url=server.zmq_url)
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        path.write_text(vis.static_html())
        vis.window.zmq_socket.close(linger=0)
    return path


def test_static_page_is_self_contained(pages):
    html = pages[0].read_text()
    assert html.lstrip().startswith("<!DOCTYPE html>")
    assert "MeshCat.Viewer" in html and "handle_command" in html
    assert "http://" not in html.split("<script>", 2)[-1][:2000]  # no fetched assets in the scene part
    assert len(html) > 500_000  # viewer code and scene inline


def test_browser_shows_the_robot_and_its_motion(pages, tmp_path):
    exe = chromium()
    robot_page, other_page, empty_page = pages
    empty = screenshot(exe, empty_page, tmp_path / "empty.png", tmp_path)
    early = screenshot(exe, robot_page, tmp_path / "early.png", tmp_path, budget_ms=300)
    late = screenshot(exe, robot_page, tmp_path / "late.png", tmp_path, budget_ms=4000)
    other = screenshot(exe, other_page, tmp_path / "other.png", tmp_path)
    pixels = empty.shape[0] * empty.shape[1]
    assert changed(late, empty) > 0.015 * pixels  # the robot is drawn
    assert changed(other, empty) > 0.015 * pixels
    assert changed(late, early) > 200  # the animation plays
    assert changed(other, late) > 200  # another configuration looks different


def test_animation_of_a_mesh_robot(panda_robot, pages, tmp_path):
    task = extjac.FrameTaskMap(panda_robot, "panda_hand", "position")
    x0 = panda_robot.x_reference
    traj = solve(task, PseudoInverse(), x0, task.value(x0) + np.array([0.05, 0.05, -0.05]), theta_max=4.0, n_samples=41)
    page = write_animation_html(panda_robot, {"pinv": traj, "copy": traj}, tmp_path / "panda.html",
                                frame="panda_hand", layout="side-by-side", seconds=1.0)
    # the meshes travel inside the page: much bigger than POLYCRANK's primitives
    assert page.stat().st_size > 2 * pages[0].stat().st_size


def test_live_server_binds_to_loopback(polycrank_robot, problem1):
    scene = build_animation(polycrank_robot, problem1, seconds=1.0)
    try:
        assert scene.url.startswith("http://127.0.0.1:")
        assert scene.vis.window.zmq_url.startswith("tcp://127.0.0.1:")
        assert scene.frames == 30 and scene.labels == ["pinv", "eq28"]
        # the scene's own server, nothing listening beyond loopback (the socket table)
        server = psutil.Process(scene.server.pid)
        assert scene.vis.window.server_proc is None
        sockets = [c.laddr for c in server.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN]
        assert len(sockets) == 2 and {a.ip for a in sockets} == {"127.0.0.1"}, sockets
    finally:
        scene.close()
    assert not scene.server.running and not server.is_running()
    scene.close()  # again: nothing to do


def test_a_dead_server_is_a_viewer_error(polycrank_robot, problem1, tmp_path):
    """A server killed behind extjac's back: a ViewerError naming it, no page, no process."""
    import zmq

    from extjac.viz import meshcat as viewer

    scene = build_animation(polycrank_robot, problem1, seconds=0.2)
    try:
        os.kill(scene.server.pid, signal.SIGKILL)
        scene.vis.window.zmq_socket.setsockopt(zmq.RCVTIMEO, 200)  # instead of REPLY_TIMEOUT_S
        with pytest.raises(extjac.ViewerError, match=r"the meshcat server stopped answering"), \
                viewer._server_replies():
            scene.vis.static_html()
    finally:
        scene.close()
    assert not psutil.Process().children(recursive=True)


def test_bad_layout(polycrank_robot, problem1):
    with pytest.raises(extjac.ExtjacError, match="unknown layout 'stacked'"):
        build_animation(polycrank_robot, problem1, layout="stacked")
    with pytest.raises(extjac.ExtjacError, match="nothing to animate"):
        build_animation(polycrank_robot, {})


# ------------------------------------------------------------- robots without visual geometry


def commands(page):
    """The meshcat commands a static page replays (msgpack, inline as base64)."""
    import base64
    import re

    import umsgpack

    blobs = re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", page.read_text())
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


@pytest.fixture(scope="module")
def bare_robot(polycrank_robot):
    """POLYCRANK's kinematics with no geometry at all (as when its meshes are missing)."""
    bare = extjac.load_robot(polycrank_robot.model, joint_map=polycrank_robot.joint_map, name="bare")
    assert bare.visual_model.ngeoms == 0
    return bare


@pytest.fixture(scope="module")
def shapes_page(bare_robot, problem1, tmp_path_factory):
    return write_animation_html(bare_robot, problem1, tmp_path_factory.mktemp("shapes") / "shapes.html")


def test_a_robot_without_meshes_is_drawn_as_simple_shapes(bare_robot, problem1, shapes_page, pages):
    cmds = commands(shapes_page)
    njoints = bare_robot.model.njoints
    for label in problem1:
        root = f"/meshcat/extjac/{label}/shapes/"
        kinds = [c["object"]["geometries"][0]["type"] for c in cmds
                 if c["type"] == "set_object" and c["path"].startswith(root)]
        # a sphere at every joint and the tool, a cylinder from each joint's parent and to the tool
        assert kinds.count("SphereGeometry") == njoints and kinds.count("CylinderGeometry") == njoints
    animated = {a["path"] for c in cmds if c["type"] == "set_animation" for a in c["animations"]}
    assert {f"/meshcat/extjac/pinv/shapes/joint{j:03d}" for j in range(1, njoints)} <= animated
    assert "/meshcat/extjac/eq28/shapes/link_tool" in animated
    # the tool's sphere starts where the tool is
    first = next(c for c in cmds if c["type"] == "set_transform" and c["path"].endswith("pinv/shapes/joint_tool"))
    tool = extjac.FrameTaskMap(bare_robot, "tool", "position").value(problem1["pinv"].x[0])
    assert np.allclose(first["matrix"][12:15], tool, atol=1e-12)
    # a robot with visuals is drawn from them, as before
    assert not any("/shapes/" in c.get("path", "") for c in commands(pages[0]))


def test_browser_shows_the_simple_shapes_moving(shapes_page, pages, tmp_path):
    exe = chromium()
    empty = screenshot(exe, pages[2], tmp_path / "empty.png", tmp_path)
    early = screenshot(exe, shapes_page, tmp_path / "early.png", tmp_path, budget_ms=300)
    late = screenshot(exe, shapes_page, tmp_path / "late.png", tmp_path, budget_ms=4000)
    pixels = empty.shape[0] * empty.shape[1]
    assert changed(late, empty) > 0.005 * pixels  # the arm is drawn
    assert changed(late, early) > 100  # and moves


def test_animation_of_a_urdf_whose_meshes_are_missing(tmp_path):
    import warnings

    from test_urdf import tinybot

    urdf = tmp_path / "tinybot.urdf"
    urdf.write_text(tinybot())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", extjac.ExtjacWarning)
        robot = extjac.load_robot(urdf)
    task = extjac.FrameTaskMap(robot, "tip", "position")
    x0 = np.array([0.2, 0.5, -0.6, 0.4])
    traj = solve(task, PseudoInverse(), x0, task.value(x0) + np.array([0.02, 0.02, -0.02]), theta_max=2.0,
                 n_samples=21)
    page = write_animation_html(robot, {"pinv": traj}, tmp_path / "tiny.html", frame="tip", seconds=0.5)
    kinds = [c["object"]["geometries"][0]["type"] for c in commands(page) if c["type"] == "set_object"
             and "/shapes/" in c["path"]]
    assert kinds.count("SphereGeometry") == 5 and kinds.count("CylinderGeometry") == 5


def test_cylinder_rotation_takes_y_to_the_link():
    from extjac.viz.meshcat import _y_to

    rng = np.random.default_rng(0)
    directions = [np.array([0.0, 1.0, 0.0]), np.array([0.0, -1.0, 0.0])] + list(rng.normal(size=(20, 3)))
    for d in directions:
        d = d / np.linalg.norm(d)
        R = _y_to(d)
        assert np.allclose(R @ [0.0, 1.0, 0.0], d, atol=1e-12)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(R), 1.0)


def test_the_legend_is_on_the_rendered_page(polycrank_robot, problem1, tmp_path):
    """Every method's name, velocity norm and drift are in the page's DOM as Chromium
    renders it (not only in meshcat's scene tree), in a box whose colour swatches, the
    figures' colours, are drawn in the top-left corner of the screenshot; a floor is
    drawn under the robots."""
    from extjac.viz.plots import COLORS

    exe = chromium()
    trajs = {k: problem1[k] for k in ("pinv", "eq28")}
    page = write_animation_html(polycrank_robot, trajs, tmp_path / "legend.html", drift={"pinv": 0.16, "eq28": 1e-11})
    profile = tmp_path / "profile-dom"
    dom = subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                          "--use-angle=swiftshader", "--no-first-run", f"--user-data-dir={profile}",
                          "--virtual-time-budget=3000", "--dump-dom", page.as_uri()],
                         capture_output=True, text=True, timeout=120).stdout
    for label in trajs:
        assert f"{label}: velocity norm {trajs[label].velocity_norm:.4g}" in dom
    assert "drift 0.16 rad" in dom and "drift 1e-11 rad" in dom
    px = screenshot(exe, page, tmp_path / "legend.png", tmp_path)
    corner = px[:80, :400]
    for label in trajs:
        rgb = np.array([int(COLORS[label][i:i + 2], 16) for i in (1, 3, 5)])
        assert np.count_nonzero(np.abs(corner - rgb).sum(axis=2) < 30) >= 100, label  # a 14 x 14 swatch
    bottom = px[300:]  # the floor under the robots: grey (r = g = b), where the background is blue
    grey = (np.ptp(bottom, axis=2) < 12) & (bottom.min(axis=2) > 120)
    assert np.mean(grey) > 0.2
