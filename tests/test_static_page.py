"""The light static page: commands kept instead of sent, every binary array stored once,
animation keys as float32 arrays, everything compressed, controls on the page."""

from __future__ import annotations

import base64
import gzip
import json
import re

import meshcat
import meshcat.geometry as g
import numpy as np
from meshcat.animation import Animation

from extjac.viz.static_page import CommandLog, encode_commands, scene_page


def _scene():
    log = CommandLog()
    vis = meshcat.Visualizer(window=log)
    mesh = g.TriangularMeshGeometry(np.arange(12.0).reshape(4, 3), np.array([[0, 1, 2], [0, 2, 3]]))
    for name in ("a", "b", "c"):  # three copies of one mesh
        vis[f"robot/{name}"].set_object(mesh, g.MeshPhongMaterial(color=0x112233))
    anim = Animation(default_framerate=10)
    for f in range(5):
        with anim.at_frame(vis, f) as frame:
            T = np.eye(4)
            T[:3, 3] = [0.1 * f, 0.0, 1.0 / 3.0]
            frame["robot/a"].set_transform(T)
    vis.set_animation(anim, play=True, repetitions=2)
    return log.commands


def _decoded(scene, blob):
    meta = json.loads(scene)
    arrays = [np.frombuffer(blob, dtype=k, count=n, offset=o) for k, o, n in meta["buffers"]]
    return meta["commands"], arrays


def test_the_log_keeps_every_command_in_order():
    commands = _scene()
    assert [c["type"] for c in commands] == ["set_object"] * 3 + ["set_animation"]
    assert [c["path"] for c in commands[:3]] == ["/meshcat/robot/a", "/meshcat/robot/b", "/meshcat/robot/c"]


def test_a_mesh_used_three_times_is_stored_once():
    commands, arrays = _decoded(*encode_commands(_scene()))
    refs = [c["object"]["geometries"][0]["data"]["attributes"]["position"]["array"]["$b"] for c in commands[:3]]
    assert len(set(refs)) == 1
    assert np.array_equal(arrays[refs[0]], np.arange(12.0, dtype=np.float32))
    faces = commands[0]["object"]["geometries"][0]["data"]["index"]["array"]
    assert arrays[faces["$b"]].dtype == np.uint32 and list(arrays[faces["$b"]]) == [0, 1, 2, 0, 2, 3]


def test_animation_keys_become_float32_times_and_values():
    commands, arrays = _decoded(*encode_commands(_scene()))
    (clip,) = [a["clip"] for a in commands[3]["animations"]]
    assert clip["fps"] == 10 and commands[3]["options"] == {"play": True, "repetitions": 2}
    tracks = {t["name"]: t for t in clip["tracks"]}
    assert set(tracks) == {".position", ".quaternion"} and "keys" not in tracks[".position"]
    position = tracks[".position"]
    assert np.array_equal(arrays[position["times"]["$b"]], np.arange(5, dtype=np.float32))
    values = arrays[position["values"]["$b"]].reshape(5, 3)
    assert values.dtype == np.float32
    assert np.allclose(values, [[0.1 * f, 0.0, 1.0 / 3.0] for f in range(5)], atol=1e-7)
    # the two tracks' times are one array
    assert tracks[".quaternion"]["times"] == position["times"]
    q = arrays[tracks[".quaternion"]["values"]["$b"]].reshape(5, 4)
    assert np.allclose(q, [[0.0, 0.0, 0.0, 1.0]] * 5)


def test_buffers_are_aligned_for_typed_arrays():
    scene, blob = encode_commands(_scene())
    for kind, offset, count in json.loads(scene)["buffers"]:
        assert offset % 8 == 0 and offset + count * np.dtype(kind).itemsize <= len(blob)


def test_the_page_holds_the_compressed_scene_controls_and_overlay():
    commands = _scene()
    text = scene_page(commands, title="t <1>", frames=5, fps=10, overlay="<div id='legend'>x</div>")
    assert text.startswith("<!DOCTYPE html>") and "<title>t &lt;1&gt;</title>" in text
    parts = dict(re.findall(r"id='(extjac-[a-z]+)'>([A-Za-z0-9+/=]+)</script>", text))
    assert set(parts) == {"extjac-viewer", "extjac-scene", "extjac-buffers"}
    scene = gzip.decompress(base64.b64decode(parts["extjac-scene"]))
    blob = gzip.decompress(base64.b64decode(parts["extjac-buffers"]))
    assert (scene, blob) == encode_commands(commands)
    assert b"MeshCat" in gzip.decompress(base64.b64decode(parts["extjac-viewer"]))
    assert "<div id='legend'>x</div>" in text and "id='extjac-play'" in text and "max='4'" in text
    assert "const anim = viewer.animator, fps = 10, last = 4;" in text


def test_the_same_scene_built_twice_makes_the_same_page():
    """meshcat gives every object a fresh time- and host-based id; the page numbers
    them in order, so two builds of one scene are byte for byte the same page, and a
    geometry shared by copies keeps one id."""
    first, second = _scene(), _scene()
    assert first[0]["object"]["geometries"][0]["uuid"] != second[0]["object"]["geometries"][0]["uuid"]
    page = scene_page(first, title="t", frames=5, fps=10)
    assert page == scene_page(second, title="t", frames=5, fps=10)
    commands, _ = _decoded(*encode_commands(first))
    ids = [c["object"]["geometries"][0]["uuid"] for c in commands[:3]]
    assert len(set(ids)) == 1 and ids[0].startswith("extjac-")
    for c in commands[:3]:
        assert c["object"]["object"]["geometry"] == ids[0]
        assert c["object"]["object"]["material"] == c["object"]["materials"][0]["uuid"]
    assert not re.search(r"[0-9a-f]{8}-[0-9a-f]{4}-", scene_page(first, title="t", frames=5, fps=10).split(
        "extjac-viewer")[0] + json.dumps(commands))
