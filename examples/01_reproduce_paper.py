"""Reproduce Table 1 of Karpińska, Tchoń and Janiak (2012) on POLYCRANK.

Solves Problems 1 and 2 with the pseudo-inverse, the geometric design of Section 5.1
and the variational design (Eq. 2, γ = 1, θmax = 10), prints the velocity norms
∫‖dx/dθ‖² dθ beside the paper's, and writes them to OUT/table1.json. The variational
column is fitted here by the Ritz method over region D; with --quick it uses the
printed Eq. 28 instead, and Problem 1 only. (`extjac reproduce` does all of it and more.)

    python examples/01_reproduce_paper.py [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import extjac
from extjac import polycrank


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="Eq. 28 as printed, Problem 1 only")
    parser.add_argument("--out", type=Path, default=Path("examples-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    task = extjac.FrameTaskMap(extjac.load_robot("polycrank"), frame="tool", chart="zxz")
    if args.quick:
        variational = polycrank.eq28_augmenter()
    else:
        fit = extjac.fit_variational(task, polycrank.region_d(), extjac.MonomialBasis.full(7, 2),
                                     codistribution=polycrank.codistribution())
        variational = fit.augmenter
    inverses = {"pinv": extjac.PseudoInverse(),
                "geometric": extjac.ExtendedJacobian(polycrank.geometric_augmenter()),
                "variational": extjac.ExtendedJacobian(variational)}
    problems = ["1"] if args.quick else ["1", "2"]
    table: dict[str, dict[str, float]] = {}
    print(f"{'':10}" + "".join(f"{name:>24}" for name in inverses))
    for p in problems:
        problem = polycrank.PROBLEMS[p]
        table[p] = {}
        row = f"Problem {p} "
        for name, inverse in inverses.items():
            traj = extjac.solve(task, inverse, problem.x0, problem.target)
            table[p][name] = traj.velocity_norm
            row += f"  {traj.velocity_norm:.6f} (paper {polycrank.TABLE1[p][name]:.6f})"
        print(row)
    (args.out / "table1.json").write_text(json.dumps({"extjac": table, "paper": polycrank.TABLE1}, indent=1))
    print(f"wrote {args.out / 'table1.json'}")


if __name__ == "__main__":
    main()
