"""``extjac fit``'s scale options: --plan, --memory, --polynomials, and the refusals."""

from __future__ import annotations

import json
import sys

import pytest

from extjac.cli import main
from extjac.cli.values import memory_size

PANDA = ["--robot", "panda", "--lock", "panda_finger_joint1", "panda_finger_joint2", "--frame", "panda_hand"]


def test_the_plan_is_what_the_fit_then_does(capsys, tmp_path):
    """--plan writes nothing; its points, basis size and chunks are those the fit then
    reports, its memory is within the budget, and it estimates 1 and N workers."""
    assert main(["fit", *PANDA, "--degree", "3", "--plan", "--json", "--workers", "2"]) == 0
    plan = json.loads(capsys.readouterr().out)["plan"]
    out = tmp_path / "f.json"
    assert main(["fit", *PANDA, "--degree", "3", "--out", str(out), "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert plan["points"] == fit["points"] and plan["basis_size"] == len(fit["coefficients"]) == 119
    assert plan["total_bytes"] <= plan["memory"] == 512 << 20
    assert set(plan["seconds"]) == {"1", "2"} and 0 < plan["seconds"]["2"] < plan["seconds"]["1"]
    assert fit["inspection"] and json.loads(out.read_text())["metadata"]["polynomials"] == "legendre"


def test_the_plan_in_text_names_every_number(capsys):
    assert main(["fit", *PANDA, "--degree", "2", "--plan"]) == 0
    text = capsys.readouterr().out
    for word in ("points", "basis      K = 35 legendre polynomials", "chunks", "memory", "flops", "per point",
                 "on 1 worker(s)"):
        assert word in text


def test_a_fit_over_the_memory_budget_is_refused_before_any_work(capsys, tmp_path):
    out = tmp_path / "f.json"
    assert main(["fit", *PANDA, "--degree", "6", "--memory", "8M", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "above the memory budget of 8 MiB" in err[0] and "raise --memory" in err[0]
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--memory", "lots"], "invalid memory size 'lots'"),
        (["--memory", "0.5M"], "give a size from 1M to 1T"),
        (["--plan", "--design", "geometric"], "--plan apply to the variational design"),
        ([], "--out FILE is required"),
        (["--workers", "0", "--plan"], "workers"),
    ],
)
def test_bad_scale_options_are_one_line_exit_2(capsys, argv, message):
    assert main(["fit", *PANDA, *argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_memory_sizes():
    assert memory_size("512M") == 512 << 20 and memory_size("2G") == 2 << 30 and memory_size("1.5g") == 3 << 29
    assert memory_size("800") == 800 << 20 and memory_size("4096k") == 4 << 20 and memory_size("1GiB") == 1 << 30


def test_degree_5_needs_the_legendre_polynomials(capsys, tmp_path):
    """On the Panda's default box, degree-5 monomials make M ill-conditioned beyond 1e12
    (refused, saying what to use); the Legendre polynomials of the same space fit."""
    out = tmp_path / "m.json"
    assert main(["fit", *PANDA, "--degree", "5", "--polynomials", "monomial", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "monomials of degree 5 are ill-conditioned on this box" in err and "--polynomials legendre" in err
    assert not out.exists()
    assert main(["fit", *PANDA, "--degree", "5", "--out", str(out), "--json"]) == 0
    fit = json.loads(capsys.readouterr().out)
    assert fit["condition"] < 1e4 and len(fit["coefficients"]) == 791


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the process's age is read from /proc")
def test_the_plan_estimates_the_whole_command_and_its_peak_memory(capsys):
    """--plan adds to the fit's estimate the time so far (this process's age, which a
    fit spends again before its first point) and the tear-down, and its peak resident
    set holds the resident set now, M's working set and a chunk at the measured bytes."""
    from extjac.augmenters.fit_timing import EXIT_FRACTION

    assert main(["fit", *PANDA, "--degree", "3", "--plan", "--json"]) == 0
    plan = json.loads(capsys.readouterr().out)["plan"]
    times = plan["times"]
    assert times["so_far_seconds"] > 0 and times["seconds_per_point"] > 0 and times["bytes_per_point"] > 0
    assert plan["command_seconds"] == pytest.approx(times["so_far_seconds"] * (1 + EXIT_FRACTION)
                                                    + plan["seconds"]["1"], rel=1e-12)
    during = times["resident_bytes"] + plan["fixed_bytes"] + int(plan["chunk_size"] * times["bytes_per_point"])
    assert plan["peak_rss_bytes"] == max(during, times["peak_resident_bytes"])
    assert plan["seconds"]["1"] > plan["k_seconds"] > 0
    assert main(["fit", *PANDA, "--degree", "3", "--plan"]) == 0
    text = capsys.readouterr().out
    assert "before the fit: start-up, robot, region, leaf" in text and "peak RSS" in text


def test_a_loaded_machine_with_threaded_blas_gets_a_note():
    """More runnable processes than cores and a BLAS free to thread: a note saying the
    matrix products may take far longer, and how to avoid it; none otherwise."""
    from extjac.cli.fit_scale import load_note

    note = load_note(3.2, 2, {})
    assert note is not None and "load average 3.2 on 2 core(s)" in note and "OPENBLAS_NUM_THREADS=1" in note
    assert load_note(3.2, 2, {"OPENBLAS_NUM_THREADS": "1"}) is None
    assert load_note(3.2, 2, {"OMP_NUM_THREADS": "1"}) is None
    assert load_note(1.5, 2, {}) is None and load_note(3.2, 4, {"OPENBLAS_NUM_THREADS": "2"}) is None
    assert load_note(5.0, 4, {"OPENBLAS_NUM_THREADS": "2"}) is not None
