"""A designed torque-feedback filter Q and its checks, as plain data (JSON round trip, no python-control)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from jtfsim.controller import DiscreteFilter


def continuous_response(num, den, frequency_hz) -> np.ndarray:
    """num(s)/den(s) at s = j 2 pi f, coefficients highest power first."""
    s = 2j * np.pi * np.asarray(frequency_hz, float)
    return np.polyval(num, s) / np.polyval(den, s)


@dataclass(frozen=True)
class LoadCheck:
    """The sampled closed loop of a design's Q at one load: its largest pole and that mode."""

    load_inertia: float  # [kg m^2]
    max_pole_magnitude: float
    growth_rate_per_s: float  # ln|z|/dt of the largest pole
    frequency_hz: float  # of the largest pole

    @property
    def stable(self) -> bool:
        return self.max_pole_magnitude < 1.0

    def to_json(self) -> dict[str, float]:
        return dataclasses.asdict(self)


@dataclass(frozen=True, eq=False)
class TorqueFilterDesign:
    """An H-infinity torque feedback filter: Q(s), its Tustin image Q(z), and what was verified."""

    q_num: tuple[float, ...]  # continuous Q(s), highest power first
    q_den: tuple[float, ...]
    q_discrete: DiscreteFilter  # Tustin at the control rate
    gamma: float  # verified optimum of the synthesis problem (Padé H)
    achieved_norm: float  # of the reduced continuous Q with the exact delay, dense grid
    achieved_norm_pade: float  # same Q, Padé H (what gamma bounds)
    stable: bool
    mismatch: float  # max relative |Q_d - Q_c|/|Q_c| below mismatch_below_hz
    mismatch_below_hz: float
    order: int
    full_order: int
    w1_kind: str  # "disturbance", "load" or "user"
    h_delay_s: float  # delay of the synthesis actuator (actuator delay + half a control period)
    spec: dict[str, Any] = field(default_factory=dict)
    # checked where it is used (hinf/check.py); None: an entry from before designs were checked
    load_checks: tuple[LoadCheck, ...] | None = None  # the sampled loop at each design load
    prewarp_hz: float | None = None  # Q(z) is Tustin prewarped here (None: plain Tustin)
    mismatch_to_nyquist: float | None = None  # max relative |Q_d - Q_c|/|Q_c| up to Nyquist
    discrete_norm: float | None = None  # the objective with Q_d in place of Q_c, up to Nyquist

    @property
    def q_continuous(self) -> dict[str, list[float]]:
        """{num, den} of the continuous filter."""
        return {"num": list(self.q_num), "den": list(self.q_den)}

    def continuous_response(self, frequency_hz) -> np.ndarray:
        """Q(j 2 pi f) of the continuous filter."""
        return continuous_response(self.q_num, self.q_den, frequency_hz)

    def to_json(self) -> dict[str, Any]:
        """Plain data that `from_json` turns back into the same design."""
        qd = self.q_discrete
        return {
            "q_continuous": self.q_continuous,
            "q_discrete": {
                "num": list(qd.num),
                "den": list(qd.den),
                "dt": qd.dt,
                "sos": [list(row) for row in qd.sections] if qd.sections is not None else None,
            },
            "gamma": self.gamma,
            "achieved_norm": self.achieved_norm,
            "achieved_norm_pade": self.achieved_norm_pade,
            "stable": self.stable,
            "mismatch": self.mismatch,
            "mismatch_below_hz": self.mismatch_below_hz,
            "order": self.order,
            "full_order": self.full_order,
            "w1_kind": self.w1_kind,
            "h_delay_s": self.h_delay_s,
            "spec": self.spec,
            "load_checks": None if self.load_checks is None else [c.to_json() for c in self.load_checks],
            "prewarp_hz": self.prewarp_hz,
            "mismatch_to_nyquist": self.mismatch_to_nyquist,
            "discrete_norm": self.discrete_norm,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> TorqueFilterDesign:
        """The design `to_json` wrote (KeyError/TypeError/ValueError if `data` is not one)."""
        qd = data["q_discrete"]
        return cls(
            q_num=tuple(float(x) for x in data["q_continuous"]["num"]),
            q_den=tuple(float(x) for x in data["q_continuous"]["den"]),
            q_discrete=DiscreteFilter(
                tuple(float(x) for x in qd["num"]),
                tuple(float(x) for x in qd["den"]),
                float(qd["dt"]),
                None if qd.get("sos") is None else tuple(tuple(float(x) for x in row) for row in qd["sos"]),
            ),
            gamma=float(data["gamma"]),
            achieved_norm=float(data["achieved_norm"]),
            achieved_norm_pade=float(data["achieved_norm_pade"]),
            stable=bool(data["stable"]),
            mismatch=float(data["mismatch"]),
            mismatch_below_hz=float(data["mismatch_below_hz"]),
            order=int(data["order"]),
            full_order=int(data["full_order"]),
            w1_kind=str(data["w1_kind"]),
            h_delay_s=float(data["h_delay_s"]),
            spec=dict(data["spec"]),
            load_checks=None
            if data.get("load_checks") is None
            else tuple(LoadCheck(**{k: float(v) for k, v in c.items()}) for c in data["load_checks"]),
            prewarp_hz=_optional(data.get("prewarp_hz")),
            mismatch_to_nyquist=_optional(data.get("mismatch_to_nyquist")),
            discrete_norm=_optional(data.get("discrete_norm")),
        )


def _optional(value) -> float | None:
    return None if value is None else float(value)
