"""Claim (g)'s identification uses only what an experimenter has: the rotor's J and b come from the
logs, not from the simulated hardware."""

import dataclasses

import pytest

from jtfsim.experiments import ramp
from jtfsim.experiments.cases import QUICK


@pytest.fixture(scope="module")
def identified():
    case = ramp.identification_case(QUICK)
    return case, ramp.identify_actuator(case)


def test_the_rotor_is_identified_from_the_logs(identified):
    case, fit = identified
    rotor, act = case.scenario.plant.rotor, case.scenario.actuator
    inertia, damping = case.models["rotor"]
    # against the simulated hardware (measured: J +0.39 %, tau_a +0.64 %, T +2.3 %; b is weakly
    # resolved, -30 %, and matters little: b theta' is small against J theta'' above 1 Hz)
    assert inertia == pytest.approx(rotor.inertia, rel=0.02)
    assert fit.time_constant_s == pytest.approx(act.time_constant_s, rel=0.03)
    assert fit.delay_s == pytest.approx(act.delay_s, rel=0.05)


def test_the_identification_does_not_read_the_true_rotor(identified):
    case, fit = identified
    # the same logs under a scenario claiming another rotor: the answer must not move
    wrong = case.scenario.with_values({"plant.rotor.inertia": 0.3, "plant.rotor.damping": 2.0})
    again = ramp.identify_actuator(dataclasses.replace(case, scenario=wrong, estimates={}, models={}))
    assert again.time_constant_s == pytest.approx(fit.time_constant_s, rel=1e-9)
    assert again.delay_s == pytest.approx(fit.delay_s, rel=1e-9)
