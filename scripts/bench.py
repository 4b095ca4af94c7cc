"""Benchmarks: extjac against the IK libraries people use, in one run.

The same as ``extjac bench`` (see ``extjac bench --help`` and
:mod:`extjac.bench.run`); needs the ``bench`` extra::

    pip install '.[bench]'
    python scripts/bench.py [--problems 200] [--json bench.json]
"""

import sys

from extjac.cli import main

if __name__ == "__main__":
    raise SystemExit(main(["bench", *sys.argv[1:]]))
