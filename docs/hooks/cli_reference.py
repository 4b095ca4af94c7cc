"""MkDocs hook: the command-line reference, generated from the ``extjac`` parser.

The page ``cli.md`` holds the marker ``<!-- cli-reference -->``; at build time this
hook replaces it with one section a subcommand, each the summary line the top-level
help shows and the subcommand's own ``--help``, read from
:func:`extjac.cli.main.get_parser`. Nothing is copied by hand, so the page cannot
drift from the parser.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

MARKER = "<!-- cli-reference -->"
#: The width the help texts are wrapped at (argparse reads it from COLUMNS).
WIDTH = 100


def _subcommands(parser: argparse.ArgumentParser) -> list[tuple[str, str, argparse.ArgumentParser]]:
    """(name, summary, parser) of every subcommand, in the order ``extjac --help`` lists them."""
    for action in parser._actions:  # argparse keeps its subparsers only there
        if isinstance(action, argparse._SubParsersAction):
            summaries = {choice.dest: choice.help or "" for choice in action._choices_actions}
            return [(name, summaries.get(name, ""), sub) for name, sub in action.choices.items()]
    raise RuntimeError("the extjac parser has no subcommands")


def _help(parser: argparse.ArgumentParser) -> str:
    """The parser's ``--help`` text, wrapped at :data:`WIDTH` columns."""
    previous = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = str(WIDTH)
    try:
        return parser.format_help().rstrip()
    finally:
        if previous is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = previous


def cli_reference() -> str:
    """The reference as Markdown: the top-level help, then a section a subcommand."""
    try:
        from extjac.cli.main import get_parser
    except ImportError:  # a checkout that is not installed: the package beside the docs
        sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))
        from extjac.cli.main import get_parser

    parser = get_parser()
    parts = ["## extjac", "", "```text", _help(parser), "```", ""]
    for name, summary, sub in _subcommands(parser):
        parts += [f"## extjac {name}", "", f"{summary[:1].upper()}{summary[1:]}.", "", "```text", _help(sub), "```", ""]
    return "\n".join(parts)


def on_page_markdown(markdown: str, page: Any, config: Any, files: Any) -> str:
    """Replace the marker of the CLI page with the generated reference."""
    if MARKER not in markdown:
        return markdown
    return markdown.replace(MARKER, cli_reference())
