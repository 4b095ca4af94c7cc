"""The fit-scale section of ``extjac bench`` on a tiny configuration: its structure,
its sizes against closed forms, the sums of 1 and 2 workers against this process's,
its targets and its table. No timing is asserted."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from extjac.augmenters.ritz_moments import ChunkSums
from extjac.bench.fit_scale import FitScaleConfig, relative_difference
from extjac.bench.run import format_report, targets
from extjac.errors import InvalidValueError

TINY_SIZES = {"panda_degrees": (2,), "baxter_degrees": (2,), "panda_points": 1 << 10, "baxter_points": 1 << 10,
              "repeats": 1, "speedup_robot": "panda", "speedup_degree": 2, "speedup_points": 1 << 12,
              "speedup_chunk": 1 << 10, "speedup_repeats": 1, "workers": (1, 2)}
TINY = FitScaleConfig(**TINY_SIZES)  # type: ignore[arg-type]

#: The section in its own process, as ``extjac bench`` runs it: its local clusters use
#: Python's multiprocessing, whose helper process lives as long as the interpreter.
_CHILD = """
import json, sys
from extjac._io import to_jsonable
from extjac.bench.fit_scale import FitScaleConfig, fit_scale
sizes = {k: tuple(v) if isinstance(v, list) else v for k, v in json.loads(sys.argv[1]).items()}
print(json.dumps(to_jsonable(fit_scale(FitScaleConfig(**sizes)))))
"""


@pytest.fixture(scope="module")
def section():
    done = subprocess.run([sys.executable, "-c", _CHILD, json.dumps(TINY_SIZES)], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_throughput_rows_have_the_fit_sizes_and_positive_rates(section):
    rows = {(t["robot"], t["degree"]): t for t in section["throughput"]}
    assert set(rows) == {("panda", 2), ("baxter", 2)}
    for (robot, degree), t in rows.items():
        n, r = (7, 1) if robot == "panda" else (14, 2)
        assert (t["n"], t["r"]) == (n, r)
        assert t["K"] == math.comb(n + degree, degree) - 1  # full basis without the constant
        assert 1 <= t["d"] <= n and t["points"] == 1 << 10
        assert t["seconds"] > 0 and t["points_per_second"] > 0 and t["flop_rate"] > 0
        m = n - r  # the cost model's per-point flops, written out again
        per_point = 2 / 3 * m**3 + 2 * m * m * n + t["A"] * t["d"] + 2 * t["A"] * r * n
        assert t["flops_of_chunks"] == pytest.approx(t["points"] * per_point, rel=1e-12)
        assert t["flop_rate"] == pytest.approx(t["flops_of_chunks"] / t["seconds"], rel=1e-12)


def test_one_and_two_workers_sum_what_this_process_sums(section):
    sp = section["speedup"]
    assert "skipped" not in sp, sp.get("skipped")
    assert sp["points"] == 1 << 12 and sp["chunks"] == 4  # several chunks, so that two workers can share them
    assert [r["workers"] for r in sp["runs"]] == [1, 2]
    for r in sp["runs"]:
        assert r["max_relative_difference"] <= 1e-12
        assert r["seconds"] > 0 and r["startup_seconds"] > 0 and r["worker_cpu_utilisation"] >= 0
    assert sp["speedup"]["1"] == 1.0
    assert sp["speedup"]["2"] == pytest.approx(sp["runs"][0]["seconds"] / sp["runs"][1]["seconds"])
    assert section["seconds"] > 0 and section["threads"] >= 1


def test_relative_difference_sees_a_changed_moment_or_norm():
    rng = np.random.default_rng(0)
    a = ChunkSums(rng.standard_normal((5, 2, 7)), 3.0, 100)
    assert relative_difference(a, a) == 0.0
    moved = a.moments.copy()
    moved[4, 1, 6] += 1e-9 * np.max(np.abs(a.moments))
    assert relative_difference(ChunkSums(moved, 3.0, 100), a) == pytest.approx(1e-9, rel=1e-6)
    assert relative_difference(ChunkSums(a.moments, 3.0 + 3e-10, 100), a) == pytest.approx(1e-10, rel=1e-6)


def _with_speedup(speedup: float, diff: float) -> dict:
    runs = [{"workers": 1, "seconds": 2.0, "startup_seconds": 1.0, "worker_cpu_utilisation": 0.9,
             "max_relative_difference": 0.0},
            {"workers": 2, "seconds": 2.0 / speedup, "startup_seconds": 1.5, "worker_cpu_utilisation": 0.6,
             "max_relative_difference": diff}]
    row = {"robot": "panda", "degree": 2, "K": 35, "A": 36, "n": 7, "r": 1, "d": 5, "points": 1024,
           "seconds": 0.01, "points_per_second": 102400.0, "flop_rate": 1e9}
    return {"threads": 2, "throughput": [row],
            "speedup": {"robot": "baxter", "degree": 3, "K": 679, "points": 65536, "chunks": 16,
                        "in_process_seconds": 1.8, "runs": runs, "speedup": {"1": 1.0, "2": speedup},
                        "max_relative_difference": diff}}


@pytest.mark.parametrize("speedup, diff, fast, same", [(1.8, 0.0, True, True), (1.2, 0.0, False, True),
                                                       (1.6, 1e-10, True, False)])
def test_targets_judge_the_speedup_at_1_5_and_the_sums_at_1e_12(speedup, diff, fast, same):
    out = {t["target"]: t for t in targets({"fit_scale": _with_speedup(speedup, diff)})}
    faster = out["fit on 2 workers / on 1 (speed-up of the chunk sums)"]
    assert faster["met"] is fast and faster["bound"] == 1.5 and faster["measured"] == speedup
    assert out["fit on workers: sums / this process's sums (max relative difference)"]["met"] is same


def test_no_target_without_a_speedup_and_the_table_says_skipped():
    results = {"fit_scale": {**_with_speedup(1.8, 0.0), "speedup": {"skipped": "no Dask here"}}}
    assert not [t for t in targets(results) if "workers" in t["target"]]
    machine = {"date": "2026-01-01", "cpu": "cpu", "cores": 2, "python": "3.11", "system": "Linux"}
    text = format_report({"machine": machine, **results})
    assert "fit scale" in text and "skipped (no Dask here)" in text and "102,400" in text


def test_the_table_has_a_row_per_worker_count():
    machine = {"date": "2026-01-01", "cpu": "cpu", "cores": 2, "python": "3.11", "system": "Linux"}
    text = format_report({"machine": machine, "fit_scale": _with_speedup(1.8, 0.0)})
    assert "1 worker(s):   2.00 s   1.00x" in text and "2 worker(s):   1.11 s   1.80x" in text


def test_bad_sizes_are_refused():
    with pytest.raises(InvalidValueError, match="speedup_robot"):
        FitScaleConfig(speedup_robot="ur5")
    with pytest.raises(InvalidValueError, match="at least 1"):
        FitScaleConfig(workers=(0, 2))
