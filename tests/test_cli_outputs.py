"""The command line's output files: :class:`~extjac.cli.outputs.Outputs` on an interruption.

The checks before any work (``check_output_files``, ``check_output_directory``) are
cases of the bad-input corpus (``tests/corpus_cli.py``).
"""

from __future__ import annotations

import os
import signal

import pytest

from extjac.cli.main import Terminated
from extjac.cli.outputs import Outputs
from extjac.errors import Interrupted


@pytest.mark.parametrize("interruption", [KeyboardInterrupt(), Terminated(signal.SIGTERM)],
                         ids=["ctrl-c", "sigterm"])
def test_outputs_name_what_was_written_on_an_interruption(interruption):
    outputs = Outputs("extjac repeat", "p.png", None, "a.html")
    with pytest.raises(Interrupted) as err, outputs.interruptible():
        outputs.wrote("p.png")
        raise interruption
    assert str(err.value) == ("interrupted during extjac repeat; written: p.png; "
                              "not written (earlier versions untouched): a.html")


def test_a_file_replaced_before_it_was_recorded_counts_as_written(tmp_path):
    """An interruption between a writer's rename and ``wrote()`` still names the file."""
    fresh, old = tmp_path / "fresh.png", tmp_path / "old.html"
    old.write_text("from an earlier run")
    os.utime(old, ns=(0, 0))
    outputs = Outputs("extjac solve", str(fresh), str(old))
    with pytest.raises(Interrupted) as err, outputs.interruptible():
        fresh.write_bytes(b"png")  # written, not yet recorded
        raise KeyboardInterrupt
    assert err.value.written == [str(fresh)] and err.value.not_written == [str(old)]
