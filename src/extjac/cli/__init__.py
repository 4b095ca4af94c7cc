"""The ``extjac`` command line: :func:`main` (exit codes), one module per subcommand, the shared
options (options), the text-to-value converters (values) and the output files (outputs)."""

from .main import get_parser, main

__all__ = ["get_parser", "main"]
