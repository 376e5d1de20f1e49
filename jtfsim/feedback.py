"""The torque-feedback filter Q(z) a scenario asks for, as a DiscreteFilter at the control rate."""

from __future__ import annotations

from jtfsim import scenario as sc
from jtfsim.filters import DiscreteFilter


def torque_filter(scenario: sc.Scenario) -> DiscreteFilter:
    """Q(z): none -> 0, unity -> 1, {gain}, a continuous {num, den} by Tustin, or the H-inf design."""
    spec, dt = scenario.controller.torque_feedback, scenario.control_period_s
    if spec == "none":
        return DiscreteFilter.gain(0.0, dt)
    if spec == "unity":
        return DiscreteFilter.gain(1.0, dt)
    if isinstance(spec, sc.Gain):
        return DiscreteFilter.gain(spec.gain, dt)
    if isinstance(spec, sc.TransferFunction):
        return DiscreteFilter.from_continuous(spec.num, spec.den, dt)
    from jtfsim.design import design_torque_filter  # synthesis only when asked for

    return design_torque_filter(scenario).q_discrete
