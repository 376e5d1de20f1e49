"""Theorem 1's premise and what stability rests on instead, for one scenario's loop.

Theorem 1 (the paper's §3) treats the load as the perturbation Delta_G = Lambda chi of the
rotor loop and assumes ||Delta_G||_inf << 1. `load_perturbation_peak` measures that norm on
the sampled Q (chi = H Q - 1 with the hold, `plant.transfer.sensitivities`); `error_loop_margins`
the margins of the whole sampled loop (load, Q and PID) broken at the position error: the
effective loop L = 1/S - 1 from S = error/r of `discrete_models.sampled_models`.
"""

from __future__ import annotations

import math

import numpy as np

from jtfsim.controller import DiscreteFilter
from jtfsim.linear import discrete_models
from jtfsim.plant import transfer
from jtfsim.scenario import Scenario

GRID_POINTS = 20000  # log grid to just below Nyquist: resolves the link resonance's peak to 0.05 %
MARGIN_POINTS = 1500  # the state-space loop is evaluated point by point: margins interpolate between


def _grid(scenario: Scenario, points: int = GRID_POINTS) -> np.ndarray:
    return np.geomspace(0.1, 0.499 * scenario.controller.rate_hz, points)


def load_perturbation_peak(scenario: Scenario, torque_filter: DiscreteFilter | None) -> dict[str, float]:
    """max |Lambda chi| over frequency and where it lies (Q = None: no torque feedback, chi = -1)."""
    f = _grid(scenario)
    size = np.abs(transfer.load_response(scenario, f) * transfer.sensitivities(scenario, f, torque_filter).chi)
    i = int(np.argmax(size))
    return {"peak": float(size[i]), "decades": float(np.log10(size[i])), "frequency_hz": float(f[i])}


def error_loop_margins(scenario: Scenario, torque_filter: DiscreteFilter | None) -> dict[str, float | None]:
    """Phase margin, gain crossover and peak sensitivity of the sampled loop broken at the error."""
    import control

    models = discrete_models.sampled_models(scenario, torque_filter)
    loop = models.loop
    error_of_r = loop[loop.output_labels.index("error"), loop.input_labels.index("r")]
    f = _grid(scenario, MARGIN_POINTS)
    w = 2 * np.pi * f
    s = np.squeeze(error_of_r(np.exp(1j * w * scenario.control_period_s)))
    _, pm, _, _, wgc, _ = control.stability_margins(control.FrequencyResponseData(1 / s - 1, w), method="frd")
    peak = int(np.argmax(np.abs(s)))
    return {
        "phase_margin_deg": float(pm) if math.isfinite(pm) else None,
        "crossover_hz": float(wgc / (2 * math.pi)) if math.isfinite(wgc) else None,
        "max_sensitivity_db": float(20 * np.log10(np.abs(s[peak]))),
        "max_sensitivity_hz": float(f[peak]),
    }
