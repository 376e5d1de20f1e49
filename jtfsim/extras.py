"""Optional dependencies: libraries only one command needs, imported when that command runs.

`pip install -e .` installs what the main job needs; each extra (``pip install -e '.[dask]'``)
adds the libraries of one command. A missing one is a one-line `JtfsimError` naming the extra.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from jtfsim.errors import JtfsimError


def require(module: str, what: str, extra: str, package: str | None = None) -> ModuleType:
    """`module` imported, for `what` (``"--scheduler"``); a JtfsimError naming `extra` if it is missing.

    `package` is what pip installs outside the checkout (default: the module's top-level name).
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        wanted = package or module.split(".")[0]
        raise JtfsimError(
            f"{what} needs {wanted}, which is not installed: in the checkout, pip install -e '.[{extra}]' "
            f"(the {extra} extra; elsewhere pip install '{wanted}')"
        ) from None
