"""Predicted attenuation of each cogging and ripple harmonic, per torque feedback (`jtfsim analyze`).

At a constant rotor speed omega a harmonic of n periods per revolution is a rotor torque at
f = n omega / 2 pi; the loop turns it into a tracking error e = G(f) tau with G the full
joint's error per unit rotor torque (`jtfsim.plant.transfer.rotor_torque_response`). Each law
is compared with no torque feedback: attenuation = 20 log10 |G_none / G_law| dB (positive:
less error than without torque feedback). Cogging of amplitude A gives |e| = A |G|; ripple
of fraction f gives |e| = f tau_mean |G| with tau_mean the mean delivered torque. Friction
is nonlinear and not predicted here (the analysis names it as left out).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from jtfsim.controller import DiscreteFilter
from jtfsim.plant.transfer import rotor_torque_response
from jtfsim.scenario import Cogging, Hinf, RampRef, Ripple, Scenario, SumRef


def constant_speeds(scenario: Scenario) -> list[float]:
    """The rotor speeds [rad/s] the reference holds constant: its ramp rates (none for other references)."""
    terms = scenario.reference.terms if isinstance(scenario.reference, SumRef) else [scenario.reference]
    ramps = [t.rate for t in terms if isinstance(t, RampRef)]
    return [abs(sum(ramps))] if ramps and sum(ramps) != 0 else []


def laws(scenario: Scenario, torque_filter: DiscreteFilter | None) -> dict[str, DiscreteFilter | None]:
    """The torque feedbacks compared: none, unity and the scenario's own Q (if it is neither: "hinf" or "scenario")."""
    dt = scenario.control_period_s
    out: dict[str, DiscreteFilter | None] = {"none": None, "unity": DiscreteFilter.gain(1.0, dt)}
    feedback = scenario.controller.torque_feedback
    if feedback not in ("none", "unity") and torque_filter is not None:
        out["hinf" if isinstance(feedback, Hinf) else "scenario"] = torque_filter
    return out


def harmonic_predictions(
    scenario: Scenario, torque_filter: DiscreteFilter | None, speeds: list[float] | None = None
) -> list[dict[str, Any]]:
    """Each configured harmonic at each constant speed: frequency, |G| per law, attenuation per law vs none."""
    speeds = constant_speeds(scenario) if speeds is None else speeds
    rows = []
    compared = laws(scenario, torque_filter)
    nyquist = scenario.controller.rate_hz / 2
    for effect in scenario.plant.effects:
        if not isinstance(effect, Cogging | Ripple):
            continue
        for h in effect.harmonics:
            for omega in speeds:
                f = h.periods_per_rev * omega / (2 * math.pi)
                gains = {
                    name: float(abs(rotor_torque_response(scenario, np.array([f]), q)[0]))
                    for name, q in compared.items()
                }
                row = {
                    "effect": effect.type,
                    "periods_per_rev": h.periods_per_rev,
                    "speed_rad_s": omega,
                    "frequency_hz": f,
                    "below_nyquist": f < nyquist,
                    "error_per_torque_rad_per_nm": gains,
                    "attenuation_db": {name: 20 * math.log10(gains["none"] / g) for name, g in gains.items()},
                }
                if isinstance(effect, Cogging):
                    row["error_amplitude_rad"] = {name: abs(h.amplitude) * g for name, g in gains.items()}
                rows.append(row)
    return rows
