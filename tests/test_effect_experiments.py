"""The `ripple` and `friction` experiments through `jtfsim experiment NAME` (slow: about 25 s each)."""

import json

import pytest
from cli_helpers import run_cli


def _claims(summary):
    return {c["id"]: c for c in summary["claims"]}


@pytest.mark.slow
def test_ripple_experiment_matches_the_linear_prediction_within_1_db(tmp_path):
    code, _, err = run_cli("experiment", "ripple", "--out", tmp_path / "r", "--quick")
    assert code == 0, err
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    claims = _claims(summary)
    # acceptance: every harmonic in 1-60 Hz within 1 dB of the prediction, unity and H-inf
    # (measured 0.27 dB and 0.13 dB); the experiment computes it, checked here from the rows too
    rows = [r for r in summary["ripple"]["harmonics"] if 1 <= r["frequency_hz"] <= 60]
    assert len(rows) == 9
    for law in ("unity", "hinf"):
        worst = max(abs(r["attenuation_db"][law] - r["predicted_attenuation_db"][law]) for r in rows)
        assert worst <= 1.0
    assert claims["r1"]["holds"] and claims["r3"]["holds"]
    # the paper's |chi| ratio is no prediction for a rotor-side torque: the claims say so
    assert not claims["r2"]["holds"] and not claims["r4"]["holds"]
    report = (tmp_path / "r" / "report.md").read_text()
    assert "| (r1) |" in report and "ripple_attenuation.png" in report
    assert (tmp_path / "r" / "ripple_error_spectra.png").stat().st_size > 0


@pytest.mark.slow
def test_friction_experiment_is_stable_and_reports_the_reversal_errors(tmp_path):
    code, _, err = run_cli("experiment", "friction", "--quick", "--out", tmp_path / "f")
    assert code == 0, err
    summary = json.loads((tmp_path / "f" / "summary.json").read_text())
    fr = summary["friction"]
    # bounded: finite, never diverged, the last reversal's error peak within 1 % of the first (measured 1e-4);
    # an unstable verdict only for a limit cycle (bounded, not decaying: H-inf on the slow ramp, 42 Hz, 0.2 mrad)
    assert all(c["finite"] and not c["diverged"] and c["verdict"] != "non_finite" for c in fr["cases"].values())
    assert all(c["limit_cycle"] for c in fr["cases"].values() if c["verdict"] == "unstable")
    assert all(c["verdict"] == "stable" for key, c in fr["cases"].items() if key.startswith("sine"))
    assert all(abs(c["peak_growth_ratio"] - 1) < 0.01 for key, c in fr["cases"].items() if key.startswith("sine"))
    assert _claims(summary)["f1"]["holds"]
    for law in ("none", "unity", "hinf"):
        sine = fr["cases"][f"sine/{law}"]
        assert sine["reversals"] == 5  # 0.5 Hz over 1-6 s
        assert 0 < sine["rms_error_near_reversals_rad"] < 0.01
        assert sine["peak_friction_nm"] == pytest.approx(1.5, rel=1e-3)  # the breakaway level is reached
    assert "RMS near reversals" in (tmp_path / "f" / "report.md").read_text()
