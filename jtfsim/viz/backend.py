"""Which OpenGL backend MuJoCo renders with, decided without importing MuJoCo.

`import mujoco` reads MUJOCO_GL and loads that backend at once: a value it does not know, or
EGL/OSMesa without its library, fails inside the import with a traceback. The command line
checks the variable first (`check_environment`) so that it can refuse in one line; renderers
take their backend from `choose_backend`: MUJOCO_GL if the user set one, else EGL if libEGL is
installed, else OSMesa.
"""

from __future__ import annotations

import ctypes.util
import importlib.util
import os
from collections.abc import Callable, Mapping

from jtfsim.errors import JtfsimError

BACKENDS = ("egl", "osmesa", "glfw")
_ALIASES = {"glx": "glfw"}
_LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}
_PACKAGES = {"egl": "libegl1", "osmesa": "libosmesa6"}  # Debian / Ubuntu
# what MuJoCo accepts on Linux besides a backend's name: GLFW ('' 'on'...) or no OpenGL at all
_DISABLED = ("disable", "disabled", "off", "false", "0")
_MUJOCO_DEFAULTS = ("", "enable", "enabled", "on", "true", "1", *_DISABLED)

Environ = Mapping[str, str]
FindLibrary = Callable[[str], str | None]


def _requested(environ: Environ) -> str:
    value = environ.get("MUJOCO_GL", "").strip().lower()
    return _ALIASES.get(value, value)


def _has_display(environ: Environ) -> bool:
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


def working_backends(
    environ: Environ, find_library: FindLibrary, has_glfw: Callable[[], bool] | None = None
) -> list[str]:
    """The backends that can render here: EGL and OSMesa where their libraries are found, GLFW
    (what MUJOCO_GL=glx means to MuJoCo) where a display is set and the glfw package is installed."""
    has_glfw = (lambda: importlib.util.find_spec("glfw") is not None) if has_glfw is None else has_glfw
    found = [backend for backend in ("egl", "osmesa") if find_library(_LIBRARIES[backend])]
    return found + (["glfw"] if _has_display(environ) and has_glfw() else [])


def check_environment(
    environ: Environ | None = None,
    find_library: FindLibrary | None = None,
    *,
    rendering: bool = False,
    has_glfw: Callable[[], bool] | None = None,
) -> None:
    """Refuse a MUJOCO_GL that would make `import mujoco` fail (JtfsimError naming the fix); for a
    command that renders (`rendering`), also a GLFW backend (glfw, glx) that cannot open a context
    here, naming the backends that work, before MuJoCo is imported and before any simulation."""
    environ = os.environ if environ is None else environ
    find_library = ctypes.util.find_library if find_library is None else find_library
    requested = _requested(environ)
    if rendering and requested == "glfw":
        _check_glfw(environ, find_library, has_glfw)
    if requested not in BACKENDS and requested not in _MUJOCO_DEFAULTS:
        raise JtfsimError(
            f"MUJOCO_GL={environ['MUJOCO_GL']!r}: expected egl, osmesa or glfw (or unset, to let "
            "jtfsim choose)"
        )
    if requested in _LIBRARIES and not find_library(_LIBRARIES[requested]):
        raise JtfsimError(
            f"MUJOCO_GL={requested}: lib{_LIBRARIES[requested]} is not installed (Debian: apt-get install "
            f"{_PACKAGES[requested]}); install it, or unset MUJOCO_GL to let jtfsim choose"
        )


def choose_backend(environ: Environ | None = None, find_library: FindLibrary | None = None) -> str:
    """The OpenGL backend to render with: MUJOCO_GL if set, else 'egl' or 'osmesa' by what is installed."""
    environ = os.environ if environ is None else environ
    find_library = ctypes.util.find_library if find_library is None else find_library
    requested = _requested(environ)
    if requested in BACKENDS:
        return requested
    if requested in _DISABLED:
        raise JtfsimError(
            f"MUJOCO_GL={environ['MUJOCO_GL']}: MuJoCo's OpenGL is off; unset MUJOCO_GL to render"
        )
    for backend in ("egl", "osmesa"):
        if find_library(_LIBRARIES[backend]):
            return backend
    raise JtfsimError(
        "offscreen rendering needs EGL or OSMesa and neither library was found "
        "(Debian: apt-get install libegl1 or libosmesa6; or set MUJOCO_GL)"
    )


def _check_glfw(environ: Environ, find_library: FindLibrary, has_glfw: Callable[[], bool] | None) -> None:
    """MUJOCO_GL=glfw or glx (GLFW's window on X or Wayland): a display and the glfw package, or one line."""
    given = environ["MUJOCO_GL"].strip()
    working = working_backends(environ, find_library, has_glfw)
    if "glfw" in working:
        return
    why = (
        "needs a display and neither DISPLAY nor WAYLAND_DISPLAY is set"
        if not _has_display(environ)
        else "needs the glfw package (pip install glfw), which is not installed"
    )
    offer = (
        f"backends that work here: {', '.join(working)} (MUJOCO_GL={working[0]}, or unset MUJOCO_GL to let jtfsim choose)"
        if working
        else "no backend works here (Debian: apt-get install libegl1 or libosmesa6)"
    )
    name = f"{given} (GLFW)" if given.lower() != "glfw" else given
    raise JtfsimError(f"MUJOCO_GL={name}: rendering through GLFW {why}; {offer}")
