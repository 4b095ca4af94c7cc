"""The page of ``extjac reproduce``: ``index.html``, every result on one page.

Table 1 beside the paper's, Eq. 28 beside the printed coefficients, the page
closeness, E(h) of each design, the repeatability experiment, the figures (embedded
in the page as PNG data, so it opens from the folder or alone, without a server) and
the animation pages (linked, and shown in frames when they sit beside it).
"""

from __future__ import annotations

import html
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .._io import write_bytes_atomic
from ..viz.page import animation_frame, embedded_png, html_table, page

__all__ = ["REPORT_PAGE", "write_report_page"]

#: The page's file name in the output folder.
REPORT_PAGE = "index.html"

def write_report_page(results: Mapping[str, Any], out: Path) -> Path:
    """Write ``out / index.html`` from :func:`~extjac.paper.experiments.reproduce`'s
    results and the figures in ``out`` (atomically); the path written."""
    parts = [
        _table1(results["table1"]),
        _eq28(results["eq28"]),
        _closeness(results["delta_omega_norm"]),
        _errors(results["approximation_error"]),
        _repeatability(results["repeatability"]),
        _figures(out, results["files"]),
        _animations(results["files"]),
        f"<p class='note'>Total wall time {results['wall_time']:.1f} s; every number is in results.json.</p>",
    ]
    title = "extjac reproduce: Karpińska, Tchoń and Janiak (2012) on POLYCRANK"
    return write_bytes_atomic(out / REPORT_PAGE, page(title, parts))


def _table1(table: Mapping[str, Any]) -> str:
    algorithms = list(next(iter(table.values())))  # the columns in the order the experiments ran them
    head = ["Problem"] + [f"{a}: extjac / paper / diff" for a in algorithms]
    rows = [[f"Problem {name}"] + [
        f"{row[a]['velocity_norm']:.6f} / {row[a]['paper']:.6f} / {100 * row[a]['relative_difference']:+.3f} %"
        for a in algorithms] for name, row in table.items()]
    return ("<h2>Table 1: velocity norms ∫‖dx/dθ‖² dθ over [0, 10] (γ = 1)</h2>" + html_table(head, rows)
            + "<p class='note'>The paper's non-optimal map was random and unpublished: only its order of magnitude "
              "compares.</p>")


def _eq28(eq28: Mapping[str, Any]) -> str:
    rows = [[html.escape(name), f"{c['fitted']:.6f}", f"{c['printed']:.6f}",
             "" if c["relative_difference"] is None else f"{c['relative_difference']:.2e}"]
            for name, c in eq28.items() if not (c["relative_difference"] is None and abs(c["fitted"]) < 1e-9)]
    return ("<h2>Eq. 28: the variational fit over D against the printed coefficients</h2>"
            + html_table(["monomial", "fitted", "printed", "relative difference"], rows)
            + "<p class='note'>Monomials absent from Eq. 28 come out below 1e-9 and are not listed.</p>")


def _closeness(delta: Mapping[str, Any]) -> str:
    rows = [[f"Problem {name}", f"{d['geometric']:.6f}", f"{d['paper']:.6f}"] for name, d in delta.items()]
    return ("<h2>Page closeness ‖ω(x(10)) − ω(x0)‖ along the geometric trajectory</h2>"
            + html_table(["", "extjac", "paper"], rows))


def _errors(errors: Mapping[str, Any]) -> str:
    rows = [[html.escape(design), f"{e['over_D']['error']:.6g} ({e['over_D']['relative_error']:.4g})",
             f"{e['over_middle_of_D']['error']:.6g} ({e['over_middle_of_D']['relative_error']:.4g})"]
            for design, e in errors.items()]
    return ("<h2>Approximation error E(h) = ∫‖Dh − ω‖² (relative to ∫‖ω‖²)</h2>"
            + html_table(["design", "over D", "over the middle half of D"], rows))


def _repeatability(rep: Mapping[str, Any]) -> str:
    cycles = max(len(r["drift"]) for r in rep.values())
    rows = [[html.escape(label)] + [f"{d:.2e}" for d in r["drift"]] + [f"{r['velocity_norm']:.6f}"]
            for label, r in rep.items()]
    head = ["method"] + [f"after loop {k} (rad)" for k in range(1, cycles + 1)] + ["velocity norm"]
    return "<h2>Repeatability: ‖x − x0‖ after each loop of a 5 cm circle</h2>" + html_table(head, rows)


def _figures(out: Path, files: Mapping[str, str]) -> str:
    parts = ["<h2>Figures</h2>"]
    for key, path in files.items():
        if key.startswith("figure_") and Path(path).is_file():
            parts.append(embedded_png(path, key.removeprefix("figure_").replace("_", " ")))
    return "\n".join(parts)


def _animations(files: Mapping[str, str]) -> str:
    pages = [(key, Path(path).name) for key, path in files.items() if key.startswith("animation_")]
    if not pages:
        return ""
    return "\n".join(["<h2>Animations</h2>"] + [
        animation_frame(name, key.removeprefix("animation_").replace("_", " ")) for key, name in pages])
