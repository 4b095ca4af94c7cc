"""``python -m extjac``: the command line (:mod:`extjac.cli`)."""

from ._entry import main

if __name__ == "__main__":
    raise SystemExit(main())
