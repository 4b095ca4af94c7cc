"""The backend choice and the fallback to the Python implementation.

* Builds: a wheel built where no C++ compiler is found, or only one without C++17,
  holds the Python package and the POLYCRANK description but no ``extjac._core``,
  and the build log says why (CMakeLists.txt's WARNING).
* At run time: without the core (its import refused by a ``sys.meta_path`` finder in
  a subprocess), extjac warns once and gives the core's results; ``EXTJAC_BACKEND``
  and :func:`extjac.backend.use` select, insist or refuse as documented; a core built
  for another Pinocchio is refused.
"""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import textwrap
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest

import extjac
from extjac import backend
from extjac.errors import BackendError, ExtjacWarning
from extjac.methods import make_inverse
from extjac.paper import polycrank as pc
from extjac.solver import SolveOptions, solve

REPO = Path(__file__).resolve().parents[1]

# Refuses ``import extjac._core`` as an installation without the core would: run first
# in the subprocesses (before extjac is imported).
REFUSE_CORE = textwrap.dedent("""
    import importlib.abc, sys

    class _RefuseCore(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "extjac._core":
                raise ModuleNotFoundError("No module named 'extjac._core'", name=name)
            return None

    sys.meta_path.insert(0, _RefuseCore())
""")

# Problem 1 solved with the pseudo-inverse; prints the trajectory and the warnings as JSON.
SOLVE_PROBLEM_1 = textwrap.dedent("""
    import json, warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        import extjac
        from extjac.errors import ExtjacWarning
        from extjac.methods import make_inverse
        from extjac.paper import polycrank as pc
        from extjac.solver import SolveOptions, solve

        task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
        p = pc.PROBLEM_1
        trajectory = solve(task, make_inverse("pinv", task), p.x0, p.target, SolveOptions(n_samples=201))
    print(json.dumps({
        "file": extjac.__file__,
        "active": extjac.backend.active(),
        "status": str(trajectory.status),
        "theta": trajectory.theta.tolist(),
        "x": trajectory.x.tolist(),
        "warnings": [str(w.message) for w in caught if issubclass(w.category, ExtjacWarning)],
    }))
""")

# The first words of the warning and errors that say the core is missing.
MISSING_CORE = "extjac was installed without its compiled core"


def _env(**values: str | None) -> dict[str, str]:
    """This process's environment with ``values`` set (None: removed)."""
    env = dict(os.environ)
    for key, value in values.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    return env


