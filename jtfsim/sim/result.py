"""What a run produces: its typed metrics, its time series and the scenario that made them."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from jtfsim.scenario import Scenario


@dataclass(frozen=True)
class RunMetrics:
    """Verdict and error metrics of one run (units in the names; growth None: not measurable)."""

    stable: bool
    diverged: bool
    verdict: str  # "stable", "unstable" or "non_finite" (a numerical failure)
    divergence: str  # why the run ended early, "" if it ran its full duration
    rms_error_rad: float
    max_abs_error_rad: float
    growth_rate_per_s: float | None
    final_time_s: float
    saturated_fraction: float
    rms_motor_torque: float

    def to_json(self) -> dict[str, Any]:
        """Plain data (the layout of metrics.json and of sweep records)."""
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> RunMetrics:
        """The metrics `to_json` wrote (TypeError if `data` is not such a mapping)."""
        if not isinstance(data, dict):
            raise TypeError(f"metrics must be a mapping, not {type(data).__name__}")
        return cls(**data)


@dataclass(eq=False)
class RunResult:
    """One run: the resolved scenario, the compiled model, the time series and the metrics."""

    scenario: Scenario
    model_xml: str
    timeseries: dict[str, np.ndarray]  # CHANNELS (jtfsim.sim.monitor) -> one value per logged tick
    metrics: RunMetrics


@dataclass(frozen=True)
class CaseFailure:
    """A scenario of a batch that MuJoCo raised for: recorded, the other scenarios go on."""

    scenario: Scenario
    error: str
