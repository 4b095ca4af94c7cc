"""The benchmark harness behind ``extjac bench``: problem sets checked with Pinocchio,
the peer solvers, the timed scenarios, per-step and design costs, and the run itself."""
