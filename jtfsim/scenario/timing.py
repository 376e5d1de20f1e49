"""The scenario's time grid: the physics step, the control period and the actuator delay must nest.

The physics step (`simulation.timestep_s`) lives in the scenario, the control period is
1/`controller.rate_hz`; the period and the actuator delay must be whole numbers of physics
steps (the delay buffer is exact only then), and the delay must fit the actuator's command
history, which spans `ACTUATOR_HISTORY_S` whatever the step.
"""

from __future__ import annotations

import math

ACTUATOR_HISTORY_S = 0.005  # span of the actuator's command history buffer: the longest delay
DEFAULT_TIMESTEP_S = 1.0e-4  # omega_max h <= 0.25 for the default sensor stiffness (docs/model.md §4)
_WHOLE = 1e-9  # relative tolerance of "a whole number of steps"


def is_whole(duration_s: float, timestep_s: float) -> bool:
    """Whether `duration_s` is a whole number of steps of `timestep_s` (to a relative 1e-9)."""
    ratio = duration_s / timestep_s
    return math.isfinite(ratio) and abs(ratio - round(ratio)) <= _WHOLE * max(1.0, ratio)


def whole_steps(duration_s: float, timestep_s: float, what: str) -> int:
    """Physics steps in `duration_s`; ValueError naming `what` and both numbers if not a whole number."""
    ratio = duration_s / timestep_s
    if not is_whole(duration_s, timestep_s):
        raise ValueError(
            f"{what} = {duration_s:g} s is not a whole number of physics steps "
            f"(simulation.timestep_s = {timestep_s:g} s gives {ratio:.6g})"
        )
    return round(ratio)


def history_samples(timestep_s: float) -> int:
    """Samples of the actuator's command history at this physics step."""
    return max(1, round(ACTUATOR_HISTORY_S / timestep_s))


def check_time_grid(timestep_s: float, control_period_s: float, delay_s: float) -> None:
    """ValueError naming the field if the period or the delay does not nest in the physics step."""
    whole_steps(control_period_s, timestep_s, "control period 1/controller.rate_hz")
    samples = history_samples(timestep_s)
    buffer_s = samples * timestep_s
    if delay_s > buffer_s * (1 + _WHOLE):
        raise ValueError(
            f"actuator.delay_s = {delay_s:g} s exceeds the actuator history buffer "
            f"nsample x simulation.timestep_s = {samples} x {timestep_s:g} s = {buffer_s:g} s"
        )
    whole_steps(delay_s, timestep_s, "actuator.delay_s")


def check_whole_ticks(period_s: float, rate_hz: float, what: str) -> None:
    """ValueError naming `what` and the nearest valid periods unless `period_s` is a whole number
    of control ticks: a signal periodic over a fraction of a tick never repeats at the ticks, so
    averaging it period by period would mix in leakage that passes for the plant's response."""
    if is_whole(period_s, 1.0 / rate_hz):
        return
    ticks = period_s * rate_hz
    nearest = [n / rate_hz for n in (math.floor(ticks), math.ceil(ticks)) if n >= 1]
    raise ValueError(
        f"{what} = {period_s:.12g} s is {ticks:.6g} control ticks at controller.rate_hz = {rate_hz:g} Hz; "
        f"a period must be a whole number of ticks: the nearest are {' and '.join(f'{p:.12g} s' for p in nearest)}"
    )
