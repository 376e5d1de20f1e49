"""The fixed-rate controller: discrete filters, the PID of the position loop and the joint
controller u = PID(r - theta) + Q(z) tau_s (positive torque feedback). numpy/scipy only, so it
runs against MuJoCo, a linear model or a unit test alike."""

from jtfsim.controller.filters import DiscreteFilter, SosRunner
from jtfsim.controller.joint import JointController, VectorController
from jtfsim.controller.pid import PidGains

__all__ = ["DiscreteFilter", "JointController", "PidGains", "SosRunner", "VectorController"]
