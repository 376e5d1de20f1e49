"""Headless OpenGL for `mujoco.Renderer`: EGL or OSMesa, chosen where the renderer is made.

MuJoCo fixes its OpenGL backend from MUJOCO_GL when `mujoco` is first imported (GLFW by
default, which needs a display). jtfsim imports MuJoCo long before anything is rendered, so
the backend is chosen here instead, for each renderer: MUJOCO_GL if the user set it, else
EGL if libEGL is installed, else OSMesa; without either, one clear error.
"""

from __future__ import annotations

import contextlib
import ctypes.util
import os
from collections.abc import Callable, Iterator, Mapping

import mujoco

from jtfsim.errors import JtfsimError

BACKENDS = ("egl", "osmesa", "glfw")
_ALIASES = {"glx": "glfw"}
_LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}


def choose_backend(
    environ: Mapping[str, str] | None = None, find_library: Callable[[str], str | None] | None = None
) -> str:
    """The OpenGL backend to render with: MUJOCO_GL if set, else 'egl' or 'osmesa' by what is installed."""
    environ = os.environ if environ is None else environ
    find_library = ctypes.util.find_library if find_library is None else find_library
    requested = environ.get("MUJOCO_GL", "").strip().lower()
    requested = _ALIASES.get(requested, requested)
    if requested in BACKENDS:
        return requested
    for backend in ("egl", "osmesa"):
        if find_library(_LIBRARIES[backend]):
            return backend
    raise JtfsimError(
        "offscreen rendering needs EGL or OSMesa and neither library was found "
        "(Debian: apt-get install libegl1 or libosmesa6; or set MUJOCO_GL)"
    )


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
        raise JtfsimError(f"offscreen rendering with MUJOCO_GL={backend} failed ({detail})") from None
