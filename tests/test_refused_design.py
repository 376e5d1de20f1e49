"""A design refused for one case of the ramp or the dynamic-load experiment fails the claims
computed on that case, saying why, and the experiment goes on (the reproduction's other claims
are computed; exit status as for any claim that fails)."""

import numpy as np
import pytest

from jtfsim import assembly
from jtfsim.errors import JtfsimError
from jtfsim.experiments import claims
from jtfsim.experiments.cases import Durations
from jtfsim.experiments.dynamic import DynamicLoadExperiment
from jtfsim.experiments.ramp import RampExperiment
from jtfsim.experiments.section import Claim, Context
from jtfsim.plots import reproduction

REASON = "controller.torque_feedback.hinf: the designed Q makes the sampled loop unstable at design loads 0.7 kg m^2"
SHORT = Durations(ramp_s=2.0, dynamic_s=2.0, identification_s=2.0)  # the shortest the estimates take


def _refuse_every_design(monkeypatch):
    """Every H-inf design refused as the design's own check refuses one."""

    def refuse(scenario, cache=None):
        raise JtfsimError(REASON)

    monkeypatch.setattr(assembly, "hinf_design", refuse)


@pytest.fixture
def refused(monkeypatch):
    """The ramp experiment, short, with every H-inf design refused."""
    _refuse_every_design(monkeypatch)
    return RampExperiment().run(Context(SHORT, {}, False, lambda step: None))


def test_the_refused_cases_claims_fail_and_say_why(refused):
    claims = {c.id: c for c in refused.claims}
    assert set(claims) == {"a", "b1", "b2", "b3", "c", "g"}
    for cid in ("a", "b3", "c"):  # the claims computed on the H-inf run
        assert claims[cid].holds is False and claims[cid].quantity == f"the H∞ design was refused ({REASON})"
    # the claims on the other runs are computed from them as always
    for cid in ("b1", "b2", "g"):
        assert "refused" not in claims[cid].quantity and claims[cid].holds is not None
    ramp = refused.summary["ramp"]
    assert ramp["refused_designs"] == {"hinf": REASON}
    assert ramp["rms_error_rad"]["hinf"] is None and ramp["rms_error_rad"]["unity"] > 0
    assert set(refused.cases) == {"none", "unity", "identification"}


def test_the_dynamic_loads_refused_cases_claims_fail_and_the_others_are_computed(monkeypatch):
    _refuse_every_design(monkeypatch)  # both H-inf runs (0.7 and 1.9 kg m^2)
    experiment = DynamicLoadExperiment()
    section = experiment.run(Context(SHORT, {}, False, lambda step: None))  # on main: the refusal ended it
    found = {c.id: c for c in section.claims}
    assert set(found) == {"d", "e", "f", "h"}
    for cid in ("d", "f", "h"):  # each is computed on an H-inf run
        assert found[cid].holds is False and found[cid].quantity == f"the H∞ design was refused ({REASON})"
    # (e) is unity's alone: its verdicts, as always
    assert found["e"].quantity.startswith("unity: ") and "refused" not in found["e"].quantity
    dyn = section.summary["dynamic_load"]
    assert dyn["refused_designs"] == {"0.7/hinf": REASON, "1.9/hinf": REASON}
    assert set(dyn["cases"]) == {"0.7/none", "0.7/unity", "1.9/none", "1.9/unity"}
    assert set(section.cases) == {(0.7, "none"), (0.7, "unity"), (1.9, "none"), (1.9, "unity")}
    report = "\n".join(experiment.report_lines(section.summary))
    assert f"| 0.7/hinf | not run: the H∞ design was refused ({REASON}) |" in report
    fig = experiment.figures(section, {})["fig8_dynamic_errors"]
    assert len(fig.axes) == 4  # no H-inf column: neither load's run was made


def _case(stable, rms_mrad):
    return {"stable": stable, "rms_error_rad": 1e-3 * rms_mrad, "diverged": False, "final_time_s": 6.0}


def test_one_refused_run_fails_only_the_claims_computed_on_it():
    """Only the 1.9 kg m^2 design refused: (f) alone reads on it; (d), (e), (h) from their numbers."""
    cases = {
        "0.7/none": _case(True, 6.0),
        "0.7/unity": _case(True, 1.5),  # no JTF's error 4x unity's and 6x H-inf's
        "0.7/hinf": _case(True, 1.0),
        "1.9/none": _case(True, 9.0),
        "1.9/unity": _case(False, 40.0),
    }
    summary = {"dynamic_load": {"cases": cases, "refused_designs": {"1.9/hinf": "infeasible"}}}
    found = {c.id: c for c in claims.dynamic_claims(summary)}
    assert found["f"].holds is False and found["f"].quantity == "the H∞ design was refused (infeasible)"
    assert found["d"].holds is True and found["d"].values["unity_factor"] == pytest.approx(4.0)
    assert found["d"].values["hinf_factor"] == pytest.approx(6.0)
    assert found["e"].holds is True  # stable at 0.7, unstable at 1.9
    assert found["h"].holds is True and found["h"].values["factors"] == pytest.approx([6.0, 9.0])


def _sine(amplitude_mrad):
    t = np.arange(0, 1.0, 1e-3)
    return {"t": t, "reference": 1e-3 * amplitude_mrad * np.sin(2 * np.pi * 5 * t), "theta": np.zeros_like(t)}


def test_fig8_leaves_the_panel_of_a_run_not_made_empty():
    runs = {(0.7, "none"): _sine(2.0), (0.7, "hinf"): _sine(1.0), (1.9, "none"): _sine(3.0)}
    fig = reproduction.fig8_dynamic_errors(runs, dict.fromkeys(runs, "stable"))
    axes = np.array(fig.axes).reshape(2, 2)
    assert axes[1][1].get_title().endswith(": not run") and not axes[1][1].lines
    # the row's scale fits the runs it has (a 5 Hz sine sampled at 1 kHz reaches its peak)
    assert axes[1][0].get_ylim()[1] == pytest.approx(reproduction.CLIP_MARGIN * 3.0, rel=1e-3)


def test_a_claim_on_a_refused_run_fails_whatever_its_own_numbers_say():
    holding = Claim("x", "", "", "computed", "", True, {})
    other = Claim("y", "", "", "computed", "", True, {})
    out = claims.with_refusals([holding, other], {"x": ("0.7/hinf",), "y": ("0.7/none",)}, {"0.7/hinf": "why"})
    assert (out[0].holds, out[0].quantity) == (False, "the H∞ design was refused (why)")
    assert out[1] == other
