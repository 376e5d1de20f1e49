"""The paper's experiments in simulation: verdicts, S_t agreement, identification.

One quick reproduction per test session (about 30 s); every expected value is the paper's
claim or the simulated hardware's own parameter, cited beside each assertion.
"""

import csv
import subprocess
import sys

import pytest
from conftest import ROOT, simulate
from test_figures import FORBIDDEN, PHASE, svg_text

from jtfsim.experiments import reproduce

FIGURES = (
    "fig3_identification",
    "fig4_uncertainty_lambda",
    "fig5_ramp_errors",
    "fig6_sensitivity",
    "fig8_dynamic_errors",
)
BODE = {"fig3_identification", "fig4_uncertainty_lambda", "fig6_sensitivity"}


@pytest.fixture(scope="module")
def quick():
    return reproduce.reproduce(quick=True).summary


def test_dynamic_load_verdicts_match_fig8(quick):
    cases = quick["dynamic_load"]["cases"]
    # paper Fig. 8 / §5.2: unity gain unstable at 1.9 kg m^2, stable at 0.7; none and H-inf stable at both
    assert cases["0.7/unity"]["stable"] and not cases["1.9/unity"]["stable"]
    for load in ("0.7", "1.9"):
        assert cases[f"{load}/none"]["stable"]
        assert cases[f"{load}/hinf"]["stable"]
    assert quick["dynamic_load"]["verdicts_match_fig8"]


@pytest.mark.parametrize("case", ["none", "unity", "hinf"])
def test_empirical_sensitivity_agrees_with_model(quick, case):
    agreement = quick["ramp"]["st_model_agreement"][case]
    # within 2 dB wherever coherence exceeds 0.9, over a real number of bins
    assert agreement["bins_compared"] > 100
    assert agreement["max_abs_difference_db"] <= 2.0


def test_ramp_tracking_error_orders_as_fig5(quick):
    rms = quick["ramp"]["rms_error_rad"]
    assert rms["none"] > rms["unity"] > rms["hinf"]  # paper Fig. 5


def test_hinf_attenuates_more_than_unity_above_10hz(quick):
    high = quick["ramp"]["attenuation_db_10_50hz"]
    assert high["hinf"] > high["unity"] > 0  # paper Fig. 6: unity helps little at higher frequency


def test_hinf_attenuation_reaches_the_paper(quick):
    # abstract and §6: 25 dB; averaged over 5-30 Hz of the estimated S_t, H-inf against no JTF
    assert quick["ramp"]["attenuation_db_5_30hz"]["hinf"] >= 25.0


def test_actuator_identified_within_5_percent(quick):
    ident = quick["actuator_identification"]
    # the identified time constant and delay within 5 % of the simulated hardware's
    assert abs(ident["time_constant_error"]) <= 0.05
    assert abs(ident["delay_error"]) <= 0.05


def test_lambda_estimate_matches_model_between_resonances(quick):
    for load, v in quick["lambda_identification"].items():
        # rigid-body band of Lambda = tau_s / tau_n: within 1 dB of the linear model
        assert v["bins_compared"] > 10, load
        assert v["max_abs_difference_db_flat_band"] <= 1.0, load
        # the sensor resonance sqrt(k_s / J_l): within 5 % (sampled-data shift, see report)
        assert v["resonance_hz"] == pytest.approx(v["model_resonance_hz"], rel=0.05), load


def test_cli_reproduce_writes_report_and_csvs(tmp_path):
    out = tmp_path / "rep"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "jtfsim",
            "reproduce",
            "--quick",
            "--out",
            str(out),
            "--figure-format",
            "png,svg,pdf",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    for name in (
        "report.md",
        "summary.json",
        "fig3_identification.png",
        "fig4_uncertainty_lambda.png",
        "fig5_ramp_errors.png",
        "fig6_sensitivity.png",
        "fig8_dynamic_errors.png",
    ):
        assert (out / name).is_file(), name
    # the same notation as every other command's figures; every Bode plot has its phase axis
    assert all((out / f"{name}.pdf").read_bytes().startswith(b"%PDF") for name in FIGURES)
    text = {name: svg_text(out / f"{name}.svg") for name in FIGURES}
    for name, content in text.items():
        assert [w for w in FORBIDDEN if w.replace(" ", "") in content] == [], name
        assert (PHASE.replace(" ", "") in content) == (name in BODE), name
    assert "Λ" in text["fig4_uncertainty_lambda"] and "∞" in text["fig6_sensitivity"]
    report = (out / "report.md").read_text()
    assert all(f"({name}.png)" in report for name in FIGURES)
    for case in ("none", "unity", "hinf"):
        with open(out / f"st_{case}.csv") as fh:
            rows = list(csv.reader(fh))
        assert rows[0] == ["frequency_hz", "magnitude_db", "coherence"]
        assert len(rows) > 100


@pytest.mark.slow
def test_full_reproduction_meets_the_paper():
    summary = reproduce.reproduce(quick=False).summary
    assert summary["dynamic_load"]["verdicts_match_fig8"]
    assert summary["ramp"]["rms_order_none_unity_hinf"]
    assert summary["ramp"]["hinf_at_least_25db"]  # paper: 25 dB
    assert summary["ramp"]["unity_improves_less_above_10hz"]
    assert all(a["within_2db"] for a in summary["ramp"]["st_model_agreement"].values())


@pytest.mark.parametrize("w1", ["disturbance", "load"])
def test_default_hinf_designs_beat_no_feedback_in_simulation(w1):
    # the default H-inf designs are stable in MuJoCo at 0.7 and 1.9 kg m^2 and give a
    # smaller RMS tracking error than no torque feedback at both (6 s, the scenario files' length)
    for load in (0.7, 1.9):
        none = reproduce.load_case(f"dynamic_load_{load}_none", 6.0)
        hinf = reproduce.load_case(
            f"dynamic_load_{load}_none", 6.0, **{"controller.torque_feedback": {"hinf": {"w1": w1}}}
        )
        base = simulate(none).metrics
        got = simulate(hinf).metrics
        assert got.stable and not got.diverged, (w1, load)
        assert got.rms_error_rad < base.rms_error_rad, (w1, load)


def test_report_links_the_reproduction_video(quick):
    from jtfsim.experiments import report

    text = report.markdown(quick, ["fig8_dynamic_errors.svg"], "dynamic_load_1.9.mp4")
    assert "[dynamic_load_1.9.mp4](dynamic_load_1.9.mp4)" in text
    assert "![fig8_dynamic_errors](fig8_dynamic_errors.svg)" in text
    assert ".mp4" not in report.markdown(quick, [], None)
