"""H-infinity synthesis of the torque-feedback filter Q (paper §2-4): weights, the generalised
plant and its checks, bounded and verified `hinfsyn`, reduction, the design cache and exports.

Importing the package is cheap; `jtfsim.hinf.design` (python-control, slycot) is loaded only
when a design is actually computed.
"""
