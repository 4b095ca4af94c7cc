"""A meshcat scene as one light, self-contained HTML page (no server to make or view it).

The scene is built against a :class:`CommandLog` — a meshcat window that keeps every
command instead of sending it — and the page replays the commands in meshcat's own
viewer. What makes the page light:

* every binary array (vertices, faces, animation keys) is stored once, however many
  commands use it: the copies of a robot share their meshes;
* animation keys are float32 arrays, not lists of msgpack doubles;
* the viewer code, the commands and the arrays are gzip-compressed, and the browser
  inflates them (``DecompressionStream``) when the page opens.

The page has play/pause and a time slider under the scene; ``page.html#frame=K`` opens
it paused at frame K.
"""

from __future__ import annotations

import base64
import functools
import gzip
import hashlib
import html as markup
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["PAGE_BUDGET_MESHES", "PAGE_BUDGET_SHAPES", "CommandLog", "encode_commands", "scene_page"]

#: The size a page aims at (bytes) for a robot drawn from primitives or simple shapes.
PAGE_BUDGET_SHAPES = 1_000_000
#: The size a page aims at (bytes) for a robot drawn from meshes.
PAGE_BUDGET_MESHES = 5_000_000

# meshcat's msgpack extension codes for typed arrays
_EXT_KINDS = {0x12: "u1", 0x15: "i4", 0x16: "u4", 0x17: "f4"}


class CommandLog:
    """A meshcat window (``meshcat.Visualizer(window=CommandLog())``) that keeps every
    command, lowered to its message, in order, instead of sending it to a server."""

    def __init__(self) -> None:
        self.commands: list[dict[str, Any]] = []

    def send(self, command: Any) -> None:
        """Keep one command (meshcat's ``SetObject``, ``SetTransform``, ...)."""
        self.commands.append(command.lower())


