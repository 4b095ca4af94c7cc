"""Headless Chromium for the page tests, driven over the DevTools protocol on a pipe.

A page is read (DOM, screenshot) once it says it is ready, not after a fixed time: an
animation page sets ``document.body.dataset.extjacReady`` when its scene is drawn, any
page is ready at its load event. On a loaded machine that takes longer, not differently.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import select
import shutil
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

#: How long a page may take to say it is ready (s): generous, as a slow machine only waits.
READY_TIMEOUT = 300.0
#: An animation page's scene has been drawn: its own flag, then two animation frames.
SCENE_READY = "document.body && document.body.dataset.extjacReady === '1'"
#: Any page has loaded, its images included.
LOADED = "document.readyState === 'complete'"


def chromium() -> str:
    """The headless browser, or skip (fail when EXTJAC_REQUIRE_BROWSER=1, as in CI)."""
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("EXTJAC_REQUIRE_BROWSER") == "1":
            pytest.fail("EXTJAC_REQUIRE_BROWSER=1 but no chromium executable was found")
        pytest.skip("no chromium on this machine (install Debian's chromium package to run browser tests)")
    return exe


class Browser:
    """One headless Chromium, its DevTools protocol on fds 3 (commands) and 4 (replies)."""

    def __init__(self, exe: str, profile: Path):
        commands_r, self._commands = os.pipe()
        self._replies, replies_w = os.pipe()

        def pipes() -> None:  # in the child, before exec: the fds Chromium reads and writes
            os.dup2(commands_r, 3)
            os.dup2(replies_w, 4)

        flags = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                 "--use-angle=swiftshader", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run", f"--user-data-dir={profile}", "--remote-debugging-pipe",
                 "about:blank"]
        self.process = subprocess.Popen([exe, *flags], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, close_fds=False, preexec_fn=pipes)
        os.close(commands_r)
        os.close(replies_w)
        self._next, self._buffer = 0, b""
        self._targets: dict[str, str] = {}

    def send(self, method: str, params: dict[str, Any] | None = None, session: str | None = None,
             timeout: float = 60.0) -> dict[str, Any]:
        """One command and its reply's result (events in between are skipped)."""
        self._next += 1
        message: dict[str, Any] = {"id": self._next, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        os.write(self._commands, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def _read(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._replies], [], [], left)[0]:
                raise TimeoutError("chromium did not answer in time")
            chunk = os.read(self._replies, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed its protocol pipe")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def open(self, url: str, ready: str, width: int = 800, height: int = 600) -> str:
        """A new tab of ``width`` x ``height`` at ``url``, returned once ``ready`` (a JavaScript
        condition) holds and two frames have been drawn since; its session id."""
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}, session)
        self.send("Page.navigate", {"url": url}, session)
        self._targets[session] = target
        self.wait(session, ready)
        return session

    def close_tab(self, session: str) -> None:
        """Close the tab of ``session`` (an animation left playing costs the machine)."""
        self.send("Target.closeTarget", {"targetId": self._targets.pop(session)})

    def wait(self, session: str, condition: str, timeout: float = READY_TIMEOUT) -> None:
        """Until the JavaScript ``condition`` holds in the tab, then two animation frames more.

        Raises:
            TimeoutError: The condition did not hold within ``timeout`` seconds.
        """
        script = (f"new Promise(done => {{ const t0 = Date.now(); const poll = () => {{"
                  f" let ok = false; try {{ ok = Boolean({condition}); }} catch (e) {{}}"
                  f" if (ok) requestAnimationFrame(() => requestAnimationFrame(() => done(true)));"
                  f" else if (Date.now() - t0 > {int(timeout * 1000)}) done(false);"
                  f" else setTimeout(poll, 20); }}; poll(); }})")
        found = self.send("Runtime.evaluate", {"expression": script, "awaitPromise": True, "returnByValue": True},
                          session, timeout=timeout + 60)
        if found.get("result", {}).get("value") is not True:
            raise TimeoutError(f"the page did not reach {condition!r} within {timeout:g} s")

    def evaluate(self, session: str, expression: str) -> Any:
        found = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True}, session)
        return found.get("result", {}).get("value")

    def screenshot(self, session: str, png: Path) -> np.ndarray:
        """The tab as RGB pixels (int), also written to ``png``."""
        from PIL import Image

        png.write_bytes(base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"}, session)["data"]))
        return np.asarray(Image.open(png).convert("RGB")).astype(int)

    def dom(self, session: str) -> str:
        return str(self.evaluate(session, "document.documentElement.outerHTML"))

    def shot(self, url: str, png: Path, ready: str = SCENE_READY, then: str | None = None,
             size: tuple[int, int] = (800, 600)) -> np.ndarray:
        """A screenshot of ``url`` once ``ready`` holds (and then ``then``, if given); the tab
        is closed after."""
        session = self.open(url, ready, *size)
        try:
            if then is not None:
                self.wait(session, then)
            return self.screenshot(session, png)
        finally:
            self.close_tab(session)

    def page_dom(self, url: str, ready: str = SCENE_READY) -> str:
        """The DOM of ``url`` once ``ready`` holds; the tab is closed after."""
        session = self.open(url, ready)
        try:
            return self.dom(session)
        finally:
            self.close_tab(session)

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.send("Browser.close", timeout=10)
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(timeout=20)
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        os.close(self._commands)
        os.close(self._replies)


@contextlib.contextmanager
def browser(tmp_path: Path) -> Iterator[Browser]:
    """A headless Chromium for the block (skips or fails as :func:`chromium` says)."""
    b = Browser(chromium(), tmp_path / "chromium-profile")
    try:
        yield b
    finally:
        b.close()
