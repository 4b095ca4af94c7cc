"""Animate several methods side by side in one self-contained meshcat page.

Solves the paper's Problem 1 on POLYCRANK with the pseudo-inverse and the printed
Eq. 28 design (and, without --quick, the geometric design) and writes OUT/animation.html:
open it in a browser, no server needed. (`extjac animate` does the same for any robot.)

    python examples/04_animate.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import extjac
from extjac import polycrank
from extjac.viz.meshcat import write_animation_html


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two methods, fewer frames")
    parser.add_argument("--out", type=Path, default=Path("examples-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    robot = extjac.load_robot("polycrank")
    task = extjac.FrameTaskMap(robot, frame="tool", chart="zxz")
    methods = ["pinv", "eq28"] if args.quick else ["pinv", "eq28", "geometric"]
    p1 = polycrank.PROBLEM_1
    trajectories = {m: extjac.solve(task, extjac.make_inverse(m, task), p1.x0, p1.target) for m in methods}
    page = write_animation_html(robot, trajectories, args.out / "animation.html",
                                fps=10 if args.quick else 30, seconds=2.0 if args.quick else 6.0)
    print(f"wrote {page.path} ({page.size / 1e6:.2f} MB, {page.frames} frames)")


if __name__ == "__main__":
    main()
