"""Property-based fuzzing of the command line: its numeric flags and its input files.

Whatever the input, a command ends with exit 0 (done), 2 (bad input, one line on
stderr) or 3 (stopped early, a status); never a traceback, never NaN or inf in what it
prints, and never a file other than the outputs asked for. Files are mutated from
valid ones: an augmenter saved by extjac and POLYCRANK's URDF.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from extjac import polycrank as pc
from extjac.cli import main
from extjac.robot import polycrank_urdf_path

SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)

#: Texts a user (or an attacker) might put where a number is expected.
ODD_NUMBERS = [
    "nan", "-nan", "inf", "-inf", "1e308", "-1e308", "1e-320", "1e999", "0", "-0", "-1", "1", "2", "pi",
    "-pi/2", "3*pi/4", "1/0", "abc", "", " ", "1,2", "0x10", "1_000", "9" * 400, "+".join(["1"] * 3000),
    "(" * 500 + "1" + ")" * 500, "1e", "--", "-", "True", "None", "__import__('os')",
]
odd_number = st.one_of(
    st.sampled_from(ODD_NUMBERS),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**20), 10**20).map(str),
)
#: Values a careful user might give: half of the fuzzed values, so that runs happen too.
plausible_number = st.one_of(
    st.floats(1e-3, 30.0).map(lambda v: f"{v:.3g}"),
    st.integers(1, 50).map(str),
    st.floats(-3.0, 3.0).map(lambda v: f"{v:.3g}"),
)
number_text = st.one_of(odd_number, plausible_number)

SOLVE_FLAGS = ["--gamma", "--theta-max", "--rtol", "--tolerance", "--time-budget", "--max-steps", "--cond-max",
               "--damping", "--step", "--leaf"]
REPEAT_FLAGS = ["--radius", "--period", "--cycles", "--gamma", "--tolerance", "--max-steps", "--cond-max"]
FIT_FLAGS = ["--degree", "--points", "--half-width", "--cond-max"]
#: Keeps a fuzzed run short where the flag itself is not the one fuzzed.
SHORT_RUN = {"--max-steps": "400", "--time-budget": "5"}
SHORT_FIT = {"--half-width": "0.2"}


def _run(argv: list[str], folder: Path) -> tuple[int, str, str]:
    """``extjac ARGV`` in-process with ``folder`` as the working directory: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse (--help, usage errors)
                code = exc.code if isinstance(exc.code, int) else 2
    finally:
        os.chdir(cwd)
    return code, out.getvalue(), err.getvalue()


def _numbers(doc: Any) -> Iterator[float]:
    """Every number in a JSON document."""
    if isinstance(doc, dict):
        for v in doc.values():
            yield from _numbers(v)
    elif isinstance(doc, list):
        for v in doc:
            yield from _numbers(v)
    elif isinstance(doc, (int, float)) and not isinstance(doc, bool):
        yield float(doc)


def _check(code: int, out: str, err: str, folder: Path, allowed: set[str]) -> None:
    assert code in (0, 2, 3), (code, err)
    assert "Traceback" not in err and "Traceback" not in out, err
    if code == 2:
        lines = [line for line in err.splitlines() if not line.startswith("extjac: warning")]
        assert len(lines) == 1 and lines[0].startswith("extjac: error: "), err
    for text in (out, err):
        assert not re.search(r"\b(nan|NaN|inf|Infinity)\b", text) or code == 2, text
    if out.strip().startswith("{"):
        doc = json.loads(out)
        assert all(math.isfinite(v) for v in _numbers(doc)), out
    left = {str(p.relative_to(folder)) for p in folder.rglob("*")} - allowed
    assert not left, f"files outside the requested outputs: {left}"


def _fuzz(argv: list[str], outputs: tuple[str, ...] = (), files: dict[str, bytes] | None = None) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name, data in (files or {}).items():
            (folder / name).write_bytes(data)
        code, out, err = _run(argv, folder)
        _check(code, out, err, folder, set(outputs) | set(files or {}))


def _flags(names: list[str], max_size: int) -> st.SearchStrategy[list[tuple[str, str]]]:
    return st.lists(st.tuples(st.sampled_from(names), number_text), min_size=1, max_size=max_size)


def _argv(command: list[str], flags: list[tuple[str, str]], short: dict[str, str] = SHORT_RUN) -> list[str]:
    argv = list(command)
    for flag, value in {**short, **dict(flags)}.items():
        argv += [f"{flag}={value}"]  # the = form: a value may start with "-"
    return argv + ["--json"]


@settings(max_examples=80, **SETTINGS)
@given(flags=_flags(SOLVE_FLAGS, 3), discrete=st.booleans())
def test_solve_numeric_flags(flags, discrete):
    _fuzz(_argv(["solve"] + (["--discrete"] if discrete else []), flags))


@settings(max_examples=30, **SETTINGS)
@given(flags=_flags(REPEAT_FLAGS, 2))
def test_repeat_numeric_flags(flags):
    _fuzz(_argv(["repeat", "--plot", "drift.png"], flags), outputs=("drift.png",))


@settings(max_examples=20, **SETTINGS)
@given(flags=_flags(FIT_FLAGS, 2), rule=st.sampled_from(["graded", "gauss", "sobol"]))
def test_fit_numeric_flags(flags, rule):
    flags = [(f, v) for f, v in flags if f != "--degree"] + [("--degree", v) for f, v in flags if f == "--degree"
                                                             and v in ("-1", "0", "1", "2", "nan", "1e999", "9" * 400)]
    _fuzz(_argv(["fit", "--rule", rule, "--out", "h.json"], flags, SHORT_FIT), outputs=("h.json",))


