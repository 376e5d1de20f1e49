"""Shared test helpers."""

from pathlib import Path

import pytest

from jtfsim import scenario

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"


@pytest.fixture
def make_scenario():
    """Build a validated scenario from nested overrides of the DESIGN.md defaults."""

    def make(**sections):
        return scenario.from_dict(sections)

    return make
