"""Self-contained report pages: HTML tables, PNG figures embedded as data, and the
animation pages beside them linked and framed (opened from their folder, no server)."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path

__all__ = ["PAGE_STYLE", "animation_frame", "embedded_png", "html_table", "page"]

#: The pages' style sheet.
PAGE_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1250px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f2f2f2; }
td.name, th.name { text-align: left; }
img { max-width: 100%; border: 1px solid #ddd; }
iframe { width: 100%; height: 520px; border: 1px solid #ddd; }
.note { color: #555; font-size: 0.9em; }
"""


def page(title: str, body: Sequence[str]) -> bytes:
    """A whole HTML page (UTF-8) of ``body``'s parts under an ``<h1>`` of ``title``."""
    head = (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{PAGE_STYLE}</style></head><body><h1>{html.escape(title)}</h1>")
    return "\n".join([head, *body, "</body></html>"]).encode("utf-8")


def html_table(head: Sequence[str], rows: Sequence[Sequence[str]], names: int = 1) -> str:
    """An HTML table of text cells (written as given: escape names first); the first
    ``names`` columns left-aligned."""
    def cells(row: Sequence[str], tag: str) -> str:
        return "".join(f"<{tag}{' class=name' if i < names else ''}>{c}</{tag}>" for i, c in enumerate(row))

    body = "".join(f"<tr>{cells(r, 'td')}</tr>" for r in rows)
    return f"<table><tr>{cells(head, 'th')}</tr>{body}</table>"


def embedded_png(path: str | Path, alt: str) -> str:
    """An ``<img>`` holding the PNG at ``path`` as data (the page needs no other file)."""
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f"<p><img alt='{html.escape(alt)}' src='data:image/png;base64,{data}'></p>"


def animation_frame(name: str, title: str) -> str:
    """A link to the animation page ``name`` beside the report, and the page in a frame."""
    n, t = html.escape(name), html.escape(title)
    return f"<h3>{t}: <a href='{n}'>{n}</a></h3><iframe src='{n}' title='{t}' loading='lazy'></iframe>"