@settings(max_examples=40, **SETTINGS)
@given(values=st.one_of(st.lists(st.one_of(odd_number, plausible_number, plausible_number), min_size=0, max_size=9),
                        st.lists(plausible_number, min_size=6, max_size=7)),
       which=st.sampled_from(["--x0", "--target"]))
def test_configuration_values(values, which):
    """The values follow the option as separate words (negative ones included)."""
    other = ["--target", *map(str, pc.PROBLEM_1.target)] if which == "--x0" else []
    _fuzz(["solve", "--max-steps", "400", "--json", *other, which, *values])


# ------------------------------------------------------------------------ files
VALID_AUGMENTER = json.dumps(pc.eq28_augmenter().to_dict(), indent=1)
JSON_VALUES = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-(10**25), 10**25), st.floats(allow_nan=False),
              st.text(max_size=12), st.sampled_from(["x1^99999999999999999999999", "x9", "x1*x1", "1"])),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=8,
)


def _paths(doc: Any, prefix: tuple = ()) -> Iterator[tuple]:
    yield prefix
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc[:4]):
            yield from _paths(v, prefix + (i,))


AUGMENTER_PATHS = [p for p in _paths(json.loads(VALID_AUGMENTER)) if p]


def _replace(doc: Any, path: tuple, value: Any) -> Any:
    doc = json.loads(json.dumps(doc))
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return doc


@st.composite
def mutated_augmenter(draw: st.DrawFn) -> bytes:
    kind = draw(st.sampled_from(["value", "value", "value", "bytes", "truncate"]))
    if kind == "value":
        doc = _replace(json.loads(VALID_AUGMENTER), draw(st.sampled_from(AUGMENTER_PATHS)), draw(JSON_VALUES))
        return json.dumps(doc).encode()
    data = bytearray(VALID_AUGMENTER.encode())
    if kind == "truncate":
        return bytes(data[: draw(st.integers(0, len(data)))])
    for _ in range(draw(st.integers(1, 8))):
        data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
    return bytes(data)


@settings(max_examples=80, **SETTINGS)
@given(data=mutated_augmenter())
def test_mutated_augmenter_files(data):
    _fuzz(["solve", "--method", "h.json", "--max-steps", "400", "--json"], files={"h.json": data})


VALID_URDF = polycrank_urdf_path().read_text()
URDF_NUMBERS = list(re.finditer(r'"(-?[0-9.eE+-]+(?: -?[0-9.eE+-]+)*)"', VALID_URDF))
URDF_TAGS = list(re.finditer(r"<(joint|link|limit|axis|origin)\b[^>]*/?>", VALID_URDF))


@st.composite
def mutated_urdf(draw: st.DrawFn) -> bytes:
    kind = draw(st.sampled_from(["number", "drop", "duplicate", "bytes"]))
    text = VALID_URDF
    if kind == "number":
        match = draw(st.sampled_from(URDF_NUMBERS))
        words = [draw(number_text) for _ in match.group(1).split()]
        text = text[: match.start(1)] + " ".join(words) + text[match.end(1):]
    elif kind in ("drop", "duplicate"):
        match = draw(st.sampled_from(URDF_TAGS))
        kept = match.group(0) * (2 if kind == "duplicate" else 0)
        text = text[: match.start()] + kept + text[match.end():]
    else:
        data = bytearray(text.encode())
        for _ in range(draw(st.integers(1, 6))):
            data[draw(st.integers(0, len(data) - 1))] = draw(st.integers(0, 255))
        return bytes(data)
    return text.encode()


@settings(max_examples=60, **SETTINGS)
@given(data=mutated_urdf())
def test_mutated_urdf_files(data):
    _fuzz(["info", "--robot", "r.urdf", "--json"], files={"r.urdf": data})


# ------------------------------------------------------------------------ valid values stay valid
def _in(low: float, high: float, log: bool = False) -> st.SearchStrategy[str]:
    if log:
        return st.floats(math.log10(low), math.log10(high)).map(lambda e: f"{10.0 ** e:.6g}")
    return st.floats(low, high).map(lambda v: f"{v:.6g}")


#: Values inside each flag's documented range (and a run short enough for a test).
VALID_SOLVE_VALUES = {
    "--gamma": _in(0.05, 20.0, log=True),
    "--theta-max": _in(0.05, 20.0),
    "--rtol": _in(1e-12, 1e-2, log=True),
    "--tolerance": _in(1e-6, 10.0, log=True),
    "--max-steps": st.integers(1, 2000).map(str),
    "--cond-max": _in(1e3, 1e14, log=True),  # below ~8, the start itself counts as singular: exit 2
    "--damping": _in(1e-9, 10.0, log=True),
}


@settings(max_examples=30, **SETTINGS)
@given(flags=st.dictionaries(st.sampled_from(sorted(VALID_SOLVE_VALUES)), st.just(""), min_size=1, max_size=3)
       .flatmap(lambda chosen: st.fixed_dictionaries({f: VALID_SOLVE_VALUES[f] for f in chosen})))
def test_values_in_range_are_accepted(flags):
    """A value inside its documented range is never refused (exit 2): a run happens."""
    argv = ["solve", "--json", "--time-budget", "5"] + [f"{f}={v}" for f, v in flags.items()]
    with tempfile.TemporaryDirectory() as tmp:
        code, out, err = _run(argv, Path(tmp))
        _check(code, out, err, Path(tmp), set())
    assert code in (0, 3), (argv, err)