def _python(code: str, backend_env: str | None, *args: str) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter with EXTJAC_BACKEND=``backend_env`` (None: unset)."""
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=120,
                          env=_env(EXTJAC_BACKEND=backend_env), cwd=REPO)


def _solve_without_core(backend_env: str | None) -> dict:
    """Problem 1 in a subprocess where the core cannot be imported."""
    run = _python(REFUSE_CORE + SOLVE_PROBLEM_1, backend_env)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["file"] == extjac.__file__  # the extjac under test, not another installation
    return result


def _cli_without_core(backend_env: str | None, *argv: str) -> subprocess.CompletedProcess[str]:
    """``python -m extjac ARGV`` in a subprocess where the core cannot be imported."""
    run_cli = "import runpy, sys\nsys.argv[0] = 'extjac'\nrunpy.run_module('extjac', run_name='__main__')\n"
    return _python(REFUSE_CORE + run_cli, backend_env, *argv)


@pytest.fixture(scope="module")
def problem1_core(polycrank_task):
    """Problem 1 with the core (skipped where this installation has none)."""
    if not backend.available():
        pytest.skip(f"no compiled core to compare with: {backend.unavailable_reason()}")
    p = pc.PROBLEM_1
    with backend.use("core"):
        return solve(polycrank_task, make_inverse("pinv", polycrank_task), p.x0, p.target, SolveOptions(n_samples=201))


@pytest.fixture
def fresh_backend(monkeypatch):
    """extjac.backend as just imported (nothing loaded, warned or read); restored after."""
    for name, value in (("_loaded", None), ("_reason", None), ("_tried", False), ("_selected", None),
                        ("_warned", False), ("_env", None)):
        monkeypatch.setattr(backend, name, value)
    monkeypatch.delenv("EXTJAC_BACKEND", raising=False)
    return monkeypatch


# --- the runtime fallback ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def problem1_without_core():
    """Problem 1 solved where the core cannot be imported, EXTJAC_BACKEND unset."""
    return _solve_without_core(None)


def test_without_core_warns_once(problem1_without_core):
    result = problem1_without_core
    assert result["active"] == "python"
    assert len(result["warnings"]) == 1, result["warnings"]
    assert result["warnings"][0].startswith(MISSING_CORE)
    assert "EXTJAC_BACKEND=python" in result["warnings"][0]  # says how to silence it
    assert result["status"] == "completed"


def test_without_core_matches_the_core(problem1_without_core, problem1_core):
    result = problem1_without_core
    assert result["status"] == str(problem1_core.status)
    # an ODE integrated at rtol 1e-10 by both: round-off differs, the steps may too
    np.testing.assert_allclose(result["theta"], problem1_core.theta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(result["x"], problem1_core.x, rtol=0, atol=1e-9)


def test_python_backend_without_core_is_silent():
    result = _solve_without_core("python")
    assert result["active"] == "python"
    assert result["warnings"] == []
    assert result["status"] == "completed"


def test_core_backend_without_core_raises():
    code = REFUSE_CORE + textwrap.dedent("""
        import extjac
        from extjac.errors import BackendError
        from extjac.methods import make_inverse
        from extjac.paper import polycrank as pc
        from extjac.solver import SolveOptions, solve

        task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), "tool", "zxz")
        try:
            solve(task, make_inverse("pinv", task), pc.PROBLEM_1.x0, pc.PROBLEM_1.target)
        except BackendError as exc:
            print(exc)
        else:
            raise SystemExit("no BackendError")
    """)
    run = _python(code, "core")
    assert run.returncode == 0, run.stderr
    assert "the compiled core was asked for but is unavailable" in run.stdout
    assert MISSING_CORE in run.stdout


def test_cli_core_backend_without_core_is_one_line():
    run = _cli_without_core("core", "solve", "--problem", "1", "--method", "pinv")
    assert run.returncode == 2, run.stderr
    assert run.stdout == ""
    lines = run.stderr.splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith("extjac: error: the compiled core was asked for but is unavailable")
    assert MISSING_CORE in lines[0]


def test_cli_without_core_warns_once_and_solves():
    run = _cli_without_core(None, "solve", "--problem", "1", "--method", "pinv", "--json")
    assert run.returncode == 0, run.stderr
    warnings_lines = [line for line in run.stderr.splitlines() if line.startswith("extjac: warning:")]
    assert len(warnings_lines) == 1, run.stderr
    assert MISSING_CORE in warnings_lines[0]
    assert json.loads(run.stdout)["status"] == "completed"


def test_cli_unknown_backend_is_one_line_naming_the_valid_ones():
    run = _python("import runpy; runpy.run_module('extjac', run_name='__main__')", "bogus", "solve")
    assert run.returncode == 2, run.stderr
    lines = run.stderr.splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith("extjac: error: EXTJAC_BACKEND='bogus' is not a backend")
    assert "valid: core, python" in lines[0]


def test_unknown_backend_in_the_environment_raises(fresh_backend):
    fresh_backend.setenv("EXTJAC_BACKEND", "nonsense")
    with pytest.raises(BackendError, match=r"EXTJAC_BACKEND='nonsense' is not a backend; valid: core, python"):
        backend.active()


def test_core_for_another_pinocchio_is_refused(fresh_backend):
    """The version check of _load: a core whose PINOCCHIO_VERSION is not the installed one."""
    core = pytest.importorskip("extjac._core")
    import pinocchio

    fresh_backend.setattr(core, "PINOCCHIO_VERSION", "0.0.1")
    assert not backend.available()
    reason = backend.unavailable_reason()
    assert reason == (f"the compiled core was built against Pinocchio 0.0.1 but {pinocchio.__version__} "
                      "is installed; reinstall extjac")
    with pytest.raises(BackendError, match="the compiled core is unavailable: .* Pinocchio 0.0.1"), backend.use("core"):
        pass
    fresh_backend.setenv("EXTJAC_BACKEND", "core")
    with pytest.raises(BackendError, match="asked for but is unavailable: .* Pinocchio 0.0.1"):
        backend.core()
    fresh_backend.setattr(backend, "_env", None)
    fresh_backend.delenv("EXTJAC_BACKEND")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert backend.active() == "python"
        assert backend.active() == "python"
    assert [str(w.message) for w in caught if w.category is ExtjacWarning] == [
        f"{reason}: running the Python implementation (slower, same results); "
        "set EXTJAC_BACKEND=python to silence this"
    ]


def test_core_for_this_pinocchio_is_taken(fresh_backend):
    core = pytest.importorskip("extjac._core")
    import pinocchio

    fresh_backend.setattr(core, "PINOCCHIO_VERSION", pinocchio.__version__)
    assert backend.available()
    assert backend.unavailable_reason() is None
    assert backend.active() == "core"


# --- use() --------------------------------------------------------------------------------------


def test_use_switches_objects_made_before(polycrank_task, problem1_core):
    inverse = make_inverse("pinv", polycrank_task)
    p = pc.PROBLEM_1
    with backend.use("python"):
        assert backend.active() == "python"
        assert polycrank_task.core_task() is None
        assert inverse.core_inverse() is None
        with backend.use("core"):  # nested: the inner one wins, then the outer one is back
            assert backend.active() == "core"
            assert polycrank_task.core_task() is not None
            assert inverse.core_inverse() is not None
        assert polycrank_task.core_task() is None
        python = solve(polycrank_task, inverse, p.x0, p.target, SolveOptions(n_samples=201))
    with backend.use("core"):
        assert polycrank_task.core_task() is not None
        core = solve(polycrank_task, inverse, p.x0, p.target, SolveOptions(n_samples=201))
    np.testing.assert_array_equal(core.x, problem1_core.x)  # the core is deterministic
    np.testing.assert_allclose(python.x, core.x, rtol=0, atol=1e-9)


def test_use_restores_after_an_error():
    before = backend.active()
    with pytest.raises(RuntimeError), backend.use("python"):
        raise RuntimeError
    assert backend.active() == before


@pytest.mark.parametrize("name", ["bogus", "Core", ""])
def test_use_unknown_backend_raises(name):
    before = backend.active()
    with pytest.raises(BackendError, match=rf"unknown backend {name!r}; valid: core, python"), backend.use(name):
        pass
    assert backend.active() == before


# --- builds without a (C++17) compiler ---------------------------------------------------------

needs_build_tools = pytest.mark.skipif(
    importlib.util.find_spec("scikit_build_core") is None or importlib.util.find_spec("cmake") is None,
    reason="building a wheel needs scikit-build-core and cmake (the test extra)",
)

# A C++ compiler without C++17: g++ (or c++) that refuses -std=c++17 and later.
OLD_CXX = """#!/bin/sh
for arg in "$@"; do
  case "$arg" in
    -std=c++17|-std=gnu++17|-std=c++1z|-std=gnu++1z|-std=c++2*|-std=gnu++2*)
      echo "old-c++: error: unrecognized command-line option '$arg'" >&2; exit 1;;
  esac
