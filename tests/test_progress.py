"""The terminal progress bar: silent off a terminal and for short runs, a bar otherwise."""

from __future__ import annotations

import io
import sys

from extjac._progress import stderr_progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_no_bar_when_stderr_is_not_a_terminal(monkeypatch):
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert stderr_progress() is None


def test_bar_after_the_delay_ends_its_line(monkeypatch):
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    report = stderr_progress(min_seconds=0.0)
    assert report is not None
    report(5, 10)
    report(10, 10)
    assert term.getvalue() == (
        "\rfit [" + "#" * 15 + "." * 15 + "] 5/10 points"
        "\rfit [" + "#" * 30 + "] 10/10 points\n"
    )


def test_a_run_shorter_than_the_delay_prints_nothing(monkeypatch):
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    report = stderr_progress(min_seconds=3600.0)
    assert report is not None
    report(5, 10)
    report(10, 10)
    assert term.getvalue() == ""
