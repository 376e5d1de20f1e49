"""The logged channels of a run: their names, units and the per-joint layout of an arm's log.

A joint's run logs CHANNELS; an arm's logs ``t`` and every JOINT_CHANNELS name once per joint
with the joint's suffix (``theta_1``, ``theta_2``). Both engines, the result's tables and
figures and the command line read the layout from here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

# logged per tick, in this order
CHANNELS = ("t", "reference", "theta", "theta_link", "tau_s", "tau_s_measured", "u", "tau_d", "disturbance")
# an arm's, per joint and tick, in this order; the columns are these names with the suffix _1, _2
JOINT_CHANNELS = ("reference", "theta", "theta_link", "tau_s", "tau_s_measured", "u", "tau_d")
UNITS = {
    "t": "s",
    "reference": "rad",
    "theta": "rad",
    "theta_link": "rad",
    "tau_s": "N m",
    "tau_s_measured": "N m",
    "u": "N m",
    "tau_d": "N m",
    "disturbance": "N m",
}
DESCRIPTIONS = {
    "t": "time",
    "reference": "reference angle r",
    "theta": "rotor angle θ (encoder side)",
    "theta_link": "link angle θ_l",
    "tau_s": "sensor torque τ_s",
    "tau_s_measured": "sensor torque as the controller samples it",
    "u": "motor command u",
    "tau_d": "actuator output τ_d",
    "disturbance": "external disturbance τ_ext",
}


def channel_of(column: str) -> tuple[str, int | None]:
    """(channel, joint) of a time-series column: ``theta_2`` -> (``theta``, 2), ``theta`` -> (``theta``, None)."""
    name, _, suffix = column.rpartition("_")
    if name in JOINT_CHANNELS and suffix.isdigit():
        return name, int(suffix)
    return column, None


def joint_view(timeseries: dict[str, np.ndarray], joint: int) -> dict[str, np.ndarray]:
    """One joint's columns under the one-joint channel names (no disturbance logged: zeros)."""
    view = {name: timeseries[f"{name}_{joint}"] for name in JOINT_CHANNELS}
    view["t"] = timeseries["t"]
    view["disturbance"] = timeseries.get(f"disturbance_{joint}", np.zeros_like(timeseries["t"]))
    return {name: view[name] for name in CHANNELS}


def joint_series(result: Any) -> list[tuple[str, str, dict[str, np.ndarray], str]]:
    """(file suffix, title, one-joint time series, verdict) per joint of a `RunResult`: one for
    a joint's run, two for an arm's."""
    name, ts = result.scenario.name, result.timeseries
    if not result.joint_metrics:
        return [("", name, ts, result.metrics.verdict)]
    return [
        (f"_joint{i}", f"{name}, joint {i}", joint_view(ts, i), m.verdict)
        for i, m in enumerate(result.joint_metrics, start=1)
    ]
