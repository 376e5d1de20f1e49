"""Which OpenGL backend MuJoCo renders with, decided without importing MuJoCo.

`import mujoco` reads MUJOCO_GL and loads that backend at once: a value it does not know, or
EGL/OSMesa without its library, fails inside the import with a traceback. The command line
checks the variable first (`check_environment`) so that it can refuse in one line; renderers
take their backend from `choose_backend`: MUJOCO_GL if the user set one, else EGL if libEGL is
installed, else OSMesa.
"""

from __future__ import annotations

import ctypes.util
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


def check_environment(environ: Environ | None = None, find_library: FindLibrary | None = None) -> None:
    """Refuse a MUJOCO_GL that would make `import mujoco` fail (JtfsimError naming the fix)."""
    environ = os.environ if environ is None else environ
    find_library = ctypes.util.find_library if find_library is None else find_library
    requested = _requested(environ)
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
