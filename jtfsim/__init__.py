"""jtfsim: a MuJoCo testbed for direct-drive joints with H-infinity positive joint torque feedback."""

from jtfsim.version import __version__

__all__ = ["__version__"]
