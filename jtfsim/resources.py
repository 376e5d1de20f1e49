"""What the package ships besides code: the MJCF model and the paper's scenario files.

In the source tree they are the top-level `models/` and `scenarios/` directories;
pyproject.toml maps them into the package as `jtfsim.models` and `jtfsim.scenarios`, so an
editable install, a plain `pip install .` and a wheel all read the same files through
`importlib.resources`.
"""

from __future__ import annotations

from importlib import resources
from importlib.resources.abc import Traversable

MODEL_FILE = "joint.xml"


def model_file() -> Traversable:
    """The joint's MJCF model."""
    return resources.files("jtfsim.models") / MODEL_FILE


def scenario_file(stem: str) -> Traversable:
    """A shipped scenario file by stem (``dynamic_load_0.7_unity``)."""
    return resources.files("jtfsim.scenarios") / f"{stem}.yaml"


def scenario_stems() -> list[str]:
    """Stems of every shipped scenario file, sorted."""
    return sorted(
        p.name.removesuffix(".yaml")
        for p in resources.files("jtfsim.scenarios").iterdir()
        if p.name.endswith(".yaml")
    )
