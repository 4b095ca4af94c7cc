"""meshcat animations: the static page, the live server, and a real headless browser."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import subprocess

import numpy as np
import pytest
from PIL import Image

import extjac
from extjac import polycrank as pc
from extjac.inverses import PseudoInverse
from extjac.solver import solve
from extjac.viz.meshcat import build_animation, write_animation_html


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

    with contextlib.redirect_stdout(io.StringIO()):
        vis = meshcat.Visualizer()
    try:
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)
        path.write_text(vis.static_html())
    finally:
        vis.window.server_proc.kill()
        vis.window.server_proc.wait()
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
        assert "127.0.0.1" in scene.vis.window.zmq_url
        assert scene.frames == 30 and scene.labels == ["pinv", "eq28"]
    finally:
        scene.close()
    assert scene.vis.window.server_proc.poll() is not None


def test_bad_layout(polycrank_robot, problem1):
    with pytest.raises(extjac.ExtjacError, match="unknown layout 'stacked'"):
        build_animation(polycrank_robot, problem1, layout="stacked")
    with pytest.raises(extjac.ExtjacError, match="nothing to animate"):
        build_animation(polycrank_robot, {})
