"""MuJoCo's interactive viewer (passive) replaying a run in real time, or at any speed.

The viewer needs a display; without one `require_display` refuses with one line before
anything is simulated. The replay loops until the window is closed; the controller's
fixed-rate ticks are shown as logged (the last tick at or before the wall-clock time).
"""

from __future__ import annotations

import os
import sys
import time

from jtfsim.errors import JtfsimError
from jtfsim.plant import mjcf
from jtfsim.viz.frames import CAMERA
from jtfsim.viz.replay import Replay

FRAME_S = 1 / 60  # the viewer's refresh period


def require_display(environ=None, platform: str | None = None) -> None:
    """JtfsimError where MuJoCo's viewer cannot open a window (no X11 or Wayland display)."""
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if platform.startswith("linux") and not (environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY")):
        raise JtfsimError(
            "jtfsim view needs a display and none is set (DISPLAY is empty); "
            "use `jtfsim render RUN --out video.mp4` to watch a run without one"
        )


def view(replay: Replay, speed: float = 1.0, magnification: float = 1.0) -> None:
    """Replay a run in the passive viewer until its window is closed."""
    require_display()
    if speed <= 0 or magnification <= 0:
        raise JtfsimError(f"--speed {speed:g} and --magnify {magnification:g} must be positive")
    import mujoco.viewer

    model = mjcf.build_spec(replay.scenario).compile()
    data = mujoco.MjData(model)
    rotor, sensor = (int(model.joint(name).qposadr[0]) for name in ("rotor", "sensor"))
    try:
        handle = mujoco.viewer.launch_passive(model, data, show_left_ui=False, show_right_ui=False)
    except RuntimeError as err:  # macOS: the passive viewer needs `mjpython`
        raise JtfsimError(
            f"jtfsim view: MuJoCo's viewer did not start ({str(err).splitlines()[0]})"
        ) from None
    with handle as window:
        window.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        window.cam.fixedcamid = model.camera(CAMERA).id
        start = time.perf_counter()
        while window.is_running():
            t = ((time.perf_counter() - start) * speed) % replay.end_s
            data.qpos[rotor], data.qpos[sensor] = replay.pose(t, magnification).qpos
            mujoco.mj_forward(model, data)
            window.sync()
            time.sleep(FRAME_S)