class _Buffers:
    """Distinct binary arrays, concatenated at 8-byte-aligned offsets."""

    def __init__(self) -> None:
        self.table: list[list[Any]] = []  # [kind, byte offset, element count]
        self._chunks: list[bytes] = []
        self._size = 0
        self._index: dict[tuple[str, bytes], int] = {}

    def ref(self, kind: str, data: bytes) -> dict[str, int]:
        """A reference {"$b": i} to ``data`` (bytes of one array of ``kind``), stored once."""
        key = (kind, hashlib.sha1(data).digest())
        if key not in self._index:
            self._index[key] = len(self.table)
            self.table.append([kind, self._size, len(data) // np.dtype(kind).itemsize])
            pad = -len(data) % 8
            self._chunks.append(data + b"\0" * pad)
            self._size += len(data) + pad
        return {"$b": self._index[key]}

    def blob(self) -> bytes:
        return b"".join(self._chunks)


def _collect_uuids(value: Any, found: dict[str, str]) -> None:
    """Number every object, geometry and material id in order of first appearance."""
    if isinstance(value, dict):
        if isinstance(value.get("uuid"), str):
            found.setdefault(value["uuid"], f"extjac-{len(found)}")
        for v in value.values():
            _collect_uuids(v, found)
    elif isinstance(value, (list, tuple)):
        for v in value:
            _collect_uuids(v, found)


def _lowered(value: Any, buffers: _Buffers, ids: dict[str, str]) -> Any:
    """A lowered command as JSON values, its binary arrays replaced by references and
    its ids (meshcat makes time- and host-based ones) by ``ids``."""
    import umsgpack

    if isinstance(value, dict):
        return {k: _lowered(v, buffers, ids) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_lowered(v, buffers, ids) for v in value]
    if isinstance(value, str):
        return ids.get(value, value)
    if isinstance(value, umsgpack.Ext):
        return buffers.ref(_EXT_KINDS[value.type], value.data)
    if isinstance(value, (bytes, bytearray)):
        return buffers.ref("u1", bytes(value))
    if isinstance(value, np.generic):
        return value.item()
    return value


def _animation(command: dict[str, Any], buffers: _Buffers) -> dict[str, Any]:
    """A set_animation command with each track's keys as float32 times and values."""
    animations = []
    for animation in command["animations"]:
        tracks = []
        for track in animation["clip"]["tracks"]:
            times = np.array([k["time"] for k in track["keys"]], dtype=np.float32)
            values = np.array([k["value"] for k in track["keys"]], dtype=np.float32)
            tracks.append({"name": track["name"], "type": track["type"],
                           "times": buffers.ref("f4", times.tobytes()),
                           "values": buffers.ref("f4", values.tobytes())})
        clip = {**animation["clip"], "tracks": tracks}
        animations.append({"path": animation["path"], "clip": clip})
    return {**command, "animations": animations}


def encode_commands(commands: Sequence[dict[str, Any]]) -> tuple[bytes, bytes]:
    """(JSON of the commands and the buffer table, the buffers' bytes): every binary
    array a reference into the buffers, stored once; ids numbered in order, so that
    the same scene gives the same bytes on any machine at any time."""
    buffers = _Buffers()
    ids: dict[str, str] = {}
    _collect_uuids(commands, ids)
    out = [_lowered(_animation(c, buffers) if c["type"] == "set_animation" else c, buffers, ids) for c in commands]
    text = json.dumps({"buffers": buffers.table, "commands": out}, separators=(",", ":"), allow_nan=False)
    return text.encode("utf-8"), buffers.blob()


@functools.cache
def _viewer_code() -> str:
    """meshcat's viewer script, gzip-compressed and base64-encoded (made once)."""
    import meshcat

    script = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    return _packed(script.read_bytes())


def _packed(data: bytes) -> str:
    # mtime=0: the same scene gives the same page
    return base64.b64encode(gzip.compress(data, compresslevel=9, mtime=0)).decode("ascii")


_STYLE = """
body { margin: 0; overflow: hidden; }
#meshcat-pane { width: 100vw; height: 100vh; }
#extjac-controls { position: fixed; bottom: 12px; left: 12px; z-index: 10; display: flex; gap: 8px;
  align-items: center; background: rgba(255,255,255,0.92); padding: 6px 10px; border-radius: 6px;
  font: 14px system-ui, sans-serif; color: #222; }
#extjac-controls input { width: 320px; }
"""

_LOADER = """
(async () => {
  const bytes = id => Uint8Array.from(atob(document.getElementById(id).textContent.trim()), c => c.charCodeAt(0));
  const inflate = id => new Response(new Blob([bytes(id)]).stream()
      .pipeThrough(new DecompressionStream("gzip"))).arrayBuffer();
  const code = document.createElement("script");
  code.textContent = new TextDecoder().decode(await inflate("extjac-viewer"));
  document.head.appendChild(code);
  const scene = JSON.parse(new TextDecoder().decode(await inflate("extjac-scene")));
  const blob = await inflate("extjac-buffers");
  const kinds = {f4: Float32Array, u4: Uint32Array, i4: Int32Array, u1: Uint8Array};
  // a copy per use: three.js scales animation times in place
  const revive = v => {
    if (Array.isArray(v)) return v.map(revive);
    if (v === null || typeof v !== "object") return v;
    if ("$b" in v) {
      const [kind, offset, count] = scene.buffers[v.$b];
      const type = kinds[kind];
      return new type(blob.slice(offset, offset + count * type.BYTES_PER_ELEMENT));
    }
    for (const k in v) v[k] = revive(v[k]);
    return v;
  };
  const viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  for (const cmd of scene.commands) viewer.handle_command(revive(cmd));
  window.extjacViewer = viewer;
  const anim = viewer.animator, fps = FPS, last = LAST;
  const button = document.getElementById("extjac-play"), slider = document.getElementById("extjac-time");
  const label = document.getElementById("extjac-frame");
  const show = f => { slider.value = f; label.textContent = `frame ${f} / ${last}`; };
  const go = f => { anim.pause(); button.textContent = "Play"; anim.seek(f / fps); anim.time = f / fps; show(f); };
  button.onclick = () => {
    if (anim.playing) { anim.pause(); button.textContent = "Play"; }
    else { anim.play(); button.textContent = "Pause"; }
  };
  slider.oninput = () => go(Number(slider.value));
  const tick = () => {
    if (anim.playing) show(Math.min(last, Math.round(anim.time * fps)));
    requestAnimationFrame(tick);
  };
  const start = /frame=(\\d+)/.exec(location.hash);
  if (start) go(Math.min(last, Number(start[1]))); else button.textContent = "Pause";
  tick();
  document.body.dataset.extjacReady = "1";
})();
"""


def _controls(frames: int) -> str:
    return (f"<div id='extjac-controls'><button id='extjac-play'>Play</button>"
            f"<input id='extjac-time' type='range' min='0' max='{frames - 1}' step='1' value='0' "
            f"aria-label='animation frame'><span id='extjac-frame'>frame 0 / {frames - 1}</span></div>")


def scene_page(commands: Sequence[dict[str, Any]], *, title: str, frames: int, fps: int,
               overlay: str = "") -> str:
    """The self-contained page replaying ``commands`` (from a :class:`CommandLog`), with
    play/pause and a slider over its ``frames`` animation frames at ``fps``, and the
    HTML ``overlay`` (a legend) on top."""
    scene, blob = encode_commands(commands)
    loader = _LOADER.replace("FPS", str(int(fps))).replace("LAST", str(int(frames) - 1))
    data = "".join(f"<script type='application/octet-stream' id='{name}'>{text}</script>"
                   for name, text in (("extjac-viewer", _viewer_code()), ("extjac-scene", _packed(scene)),
                                      ("extjac-buffers", _packed(blob))))
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{markup.escape(title)}</title>"
            f"<style>{_STYLE}</style></head><body><div id='meshcat-pane'></div>{overlay}{_controls(frames)}"
            f"{data}<script>{loader}</script></body></html>")
