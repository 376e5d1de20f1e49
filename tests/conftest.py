"""Shared test helpers."""

import os
import tempfile
from pathlib import Path

import pytest

# designs are cached on disk: keep the tests' cache out of the user's (subprocesses inherit it)
os.environ["JTFSIM_CACHE_DIR"] = tempfile.mkdtemp(prefix="jtfsim-test-cache-")

from jtfsim import scenario, setup  # noqa: E402
from jtfsim.sim import single  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"


def simulate(s):
    """The single-run engine on a compiled scenario."""
    return single.run(setup.compile(s))


@pytest.fixture
def make_scenario():
    """Build a validated scenario from nested overrides of the default parameters."""

    def make(**sections):
        return scenario.from_dict(sections)

    return make
