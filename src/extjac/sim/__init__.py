"""A simulated arm for the controller: a MuJoCo twin of a robot, a computed-torque law and a
loop closed through it (the ``sim`` extra; MuJoCo is imported only when an arm is built)."""

from .loop import SimulatedLoop, run_simulated_loop
from .mujoco_arm import INTEGRATORS, MujocoArm, computed_torque, mjcf_of

__all__ = ["INTEGRATORS", "MujocoArm", "SimulatedLoop", "computed_torque", "mjcf_of", "run_simulated_loop"]
