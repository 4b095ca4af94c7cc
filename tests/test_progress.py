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


def test_a_solve_reports_its_progress_in_theta(polycrank_task):
    from extjac import polycrank as pc
    from extjac.inverses import PseudoInverse
    from extjac.solver import SolveOptions, solve

    seen: list[tuple[int, int]] = []
    for discrete in (False, True):
        seen.clear()
        solve(polycrank_task, PseudoInverse(), pc.PROBLEM_1.x0, pc.PROBLEM_1.target, SolveOptions(discrete=discrete),
              progress=lambda done, total: seen.append((done, total)))
        done = [d for d, _ in seen]
        assert done == sorted(set(done)) and done[-1] == 100 and {t for _, t in seen} == {100}
        assert len(done) >= (10 if discrete else 20)  # one report a step, new percentages only


def test_the_command_line_shows_a_bar_on_a_terminal_only(monkeypatch, capsys):
    from extjac.cli import main

    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    # the bar appears after 2 s; this solve is quicker, so show it at once
    monkeypatch.setattr("extjac.cli.solve.stderr_progress",
                        lambda **options: stderr_progress(min_seconds=0.0, **options))
    assert main(["solve", "--method", "pinv"]) == 0
    assert "solve (pinv) [" in term.getvalue() and "100/100 % of theta_max\n" in term.getvalue()
    term.truncate(0)
    assert main(["solve", "--method", "pinv", "--json"]) == 0
    assert "solve (pinv)" not in term.getvalue()
