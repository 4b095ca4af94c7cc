"""The ``extjac`` command's entry point: a Ctrl-C while extjac and its command line load is
one line and exit 130; the entry point itself loads nothing heavy before its guard."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

import _extjac_entry as _entry
from extjac.cli.codes import EXIT_INTERRUPTED

INTERRUPTED_IMPORT = textwrap.dedent("""
    import os, signal, sys, time

    HOW = sys.argv[2]

    class Interrupt:  # a Ctrl-C just as numpy starts to load
        def find_spec(self, name, path=None, target=None):
            if name != "numpy":
                return None
            if HOW == "broken":  # no Ctrl-C: an installation without numpy
                raise ImportError("no numpy here")
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(5)
            except KeyboardInterrupt:
                if HOW == "converted":  # as numpy's own loading turns it into an ImportError
                    raise ImportError("PyCapsule_Import could not import module datetime") from None
                raise
            raise AssertionError("the signal never came")

    sys.meta_path.insert(0, Interrupt())
    from _extjac_entry import main
    sys.exit(main(["fit", "--out", sys.argv[1]]))
""")


def _interrupted(out, how):
    return subprocess.run([sys.executable, "-c", INTERRUPTED_IMPORT, str(out), how], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize("how", ["plain", "converted"])
def test_a_ctrl_c_while_loading_is_one_line_and_exit_130(tmp_path, how):
    out = tmp_path / "h.json"
    done = _interrupted(out, how)
    assert done.returncode == 130 == EXIT_INTERRUPTED == _entry.EXIT_INTERRUPTED, done.stderr
    assert done.stderr == "extjac: interrupted while starting; nothing was done\n" and done.stdout == ""
    assert not out.exists()


def test_an_import_error_without_a_ctrl_c_is_not_called_an_interruption(tmp_path):
    done = _interrupted(tmp_path / "h.json", "broken")
    assert done.returncode == 1 and "ImportError: no numpy here" in done.stderr
    assert "interrupted" not in done.stderr


def test_the_console_script_is_the_entry_point():
    from importlib.metadata import entry_points

    (script,) = [e for e in entry_points(group="console_scripts") if e.name == "extjac"]
    assert script.value == "_extjac_entry:main"


def test_the_entry_point_loads_nothing_before_its_guard():
    """Importing the console script's module loads neither extjac nor numpy: both load
    inside the guard."""
    probe = ("import sys, _extjac_entry; "
             "print(sorted(m for m in ('extjac', 'numpy', 'scipy', 'pinocchio') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, check=True)
    assert done.stdout.strip() == "[]"


def test_the_package_names_what_a_user_needs_and_nothing_lazy():
    """``import extjac`` is the short explicit list: every name of ``__all__`` is bound
    once the import returns, and a function keeps its name beside its module."""
    probe = ("import extjac, types; from extjac import *; "
             "print(all(n in vars(extjac) for n in extjac.__all__), callable(extjac.regulate), "
             "isinstance(extjac.regulation, types.ModuleType), extjac.solve is solve, len(extjac.__all__))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, check=True)
    flags, count = done.stdout.split()[:-1], int(done.stdout.split()[-1])
    assert flags == ["True", "True", "True", "True"] and count <= 30


def test_no_module_of_the_package_is_named_like_a_public_name():
    """Importing such a module would bind it to the package in place of the name
    (``extjac.regulate`` the module instead of the function)."""
    import pkgutil

    import extjac

    modules = {m.name for m in pkgutil.iter_modules(extjac.__path__)}
    assert not modules & set(extjac.__all__), sorted(modules & set(extjac.__all__))


def test_the_entry_point_runs_the_command_line(capsys):
    assert _entry.main(["info"]) == 0
    assert "polycrank" in capsys.readouterr().out.lower()


def test_python_dash_m_extjac_runs_the_command_line():
    done = subprocess.run([sys.executable, "-m", "extjac", "solve", "--gamma", "x"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "Traceback" not in done.stderr


EACH_MODULE_ALONE = textwrap.dedent("""
    import importlib, pkgutil, sys
    import extjac

    names = sorted(m.name for m in pkgutil.walk_packages(extjac.__path__, "extjac.")
                   if not m.name.endswith("_meshcat_server"))
    failed = []
    for name in names:
        for loaded in [k for k in sys.modules if k.split(".")[0] == "extjac" and k != "extjac._core"]:
            del sys.modules[loaded]
        try:
            importlib.import_module(name)
        except Exception as exc:  # report them all
            failed.append(f"{name}: {type(exc).__name__}: {exc}")
    print(len(names))
    print("\\n".join(failed))
""")


def test_every_module_imports_on_its_own():
    """Each module imported first, in a process where nothing of extjac is loaded yet (a
    Dask worker unpickling a job starts from the job's module): no import cycle that
    only the package's old eager imports hid."""
    done = subprocess.run([sys.executable, "-c", EACH_MODULE_ALONE], capture_output=True, text=True, timeout=600,
                          check=True)
    count, *failed = done.stdout.strip().splitlines()
    assert int(count) > 90 and failed == [], failed
