"""What a higher degree buys: Panda fits of degree 2 to 5, their E(h), and a loop.

For each degree the command line fits a map on the default box (the hand, fingers
left out automatically), then ``extjac repeat`` tracks the default circle with the
pseudo-inverse and with the map. The table gives E(h) (absolute and relative to
∫‖ω‖²), cond(M) of the Ritz system, the fit's time, and the velocity norm and the
largest drift of each method over the loops.

    python scripts/panda_degrees.py [--degrees 2 3 4 5] [--cycles 5] [--half-width H] [--out DIR]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import tempfile
from pathlib import Path
from typing import Any

from extjac.cli import main

ROBOT = ["--robot", "panda", "--frame", "panda_hand"]


def _json(argv: list[str]) -> dict[str, Any]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([*argv, "--json"])
    if code != 0:
        raise SystemExit(f"extjac {' '.join(argv)} exited {code}: {err.getvalue().strip()}")
    result: dict[str, Any] = json.loads(out.getvalue())
    return result


def degree_row(degree: int, cycles: int, directory: Path, half_width: float | None) -> dict[str, Any]:
    """The fit of one degree and the loop with it and with the pseudo-inverse."""
    path = directory / f"panda_degree{degree}.json"
    box = [] if half_width is None else ["--half-width", str(half_width)]
    fit = _json(["fit", *ROBOT, "--degree", str(degree), *box, "--out", str(path)])
    loop = _json(["repeat", *ROBOT, "--cycles", str(cycles), "--method", "pinv", str(path)])
    pinv, mapped = loop["methods"]["pinv"], loop["methods"][str(path)]
    return {
        "degree": degree, "basis": len(fit["coefficients"]), "error": fit["error"],
        "relative_error": fit["relative_error"], "condition": fit["condition"], "fit_seconds": fit["wall_time"],
        "velocity_norm": mapped["velocity_norm"], "pinv_velocity_norm": pinv["velocity_norm"],
        "drift": max(mapped["drift"]), "pinv_drift": max(pinv["drift"]), "status": mapped["status"],
    }


def table(rows: list[dict[str, Any]]) -> str:
    """The rows as a Markdown table."""
    lines = ["| degree | K | E(h) | E(h) / ∫‖ω‖² | cond(M) | fit (s) | velocity norm | ÷ pinv's | largest drift |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['degree']} | {r['basis']} | {r['error']:.4g} | {r['relative_error']:.4g} | "
                     f"{r['condition']:.3g} | {r['fit_seconds']:.2f} | {r['velocity_norm']:.6f} | "
                     f"{r['velocity_norm'] / r['pinv_velocity_norm']:.5f} | {r['drift']:.1e} |")
    first = rows[0]
    lines.append(f"| pinv | | | | | | {first['pinv_velocity_norm']:.6f} | 1 | {first['pinv_drift']:.1e} |")
    return "\n".join(lines)


def run() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--degrees", type=int, nargs="+", default=[2, 3, 4, 5])
    parser.add_argument("--cycles", type=int, default=5)
    parser.add_argument("--half-width", type=float, default=None, help="of the fit's box (default: fit's default)")
    parser.add_argument("--out", default=None, help="directory for the fitted maps (default: a temporary one)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(args.out or tmp)
        directory.mkdir(parents=True, exist_ok=True)
        rows = [degree_row(d, args.cycles, directory, args.half_width) for d in args.degrees]
    print(table(rows))


if __name__ == "__main__":
    run()
