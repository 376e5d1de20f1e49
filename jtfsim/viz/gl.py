"""Headless OpenGL for `mujoco.Renderer`: EGL or OSMesa, chosen where the renderer is made.

MuJoCo fixes its OpenGL backend from MUJOCO_GL when `mujoco` is first imported (GLFW by
default, which needs a display). jtfsim imports MuJoCo long before anything is rendered, so
each renderer is given the backend `viz.backend.choose_backend` picks instead; without a
working one, one clear error.
"""

from __future__ import annotations

import contextlib
import ctypes.util
import os
from collections.abc import Iterator

import mujoco

from jtfsim.errors import JtfsimError
from jtfsim.viz.backend import choose_backend, working_backends


def _context_class(backend: str):
    if backend == "egl":
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        from mujoco.osmesa import GLContext
    else:
        from mujoco.glfw import GLContext
    return GLContext


@contextlib.contextmanager
def _backend(backend: str) -> Iterator[None]:
    """Make `mujoco.Renderer` create its context with `backend` while the block runs."""
    try:
        from mujoco.rendering.classic import gl_context
    except ImportError:  # a MuJoCo without the module: its own choice stands
        yield
        return
    previous = gl_context.GLContext
    gl_context.GLContext = _context_class(backend)
    try:
        yield
    finally:
        gl_context.GLContext = previous


def renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """An offscreen `mujoco.Renderer` on the chosen headless backend (JtfsimError if none works)."""
    backend = choose_backend()
    try:
        with _backend(backend):
            return mujoco.Renderer(model, height, width)
    except (ImportError, RuntimeError, mujoco.FatalError, AttributeError) as err:
        detail = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        others = [b for b in working_backends(os.environ, ctypes.util.find_library) if b != backend]
        hint = f"; backends that may work here: {', '.join(others)}" if others else ""
        raise JtfsimError(f"offscreen rendering with MUJOCO_GL={backend} failed ({detail}){hint}") from None
