"""Bounded input reads, output-path checks and atomic writes (``extjac._io``)."""

from __future__ import annotations

import os
import stat
import subprocess
import sys

import pytest

from extjac._io import (
    check_output_path,
    check_output_paths,
    read_input_bytes,
    read_input_text,
    write_bytes_atomic,
    write_text_atomic,
)
from extjac.errors import InputFileError, OutputError


# ------------------------------------------------------------------------ reads
def test_a_regular_file_is_read_whole(tmp_path):
    f = tmp_path / "a.txt"
    f.write_bytes(b"x" * 1000)
    assert read_input_bytes(f, limit=1000) == b"x" * 1000
    assert read_input_text(f) == "x" * 1000


def test_a_file_over_the_limit_is_refused(tmp_path):
    f = tmp_path / "big.txt"
    f.write_bytes(b"x" * 1001)
    with pytest.raises(InputFileError, match="is larger than the limit of 1000 bytes"):
        read_input_bytes(f, limit=1000)


@pytest.mark.parametrize("make, fragment", [
    (lambda p: os.mkfifo(p), "is a FIFO (named pipe); expected a regular file"),
    (lambda p: os.symlink("/dev/zero", p), "is a character device; expected a regular file"),
    (lambda p: os.mkdir(p), "is a directory; expected a regular file"),
], ids=["fifo", "symlink to /dev/zero", "directory"])
def test_what_is_not_a_regular_file_is_refused_at_once(tmp_path, make, fragment):
    target = tmp_path / "in.json"
    make(target)
    with pytest.raises(InputFileError) as err:
        read_input_bytes(target)  # a FIFO would block, /dev/zero fill memory: neither is opened for reading
    assert str(err.value) == f"{target} {fragment}" and err.value.path == str(target)


def test_missing_and_non_utf8_files(tmp_path):
    with pytest.raises(InputFileError, match="gone.txt file not found"):
        read_input_bytes(tmp_path / "gone.txt")
    latin = tmp_path / "latin.txt"
    latin.write_bytes("café".encode("latin-1"))
    with pytest.raises(InputFileError, match=r"is not UTF-8 text \(byte 3\)"):
        read_input_text(latin)


# ------------------------------------------------------------------------ output paths
def test_a_new_file_in_an_existing_folder_is_fine(tmp_path):
    assert check_output_path(tmp_path / "new.png") == (tmp_path / "new.png").resolve()


@pytest.mark.parametrize("path, fragment", [
    ("", "--plot: the path is empty; give a file name"),
    ("/nonexistent-dir-of-extjac/p.png", "directory /nonexistent-dir-of-extjac does not exist"),
    ("/dev/null", "is in /dev, a kernel or device file system"),
    ("/proc/self/p.png", "is in /proc, a kernel or device file system"),
    ("/sys/p.png", "is in /sys, a kernel or device file system"),
], ids=["empty", "missing folder", "device", "proc", "sys"])
def test_outputs_that_cannot_be_files_are_refused(path, fragment):
    with pytest.raises(OutputError, match=fragment.replace("(", r"\(")):
        check_output_path(path, "--plot")


def test_folders_that_are_files_fifos_and_directories_are_refused(tmp_path):
    (tmp_path / "afile").write_text("x")
    with pytest.raises(OutputError, match="afile is not a directory"):
        check_output_path(tmp_path / "afile" / "p.png", "--plot")
    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(OutputError, match=r"is a FIFO \(named pipe\); outputs must be regular files"):
        check_output_path(tmp_path / "fifo", "--plot")
    with pytest.raises(OutputError, match="is a directory; outputs must be regular files"):
        check_output_path(tmp_path, "--plot")


def test_a_symlink_is_followed_and_named(tmp_path):
    target = tmp_path / "real.png"
    target.write_text("old")
    link = tmp_path / "link.png"
    link.symlink_to(target)
    assert check_output_path(link) == target.resolve()
    write_bytes_atomic(link, b"new")
    assert link.is_symlink() and target.read_bytes() == b"new"  # the file replaced, the link kept
    dangling = tmp_path / "dangling.png"
    dangling.symlink_to("/nonexistent-dir-of-extjac/x.png")
    with pytest.raises(OutputError, match=r"\(a symlink to /nonexistent-dir-of-extjac/x.png\): directory "
                                          "/nonexistent-dir-of-extjac does not exist"):
        check_output_path(dangling, "--plot")


def test_the_same_file_twice_is_refused_even_through_a_symlink(tmp_path):
    (tmp_path / "link.png").symlink_to(tmp_path / "p.png")
    with pytest.raises(OutputError, match="--plot and --animate are the same file"):
        check_output_paths({"--plot": tmp_path / "p.png", "--animate": tmp_path / "link.png", "--json": None})


def test_the_commands_own_redirected_stdout_is_refused(tmp_path):
    """``extjac solve --plot /dev/stdout > out.txt`` would otherwise replace out.txt."""
    out = tmp_path / "out.txt"
    code = ("from extjac._io import check_output_path\n"
            "try:\n    check_output_path('/dev/stdout', '--plot')\n"
            "except Exception as exc:\n    import sys; print(exc, file=sys.stderr)")
    with out.open("w") as fh:
        done = subprocess.run([sys.executable, "-c", code], stdout=fh, stderr=subprocess.PIPE, text=True,
                              timeout=120)
    assert "is this command's own standard input, output or error" in done.stderr


# ------------------------------------------------------------------------ atomic writes
def test_atomic_writes_follow_the_umask_and_leave_no_temporary_file(tmp_path):
    mask = os.umask(0o027)
    try:
        path = write_text_atomic(tmp_path / "a.json", "{}\n")
    finally:
        os.umask(mask)
    assert path.read_text() == "{}\n" and stat.S_IMODE(path.stat().st_mode) == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_an_atomic_write_onto_a_device_is_refused():
    with pytest.raises(OutputError, match="is in /dev"):
        write_bytes_atomic("/dev/null", b"x")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