done
exec {cxx} "$@"
"""


def _source_copy(destination: Path) -> Path:
    """The repository's files (tracked, and new ones not ignored) copied to ``destination``,
    so that the build leaves no directory in the checkout."""
    files = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                           capture_output=True, text=True, check=True).stdout.split("\0")
    for name in filter(None, files):
        source = REPO / name
        if source.is_file():
            (destination / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, destination / name)
    return destination


def _build_wheel(tmp_path: Path, **compilers: str) -> tuple[int, str, Path | None]:
    """``pip wheel`` of a copy of the repository with the compilers named by ``CXX``, ``CC``.

    Returns:
        The exit code, the build log, and the wheel (None if none was written).
    """
    if not (REPO / ".git").exists():
        pytest.skip("needs the git checkout (the files to build are those git knows)")
    source = _source_copy(tmp_path / "src")
    out = tmp_path / "wheels"
    # -v: pip shows CMake's output (the warning) only when asked; --no-index: nothing from the network
    command = [sys.executable, "-m", "pip", "wheel", "-v", "--no-index", "--no-deps", "--no-build-isolation",
               "-w", str(out), str(source)]
    run = subprocess.run(command, capture_output=True, text=True, timeout=300, env=_env(**compilers))
    wheels = sorted(out.glob("extjac-*.whl"))
    return run.returncode, run.stdout + run.stderr, wheels[0] if wheels else None


def _check_wheel_without_core(wheel: Path) -> None:
    """The Python package, the console script's entry, the POLYCRANK description, no compiled core."""
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "extjac/descriptions/polycrank_description/urdf/polycrank.urdf" in names
    sources = {path.relative_to(REPO / "src").as_posix() for path in (REPO / "src" / "extjac").rglob("*.py")}
    assert {"extjac/__init__.py", "extjac/backend.py", "extjac/cli/main.py"} <= sources
    assert sources <= names, sorted(sources - names)
    assert "_extjac_entry/__init__.py" in names  # the console script's guard, beside the package
    assert not [name for name in names if name.startswith("extjac/_core")]


