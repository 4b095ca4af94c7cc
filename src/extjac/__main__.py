"""``python -m extjac``: the command line (:mod:`extjac.cli`)."""

from .cli.main import main

if __name__ == "__main__":
    raise SystemExit(main())
