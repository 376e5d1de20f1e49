"""jtfsim: a MuJoCo testbed for direct-drive joints with H-infinity positive joint torque feedback."""

__version__ = "0.1.0"
