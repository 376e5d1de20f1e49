"""The one-joint shipped files against the tree before the N-joint engine: each resolves to the
digest it had then and each load-range H-infinity design keeps its cache key (the values were
measured with that tree by scripts/engine_equivalence.py; docs/engine-equivalence.md)."""

from __future__ import annotations

import pytest

import jtfsim
from jtfsim.hinf import cache

# Scenario.digest() of each file as the tree before the N-joint work resolved it
DIGESTS_BEFORE = {
    "dynamic_load_0.7_hinf": "cab611fcdc183296",
    "dynamic_load_0.7_none": "4176ab752a82d4ec",
    "dynamic_load_0.7_unity": "b91525422593319b",
    "dynamic_load_1.9_hinf": "d434078c83cb2461",
    "dynamic_load_1.9_none": "fb1398af1cfe1e49",
    "dynamic_load_1.9_unity": "0d37b7cc9cab1979",
    "friction_hinf": "2860f99208380866",
    "friction_none": "e9c2fa2a092ea2bc",
    "friction_unity": "f683f090610e2afb",
    "identification": "929ac710da9814ad",
    "ramp_disturbance_hinf": "f7d62ab6f92b3a3b",
    "ramp_disturbance_none": "aaf8e8d3dab9c63e",
    "ramp_disturbance_unity": "7e3fe09028404830",
    "ripple_hinf": "8c2987504703d607",
    "ripple_none": "db6eea85634c9208",
    "ripple_unity": "a9cc258d9ef1d0a9",
}
# the design key the W1 = load design (0.7 and 1.9 kg m^2) was cached under then; the disturbance
# designs' keys changed on purpose since: each is checked at its scenario's own load, which keys it
LOAD_DESIGN_KEY_BEFORE = "a42b0beddcb744b21cb41f6e"


@pytest.mark.parametrize("name", sorted(DIGESTS_BEFORE))
def test_every_one_joint_shipped_file_resolves_to_its_digest_from_before(name):
    assert jtfsim.load_scenario(name).digest() == DIGESTS_BEFORE[name]


@pytest.mark.parametrize("name", ["dynamic_load_0.7_hinf", "dynamic_load_1.9_hinf"])
def test_the_load_designs_keep_their_cache_key_from_before(name):
    assert cache.design_key(jtfsim.load_scenario(name)) == LOAD_DESIGN_KEY_BEFORE


def _script():
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "scripts" / "engine_equivalence.py"
    spec = importlib.util.spec_from_file_location("engine_equivalence", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_comparison_script_tells_an_identical_run_from_one_bit_off(tmp_path):
    import json

    import numpy as np

    script = _script()
    theta = np.linspace(0.0, 1.0, 11)
    record = {"digest": "d", "one_joint": True, "metrics": {"rms": repr(0.1)}, "joint_metrics": None}
    for tree, last in (("old", theta[-1]), ("same", theta[-1]), ("new", np.nextafter(theta[-1], 2.0))):
        (tmp_path / tree).mkdir()
        np.savez(tmp_path / tree / "run.npz", ts_theta=np.r_[theta[:-1], last], poles=np.array([0.5 + 0.1j]))
        (tmp_path / tree / "run.json").write_text(json.dumps(record))
    assert script.compare_runs(tmp_path / "old", tmp_path / "same") == ["run: identical (2 arrays equal)"]
    (line,) = script.compare_runs(tmp_path / "old", tmp_path / "new")
    assert "ts_theta differs" in line and "(1 arrays equal)" in line
