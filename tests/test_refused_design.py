"""A design refused for one case of the ramp experiment fails that case's claims, saying why, and
the experiment goes on (the reproduction's other claims are computed; exit status as for any
claim that fails)."""

import pytest

from jtfsim import assembly
from jtfsim.errors import JtfsimError
from jtfsim.experiments.cases import Durations
from jtfsim.experiments.ramp import RampExperiment
from jtfsim.experiments.section import Context

REASON = "controller.torque_feedback.hinf: the designed Q makes the sampled loop unstable at design loads 0.7 kg m^2"
SHORT = Durations(ramp_s=2.0, dynamic_s=2.0, identification_s=2.0)  # the shortest the estimates take


@pytest.fixture
def refused(monkeypatch):
    """The ramp experiment, short, with every H-inf design refused as the design's own check refuses one."""

    def refuse(scenario, cache=None):
        raise JtfsimError(REASON)

    monkeypatch.setattr(assembly, "hinf_design", refuse)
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
