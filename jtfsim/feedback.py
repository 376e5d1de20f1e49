"""What a scenario asks of the controller: the PID gains and the torque-feedback filter Q(z)."""

from __future__ import annotations

from pathlib import Path

from jtfsim import scenario as sc
from jtfsim.controller import PidGains
from jtfsim.errors import JtfsimError
from jtfsim.filters import DiscreteFilter


def pid_gains(scenario: sc.Scenario) -> PidGains:
    """The discrete PID of a scenario, at its control period."""
    pid = scenario.controller.pid
    return PidGains(pid.kp, pid.ki, pid.kd, pid.derivative_filter_hz, scenario.control_period_s)


def torque_filter(scenario: sc.Scenario, cache_dir: str | Path | None = None) -> DiscreteFilter:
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
    from jtfsim.design import design_torque_filter  # synthesis (python-control) only when asked for

    design = design_torque_filter(scenario, cache_dir)
    if not design.stable:
        raise JtfsimError("controller.torque_feedback.hinf: the designed Q is unstable; change w1/w2")
    return design.q_discrete
