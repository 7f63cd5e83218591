"""Analyses: pure functions returning frozen results with diagnostics."""
from .mobility import (MobilityOptions, MobilityResult, TopologyResult, grubler_kutzbach, mobility,
                       topology)
from .position import ClosureOptions, ClosureResult, SweepResult, close_loops, sweep
from .velocity import AccelerationResult, VelocityResult, acceleration, velocity

__all__ = ["MobilityOptions", "MobilityResult", "TopologyResult", "grubler_kutzbach", "mobility",
           "topology", "ClosureOptions", "ClosureResult", "SweepResult", "close_loops", "sweep",
           "AccelerationResult", "VelocityResult", "acceleration", "velocity"]
from .dynamics import ExternalWrench, InverseDynamicsResult, inverse_dynamics  # noqa: E402

__all__ += ["ExternalWrench", "InverseDynamicsResult", "inverse_dynamics"]
