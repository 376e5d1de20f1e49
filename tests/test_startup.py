"""What a command imports (heavy libraries only where needed), and the closed forms that make it so."""

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS, simulate
from scipy import signal

from jtfsim import scenario
from jtfsim.controller import DiscreteFilter, PidGains, realisation
from jtfsim.estimation import growth

HEAVY = ("control", "slycot", "matplotlib", "dask", "distributed", "scipy.signal")

# run CLI commands one after another in a fresh interpreter and report every module imported
# after each (a later command's new modules are its own: the earlier ones imported nothing heavy)
PROBE = """
import json, sys
from jtfsim.cli import main
for args in json.loads(sys.argv[1]):
    code = main(args)
    print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def imported_each(*commands) -> list[set[str]]:
    """The heavy modules (and their submodules) loaded after each of `jtfsim ARGS...` in turn in
    one fresh interpreter."""
    argv = json.dumps([[str(a) for a in args] for args in commands])
    proc = subprocess.run([sys.executable, "-c", PROBE, argv], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    reports = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith('{"code"')]
    assert [r["code"] for r in reports] == [0] * len(commands)
    return [{m for m in r["modules"] for h in HEAVY if m == h or m.startswith(h + ".")} for r in reports]


def imported(*args) -> set[str]:
    """The heavy modules (and their submodules) a fresh `jtfsim ARGS` imports."""
    return imported_each(args)[0]


@pytest.fixture(scope="module")
def unity_then_figures(tmp_path_factory):
    """One fresh interpreter: a unity run without plots, then the same run with its figures:
    (output directory of the first, heavy modules after the first, after the second)."""
    out = tmp_path_factory.mktemp("startup")
    path = SCENARIOS / "dynamic_load_0.7_unity.yaml"
    bare, figures = imported_each(
        ("run", path, "--no-plots", "--set", "duration_s=1.0", "--out", out / "bare"),
        ("run", path, "--set", "duration_s=0.2", "--out", out / "figures"),
    )
    return out / "bare", bare, figures


def test_a_unity_run_without_plots_imports_nothing_heavy(unity_then_figures):
    out, bare, _ = unity_then_figures
    assert bare == set()
    assert (out / "metrics.json").is_file() and not list(out.glob("*.png"))


def test_figures_bring_matplotlib_and_nothing_else(unity_then_figures):
    # the probe sees what it is meant to see: the same run with its figures loads matplotlib
    out, bare, figures = unity_then_figures
    assert bare == set() and {m.split(".")[0] for m in figures} == {"matplotlib"}
    assert list((out.parent / "figures").glob("*.png"))


def test_a_cached_hinf_design_needs_no_python_control(tmp_path):
    path = SCENARIOS / "ramp_disturbance_hinf.yaml"
    simulate(scenario.load(path, ["duration_s=0.1"]))  # the design is now in the shared disk cache
    found = imported(
        "run", str(path), "--no-plots", "--set", "duration_s=0.2", "--out", str(tmp_path / "run")
    )
    assert not {m.split(".")[0] for m in found} & {"control", "slycot", "matplotlib"}


def test_a_sweep_without_a_scheduler_needs_no_dask(tmp_path):
    base = tmp_path / "base.yaml"
    base.write_text((SCENARIOS / "dynamic_load_0.7_unity.yaml").read_text())
    sweep = tmp_path / "sweep.yaml"
    spec = {
        "base": "base.yaml",
        "set": {"duration_s": 0.2},
        "grid": {"plant.link.load_inertia": [0.5, 1.5]},
        "boundaries": {"enabled": False},
    }
    sweep.write_text(yaml.safe_dump(spec))
    assert imported("sweep", str(sweep), "--no-plots", "--out", str(tmp_path / "out")) == set()


# --- the closed forms that keep scipy.signal off the run path, against scipy.signal itself ---


@pytest.mark.parametrize("rate_hz", [250.0, 1000.0, 4000.0])
def test_growth_highpass_is_scipys_butterworth(rate_hz):
    sos = signal.butter(2, 3.0, btype="highpass", fs=rate_hz, output="sos")
    b, a = growth.highpass(3.0, rate_hz)
    # the same bilinear-transform formula, evaluated in another order: round-off apart
    assert np.allclose(np.r_[b, a], sos[0], rtol=1e-14, atol=0)


def test_biquad_recursion_matches_sosfilt():
    b, a = growth.highpass(3.0, 1000.0)
    rng = np.random.default_rng(5)
    t = np.arange(30_000) / 1000.0
    x = np.cumsum(rng.standard_normal(t.size)) * 1e-3 + 0.02 * np.exp(-t) * np.sin(2 * np.pi * 15 * t)
    ref = signal.sosfilt(np.r_[b, a][None, :], x)
    got = growth.filter_biquad(b, a, x)
    # summed in another order (doubling instead of sample by sample): measured ~5e-13 of the peak
    assert np.max(np.abs(got - ref)) < 1e-11 * np.max(np.abs(ref))
    assert growth.filter_biquad(b, a, x[:1]) == pytest.approx(ref[:1], rel=1e-15)


def test_filter_realisation_is_scipys_tf2ss():
    pid = PidGains.from_scenario(scenario.from_dict({})).transfer_function()
    lead = DiscreteFilter.from_continuous([0.01, 1.0], [0.001, 1.0], 1e-3)
    for filt in (pid, lead):
        for got, ref in zip(realisation.filter_realisation(filt), signal.tf2ss(filt.num, filt.den), strict=True):
            assert np.array_equal(got, ref)
