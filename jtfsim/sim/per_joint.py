"""A run's results per joint: the logged columns, each joint's metrics and the mechanism's.

Both engines log, per joint and tick, `JOINT_CHANNELS` (and the disturbance and the plant
effects' channels) and end here (`result`). The one-joint link's columns keep their plain
names (``theta``, ``u``...: the results of every earlier one-joint run); a chain's carry the
joint's number (``theta_1``, ``theta_2``...), each joint gets its own metrics, and the
mechanism's are the worse joint's (`combined`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from jtfsim.controller import UserLaw
from jtfsim.estimation import blas
from jtfsim.sim.channels import CHANNELS, JOINT_CHANNELS, joint_view
from jtfsim.sim.monitor import Ending, Monitor
from jtfsim.sim.result import VERDICT_OF, RunMetrics, RunResult


def columns(joint: int) -> tuple[str, ...]:
    """The time-series columns of a chain's joint `joint` (1-based)."""
    return tuple(f"{name}_{joint}" for name in JOINT_CHANNELS)


def result(setup, monitor: Monitor, ending: Ending, logged: list[dict[str, np.ndarray]], keep_timeseries: bool = True) -> RunResult:
    """A run's result from each joint's logged columns (each at least `ending.ticks` long; the
    JOINT_CHANNELS, ``disturbance`` and the joint's effect channels): both engines end here."""
    # every joint's verdict fits small matrices on one BLAS thread: the limit set and restored
    # once per run (threadpoolctl's Python work), not twice per joint; the fits nest in it
    with blas.one_thread():
        return _result(setup, monitor, ending, logged, keep_timeseries)


def _result(setup, monitor: Monitor, ending: Ending, logged: list[dict[str, np.ndarray]], keep_timeseries: bool) -> RunResult:
    ticks = ending.ticks
    scenario, xml = setup.scenario, setup.mechanism.xml
    if scenario.chain is None:  # the one-joint link: today's columns and metrics
        (own,) = logged
        monitor = replace(monitor, integrates_error=integrates_error(setup, setup.joints[0]))
        timeseries = monitor.timeseries(ticks, **{name: own[name] for name in CHANNELS if name != "t"})
        timeseries.update({name: np.array(own[name][:ticks], dtype=float) for name in own if name not in CHANNELS})
        metrics = monitor.metrics(timeseries, ending)
        return RunResult(scenario, xml, timeseries if keep_timeseries else {}, metrics)
    disturbed = any(j.disturbance.any() for j in setup.joints)
    timeseries = {"t": np.arange(ticks) / monitor.rate_hz}
    for joint, own in enumerate(logged, start=1):
        effects = [name for name in own if name not in (*JOINT_CHANNELS, "disturbance")]
        for name in (*JOINT_CHANNELS, *(("disturbance",) if disturbed else ()), *effects):
            timeseries[f"{name}_{joint}"] = np.array(own[name][:ticks], dtype=float)
    per_joint = tuple(
        replace(monitor, torque_limit=j.scenario.joint_torque_limit, integrates_error=integrates_error(setup, j)).metrics(
            joint_view(timeseries, i), ending
        )
        for i, j in enumerate(setup.joints, start=1)
    )
    kept = timeseries if keep_timeseries else {}
    return RunResult(scenario, xml, kept, combined(per_joint), joint_metrics=per_joint)


def combined(per_joint: tuple[RunMetrics, ...]) -> RunMetrics:
    """The mechanism's metrics: the worse joint's. Unstable if any is, stable only if all are,
    else undetermined; the errors, growth, slowest mode and torques are the largest joint's."""
    flags = [m.stable for m in per_joint]
    stable = False if False in flags else (True if all(flags) else None)
    finite = not any(m.verdict == "non_finite" for m in per_joint)
    growths = [m.growth_rate_per_s for m in per_joint]
    modes = [m.dominant_mode for m in per_joint if m.dominant_mode is not None]
    slowest = [m.slowest_mode for m in per_joint if m.slowest_mode is not None]
    first = per_joint[0]
    return RunMetrics(
        stable=stable,
        diverged=first.diverged,
        verdict=VERDICT_OF[stable] if finite else "non_finite",
        divergence=first.divergence,
        rms_error_rad=max(m.rms_error_rad for m in per_joint),
        max_abs_error_rad=max(m.max_abs_error_rad for m in per_joint),
        growth_rate_per_s=None if None in growths else max(growths),
        dominant_mode=max(modes, key=lambda mode: mode.growth_rate_per_s) if modes else None,
        stability_note="; ".join(f"joint {j}: {m.stability_note}" for j, m in enumerate(per_joint, start=1) if m.stability_note),
        final_time_s=first.final_time_s,
        saturated_fraction=max(m.saturated_fraction for m in per_joint),
        rms_motor_torque=max(m.rms_motor_torque for m in per_joint),
        slowest_mode=max(slowest, key=lambda mode: mode.growth_rate_per_s) if slowest else None,
    )


def error_rms(result: RunResult, joint: int, start_s: float = 0.0) -> float:
    """RMS tracking error of one joint of a chain from `start_s` on [rad] (nan for an empty span)."""
    ts = result.timeseries
    keep = ts["t"] >= start_s
    error = ts[f"reference_{joint}"][keep] - ts[f"theta_{joint}"][keep]
    return float(np.sqrt(np.mean(error**2))) if error.size else math.nan


def integrates_error(setup, joint) -> bool:
    """The joint's own law sums its tracking error (its PID's ki > 0), so the verdict may use that
    integral as the controller holds it; a user's law's internals are its own."""
    return joint.pid.ki > 0 and not isinstance(setup.law, UserLaw)
