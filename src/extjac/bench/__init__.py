"""Benchmarks: extjac against the IK libraries people use, measured in one run.

See :mod:`extjac.bench.problems` (the problem sets and the Pinocchio check),
:mod:`extjac.bench.peers` (the solvers), :mod:`extjac.bench.scenarios` (running
them) and :mod:`extjac.bench.costs` (per-step and design costs).
"""
