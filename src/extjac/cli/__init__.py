"""The ``extjac`` command line: :func:`main` (exit codes), one module per subcommand,
and the shared options that turn arguments into the library's typed values."""

from .main import get_parser, main

__all__ = ["get_parser", "main"]
