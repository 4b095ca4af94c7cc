"""The page of ``extjac reproduce``: ``index.html``, every result on one page.

Table 1 beside the paper's, Eq. 28 beside the printed coefficients, the page
closeness, E(h) of each design, the repeatability experiment, the figures (embedded
in the page as PNG data, so it opens from the folder or alone, without a server) and
the animation pages (linked, and shown in frames when they sit beside it).
"""

from __future__ import annotations

import base64
import html
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .._io import write_bytes_atomic

__all__ = ["REPORT_PAGE", "write_report_page"]

#: The page's file name in the output folder.
REPORT_PAGE = "index.html"

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1250px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f2f2f2; }
td.name, th.name { text-align: left; }
img { max-width: 100%; border: 1px solid #ddd; }
iframe { width: 100%; height: 520px; border: 1px solid #ddd; }
.note { color: #555; font-size: 0.9em; }
"""


def write_report_page(results: Mapping[str, Any], out: Path) -> Path:
    """Write ``out / index.html`` from :func:`~extjac.paper.experiments.reproduce`'s
    results and the figures in ``out`` (atomically); the path written."""
    parts = [
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>extjac reproduce</title>"
        f"<style>{_STYLE}</style></head><body>",
        "<h1>extjac reproduce: Karpińska, Tchoń and Janiak (2012) on POLYCRANK</h1>",
        _table1(results["table1"]),
        _eq28(results["eq28"]),
        _closeness(results["delta_omega_norm"]),
        _errors(results["approximation_error"]),
        _repeatability(results["repeatability"]),
        _figures(out, results["files"]),
        _animations(results["files"]),
        f"<p class='note'>Total wall time {results['wall_time']:.1f} s; every number is in results.json.</p>",
        "</body></html>",
    ]
    return write_bytes_atomic(out / REPORT_PAGE, "\n".join(parts).encode("utf-8"))


def _table(head: list[str], rows: list[list[str]], names: int = 1) -> str:
    """An HTML table; the first ``names`` columns left-aligned."""
    def cells(row: list[str], tag: str) -> str:
        return "".join(f"<{tag}{' class=name' if i < names else ''}>{c}</{tag}>" for i, c in enumerate(row))

    body = "".join(f"<tr>{cells(r, 'td')}</tr>" for r in rows)
    return f"<table><tr>{cells(head, 'th')}</tr>{body}</table>"


def _table1(table: Mapping[str, Any]) -> str:
    algorithms = list(next(iter(table.values())))  # the columns in the order the experiments ran them
    head = ["Problem"] + [f"{a}: extjac / paper / diff" for a in algorithms]
    rows = [[f"Problem {name}"] + [
        f"{row[a]['velocity_norm']:.6f} / {row[a]['paper']:.6f} / {100 * row[a]['relative_difference']:+.3f} %"
        for a in algorithms] for name, row in table.items()]
    return ("<h2>Table 1: velocity norms ∫‖dx/dθ‖² dθ over [0, 10] (γ = 1)</h2>" + _table(head, rows)
            + "<p class='note'>The paper's non-optimal map was random and unpublished: only its order of magnitude "
              "compares.</p>")


def _eq28(eq28: Mapping[str, Any]) -> str:
    rows = [[html.escape(name), f"{c['fitted']:.6f}", f"{c['printed']:.6f}",
             "" if c["relative_difference"] is None else f"{c['relative_difference']:.2e}"]
            for name, c in eq28.items() if not (c["relative_difference"] is None and abs(c["fitted"]) < 1e-9)]
    return ("<h2>Eq. 28: the variational fit over D against the printed coefficients</h2>"
            + _table(["monomial", "fitted", "printed", "relative difference"], rows)
            + "<p class='note'>Monomials absent from Eq. 28 come out below 1e-9 and are not listed.</p>")


def _closeness(delta: Mapping[str, Any]) -> str:
    rows = [[f"Problem {name}", f"{d['geometric']:.6f}", f"{d['paper']:.6f}"] for name, d in delta.items()]
    return ("<h2>Page closeness ‖ω(x(10)) − ω(x0)‖ along the geometric trajectory</h2>"
            + _table(["", "extjac", "paper"], rows))


def _errors(errors: Mapping[str, Any]) -> str:
    rows = [[html.escape(design), f"{e['over_D']['error']:.6g} ({e['over_D']['relative_error']:.4g})",
             f"{e['over_middle_of_D']['error']:.6g} ({e['over_middle_of_D']['relative_error']:.4g})"]
            for design, e in errors.items()]
    return ("<h2>Approximation error E(h) = ∫‖Dh − ω‖² (relative to ∫‖ω‖²)</h2>"
            + _table(["design", "over D", "over the middle half of D"], rows))


def _repeatability(rep: Mapping[str, Any]) -> str:
    cycles = max(len(r["drift"]) for r in rep.values())
    rows = [[html.escape(label)] + [f"{d:.2e}" for d in r["drift"]] + [f"{r['velocity_norm']:.6f}"]
            for label, r in rep.items()]
    head = ["method"] + [f"after loop {k} (rad)" for k in range(1, cycles + 1)] + ["velocity norm"]
    return "<h2>Repeatability: ‖x − x0‖ after each loop of a 5 cm circle</h2>" + _table(head, rows)


def _figures(out: Path, files: Mapping[str, str]) -> str:
    parts = ["<h2>Figures</h2>"]
    for key, path in files.items():
        if key.startswith("figure_") and Path(path).is_file():
            data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
            alt = html.escape(key.removeprefix("figure_").replace("_", " "))
            parts.append(f"<p><img alt='{alt}' src='data:image/png;base64,{data}'></p>")
    return "\n".join(parts)


def _animations(files: Mapping[str, str]) -> str:
    pages = [(key, Path(path).name) for key, path in files.items() if key.startswith("animation_")]
    if not pages:
        return ""
    parts = ["<h2>Animations</h2>"]
    for key, name in pages:
        title = html.escape(key.removeprefix("animation_").replace("_", " "))
        parts.append(f"<h3>{title}: <a href='{html.escape(name)}'>{html.escape(name)}</a></h3>"
                     f"<iframe src='{html.escape(name)}' title='{title}' loading='lazy'></iframe>")
    return "\n".join(parts)