@needs_build_tools
def test_wheel_without_a_compiler(tmp_path):
    code, log, wheel = _build_wheel(tmp_path, CXX="/nonexistent/c++", CC="/nonexistent/cc")
    assert code == 0, log
    assert "Looking for a CXX compiler - NOTFOUND" in log
    assert "extjac: no C++ compiler found; installing without the compiled core" in " ".join(log.split())
    assert wheel is not None, log
    _check_wheel_without_core(wheel)
    _check_installed_wheel(wheel, tmp_path / "site")


@needs_build_tools
def test_wheel_with_a_compiler_without_cxx17(tmp_path):
    cxx = shutil.which("g++") or shutil.which("c++")
    if cxx is None:
        pytest.skip("no g++ or c++ to make a pre-C++17 compiler of")
    old = tmp_path / "old-c++"
    old.write_text(OLD_CXX.format(cxx=cxx))
    old.chmod(0o755)
    code, log, wheel = _build_wheel(tmp_path, CXX=str(old), CC="/nonexistent/cc")
    assert code == 0, log
    assert "Performing Test EXTJAC_HAVE_CXX17 - Failed" in log
    assert f"extjac: {old} does not compile C++17; installing without the compiled core" in " ".join(log.split())
    assert wheel is not None, log
    _check_wheel_without_core(wheel)


def _check_installed_wheel(wheel: Path, site: Path) -> None:
    """The wheel, unpacked, imports (ahead of any extjac installed here), finds its
    POLYCRANK description and solves with the Python implementation after one warning."""
    zipfile.ZipFile(wheel).extractall(site)
    # A finder ahead of the others (an editable install's included) so that extjac comes from the wheel.
    only_the_wheel = textwrap.dedent(f"""
        import importlib.abc, importlib.machinery, sys

        class _FromWheel(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name == "extjac":
                    return importlib.machinery.PathFinder.find_spec(name, [{str(site)!r}])
                if not name.startswith("extjac."):
                    return None
                spec = importlib.machinery.PathFinder.find_spec(name, path)
                if spec is None:  # not in the wheel: not from elsewhere either
                    raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
                return spec

        sys.meta_path.insert(0, _FromWheel())
    """)
    run = _python(only_the_wheel + SOLVE_PROBLEM_1, None)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert Path(result["file"]).is_relative_to(site)
    assert result["status"] == "completed"
    assert result["active"] == "python"
    assert len(result["warnings"]) == 1 and result["warnings"][0].startswith(MISSING_CORE), result["warnings"]


def test_the_core_is_built_where_it_is_required():
    """CI sets EXTJAC_REQUIRE_CORE=1: a core that silently failed to build would turn
    every comparison with the reference into a skip, so there it is a failure."""
    if os.environ.get("EXTJAC_REQUIRE_CORE") != "1":
        pytest.skip("EXTJAC_REQUIRE_CORE is not set")
    assert backend.available(), backend.unavailable_reason()
