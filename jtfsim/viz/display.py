"""Whether MuJoCo's viewer can open a window here: a display set, and one GLFW can open.

Apart from the viewer, so that `jtfsim view` without one refuses at once, before MuJoCo, the
model and the plots are imported.
"""

from __future__ import annotations

import os
import sys
import warnings

from jtfsim.errors import JtfsimError


def require_display(environ=None, platform: str | None = None) -> None:
    """JtfsimError where MuJoCo's viewer cannot open a window (no display, or one GLFW cannot open)."""
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if platform.startswith("linux") and not (environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY")):
        raise JtfsimError(
            "jtfsim view needs a display and none is set (DISPLAY is empty); "
            "use `jtfsim render RUN --out video.mp4` to watch a run without one"
        )
    reason = _glfw_failure()
    if reason is not None:
        raise JtfsimError(
            f"jtfsim view: no window can be opened ({reason}); "
            "use `jtfsim render RUN --out video.mp4` to watch a run without one"
        )


def _glfw_failure() -> str | None:
    """Why GLFW cannot start here (its own message), or None if it can."""
    import glfw  # installed with MuJoCo, whose viewer runs on it

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        started = glfw.init()
    if started:
        glfw.terminate()  # the viewer initialises GLFW again in its own thread
        return None
    messages = [str(w.message) for w in caught]
    detail = messages[-1] if messages else "GLFW did not initialise"
    # GLFWError text: "(65550) b'X11: Failed to open display :99'"
    return detail.split("b'", 1)[-1].rstrip("'") if "b'" in detail else detail
