"""The fixed-rate controller: discrete filters, the PID of the position loop, and the control-law
seam (`law.py`) with the built-in law u = PID(r - theta) + Q(z) tau_s (positive torque feedback,
`pid_jtf.py`) and its scalar and vectorised kernels. numpy only, so it runs against MuJoCo, a
linear model or a unit test alike."""

from jtfsim.controller.filters import DiscreteFilter, SosRunner
from jtfsim.controller.joint import JointController, VectorController
from jtfsim.controller.law import LAW_INPUTS, LawStart, Measurement, Realisation, UserLaw, realisation_of
from jtfsim.controller.pid import PidGains
from jtfsim.controller.pid_jtf import PidJtf

__all__ = [
    "LAW_INPUTS",
    "DiscreteFilter",
    "JointController",
    "LawStart",
    "Measurement",
    "PidGains",
    "PidJtf",
    "Realisation",
    "SosRunner",
    "UserLaw",
    "VectorController",
    "realisation_of",
]
