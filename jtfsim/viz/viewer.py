"""MuJoCo's interactive viewer (passive): a scenario's fixed-rate loop stepped live in real time,
or a finished run replayed.

The viewer needs a display that GLFW can open; without one `require_display` refuses with
one line before anything is simulated (MuJoCo's own failure would abort the process and
leave MUJOCO_LOG.TXT behind). Live, the single-run engine steps the loop and the viewer paces each
tick to the wall clock (mouse perturbations act on the joint); when the run ends its last
state stays on screen. An arm scenario is shown the same way, from the arm model's camera. A replay loops until the window is closed, showing the last logged
tick at or before the wall-clock time.
"""

from __future__ import annotations

import time

import mujoco

from jtfsim.assembly import Setup
from jtfsim.errors import JtfsimError
from jtfsim.sim import single
from jtfsim.viz import scene
from jtfsim.viz.display import require_display
from jtfsim.viz.replay import Replay

FRAME_S = 1 / 60  # the viewer's refresh period


class _Closed(Exception):
    """The window was closed: abandon the live run."""


def _follow(window, model: mujoco.MjModel, camera: str) -> None:
    window.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
    window.cam.fixedcamid = model.camera(camera).id


def _launch(model: mujoco.MjModel, data: mujoco.MjData, camera: str):
    import mujoco.viewer

    try:
        window = mujoco.viewer.launch_passive(model, data, show_left_ui=False, show_right_ui=False)
    except RuntimeError as err:  # macOS: the passive viewer needs `mjpython`
        raise JtfsimError(
            f"jtfsim view: MuJoCo's viewer did not start ({str(err).splitlines()[0]})"
        ) from None
    _follow(window, model, camera)
    return window


def live(compiled: Setup, speed: float = 1.0) -> None:
    """Step a compiled scenario's loop (the joint's or the arm's) with the single-run engine, paced to
    the wall clock in the viewer."""
    require_display()
    if speed <= 0:
        raise JtfsimError(f"--speed {speed:g} must be positive")
    period = compiled.scenario.control_period_s
    camera = scene.camera(compiled.scenario)
    state: dict = {"window": None}

    def observe(k: int, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        window = state.get("window")
        if window is None:
            window = state["window"] = _launch(model, data, camera)
            state["start"] = state["synced"] = time.perf_counter()
        if not window.is_running():
            raise _Closed
        ahead = state["start"] + (k + 1) * period / speed - time.perf_counter()
        if ahead > 0:
            time.sleep(ahead)
        if time.perf_counter() - state["synced"] >= FRAME_S:
            window.sync()
            state["synced"] = time.perf_counter()

    try:
        single.run(compiled, observe)
    except _Closed:
        pass
    window = state.get("window")
    if window is None:
        return
    with window:
        while window.is_running():  # the run's last state stays on screen
            window.sync()
            time.sleep(FRAME_S)


def view(replay: Replay, speed: float = 1.0, magnification: float = 1.0) -> None:
    """Replay a run in the passive viewer until its window is closed."""
    require_display()
    if speed <= 0 or magnification <= 0:
        raise JtfsimError(f"--speed {speed:g} and --magnify {magnification:g} must be positive")
    model = scene.build_spec(replay.scenario).compile()
    data = mujoco.MjData(model)
    hinges = scene.hinges(model, replay.scenario)
    with _launch(model, data, scene.camera(replay.scenario)) as window:
        start = time.perf_counter()
        while window.is_running():
            t = ((time.perf_counter() - start) * speed) % replay.end_s
            scene.set_pose(model, data, hinges, replay.pose(t, magnification).qpos)
            window.sync()
            time.sleep(FRAME_S)
