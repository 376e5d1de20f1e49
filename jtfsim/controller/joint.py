"""The joint controller, u = PID(r - theta) + Q(z) tau_s clipped to the torque limit, in two kernels.

`JointController` runs one joint on plain Python floats (the single-run engine calls it
once per tick, where numpy's per-call overhead would cost more than the arithmetic);
`VectorController` runs many joints as array lanes (the lockstep engine). They sit side by
side so their arithmetic can be compared line by line: each lane of the vector kernel is
bit-identical to a scalar controller with the same gains and filter (tested). numpy only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from jtfsim.controller import compiled_lanes
from jtfsim.controller.filters import DiscreteFilter, SosRunner
from jtfsim.controller.pid import PidGains


class JointController:
    """u = PID(r - theta) + Q tau_s, clipped to +-torque_limit.

    PID (pid.py): proportional on b r - y, Tustin integral of r - y with clamping
    anti-windup (the integrator holds while the output is saturated and the error pushes
    further into the limit), derivative of c r - y through a first-order filter. Kept in
    one method because it runs once per tick inside the simulation loop, where each
    Python call costs.
    """

    __slots__ = (
        "kp",
        "limit",
        "_p_weight",
        "_d_weight",
        "_half_ki_dt",
        "_a",
        "_g",
        "_q",
        "_q_gain",
        "_integral",
        "_derivative",
        "_last_error",
        "_last_v",
        "_started",
    )

    def __init__(self, gains: PidGains, torque_filter: DiscreteFilter, torque_limit: float):
        self.kp = gains.kp
        self.limit = torque_limit
        self._p_weight, self._d_weight = gains.p_weight, gains.d_weight
        self._half_ki_dt = 0.5 * gains.ki * gains.dt
        self._a, self._g = gains.derivative_coefficients
        # a constant Q (none, unity, gain) is a multiplication, not a filter call
        self._q_gain = torque_filter.num[0] if torque_filter.order == 0 else None
        self._q = SosRunner(torque_filter)
        self.reset()

    def reset(self) -> None:
        self._q.reset()
        self._integral = 0.0
        self._derivative = 0.0
        self._last_error = 0.0
        self._last_v = 0.0
        self._started = False

    @property
    def integral(self) -> float:
        return self._integral

    def preset(self, reference: float, theta: float, integral: float, derivative: float) -> None:
        """Start in a given state (a bumpless start on a moving reference)."""
        self._last_v, self._last_error, self._started = (
            self._d_weight * reference - theta,
            reference - theta,
            True,
        )
        self._integral, self._derivative = integral, derivative

    def coefficients(self) -> tuple[tuple[float, ...], tuple[tuple[float, ...], ...]]:
        """What a compiled tick needs to run this controller's arithmetic: (kp, p_weight,
        d_weight, half_ki_dt, a, g, Q's input gain, limit) and Q's sections as (b0, b1, b2,
        a1, a2) rows (none for a constant Q, which is its input gain alone)."""
        constant = self._q_gain is not None
        gain = self._q_gain if constant else self._q.gain
        return (self.kp, self._p_weight, self._d_weight, self._half_ki_dt, self._a, self._g, gain, self.limit), (
            () if constant else self._q.sections()
        )

    def state(self) -> tuple[float, float, float, float, bool]:
        """(integral, derivative, last error, last v, started): where the next `update` starts from."""
        return self._integral, self._derivative, self._last_error, self._last_v, self._started

    def update(self, reference: float, theta: float, tau_s: float) -> float:
        """One control tick from the measured rotor angle and sensor torque."""
        error = reference - theta
        v = self._d_weight * reference - theta  # what the derivative acts on
        if not self._started:  # no derivative kick on the first sample
            self._last_v, self._last_error, self._started = v, error, True
        self._derivative = derivative = self._a * self._derivative + self._g * (v - self._last_v)
        self._last_v = v
        step = self._half_ki_dt * (error + self._last_error)
        self._last_error = error
        u = self.kp * (self._p_weight * reference - theta) + self._integral + step + derivative
        u += tau_s * self._q_gain if self._q_gain is not None else self._q.update(tau_s)
        limit = self.limit
        if u > limit:
            if step < 0:
                self._integral += step
            return limit
        if u < -limit:
            if step > 0:
                self._integral += step
            return -limit
        self._integral += step
        return u


class VectorController:
    """`JointController` over arrays: one lane per scenario, per-lane gains and Q filters.

    The arithmetic is the scalar controller's, operation for operation, so each lane is
    bit-identical to a scalar controller with the same gains and filter.
    """

    def __init__(self, gains: Sequence[PidGains], filters: Sequence[DiscreteFilter], limits: Sequence[float]):
        n = len(gains)
        if not n == len(filters) == len(limits):
            raise ValueError(f"{n} gains, {len(filters)} filters and {len(limits)} limits: need one each")
        self.kp = np.array([g.kp for g in gains], float)
        self._p_weight = np.array([g.p_weight for g in gains], float)
        self._d_weight = np.array([g.d_weight for g in gains], float)
        self.limit = np.array(limits, float)
        self._negative_limit = -self.limit
        self._half_ki_dt = np.array([0.5 * g.ki * g.dt for g in gains], float)
        coefficients = np.array([g.derivative_coefficients for g in gains], float).reshape(n, 2)
        self._a, self._g = coefficients[:, 0].copy(), coefficients[:, 1].copy()
        # constant Q (none, unity, gain): one multiplication, as in the scalar controller
        constant = np.array([f.order == 0 for f in filters], bool)
        self._q_gain = np.array([f.num[0] if f.order == 0 else 1.0 for f in filters], float)
        self._sos_lanes = np.flatnonzero(~constant)
        self._all_sos = bool(self._sos_lanes.size == n)
        sections = [filters[i].sos() for i in self._sos_lanes]
        n_sections = max((s.shape[0] for s in sections), default=0)
        # shorter cascades are padded with identity sections (b0 = 1), exact for finite input
        padded = np.zeros((n_sections, self._sos_lanes.size, 6))
        padded[:, :, 0] = 1.0
        for lane, sos in enumerate(sections):
            padded[: sos.shape[0], lane] = sos
        # (section, coefficient b0 b1 b2 a1 a2, SOS lane); the numpy path reads rows of it
        self._coefficients = np.ascontiguousarray(padded[:, :, [0, 1, 2, 4, 5]].transpose(0, 2, 1))
        self._sections = [tuple(self._coefficients[s]) for s in range(n_sections)]
        # the compiled path (jtfsim.controller.compiled_lanes): per-lane constants, each lane's SOS lane or -1
        self._kernel = compiled_lanes.kernel()
        self._gains = np.column_stack(
            [self.kp, self._p_weight, self._d_weight, self._half_ki_dt, self._a, self._g, self._q_gain,
             self.limit, self._negative_limit]
        )
        self._sos_of = np.full(n, -1, np.int64)
        self._sos_of[self._sos_lanes] = np.arange(self._sos_lanes.size)
        self.reset()

    def reset(self) -> None:
        n = self.kp.size
        self._integral = np.zeros(n)
        self._derivative = np.zeros(n)
        self._last_error = np.zeros(n)
        self._last_v = np.zeros(n)
        self._filter_state = np.zeros((len(self._sections), 2, self._sos_lanes.size))  # (z1, z2) per section
        self._state = [tuple(z) for z in self._filter_state]
        self._fresh = np.ones(n, bool)  # lanes whose first sample is still to come
        self.at_limit = np.zeros(n, bool)  # lanes whose last output reached +-limit
        self._any_fresh = True

    def preset(self, lane: int, reference: float, theta: float, integral: float, derivative: float) -> None:
        """Start lane `lane` in a given state (`JointController.preset`)."""
        self._last_v[lane] = self._d_weight[lane] * reference - theta
        self._last_error[lane] = reference - theta
        self._integral[lane], self._derivative[lane] = integral, derivative
        self._fresh[lane] = False
        self._any_fresh = bool(self._fresh.any())

    @property
    def integral(self) -> np.ndarray:
        return self._integral

    def update(self, reference: np.ndarray, theta: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        """One control tick for every lane: u = PID(r - theta) + Q tau_s, clipped."""
        if self._kernel is not None:  # the same operations, compiled; the state updated in place
            u = np.empty(self.kp.size)
            self._kernel(
                reference, theta, tau_s, self._gains, self._sos_of, self._coefficients, self._filter_state,
                self._integral, self._derivative, self._last_error, self._last_v, self._fresh, self.at_limit, u,
            )
            return u
        error = reference - theta
        v = self._d_weight * reference - theta  # what the derivative acts on
        if self._any_fresh:  # no derivative kick on the first sample
            self._last_v = np.where(self._fresh, v, self._last_v)
            self._last_error = np.where(self._fresh, error, self._last_error)
            self._fresh[:], self._any_fresh = False, False
        self._derivative = derivative = self._a * self._derivative + self._g * (v - self._last_v)
        self._last_v = v
        step = self._half_ki_dt * (error + self._last_error)
        self._last_error = error
        u = self.kp * (self._p_weight * reference - theta) + self._integral + step + derivative
        q = tau_s * self._q_gain
        if self._sections:
            y = q if self._all_sos else q[self._sos_lanes]
            for (b0, b1, b2, a1, a2), (z1, z2) in zip(self._sections, self._state, strict=True):
                out = b0 * y + z1
                z1[:] = b1 * y - a1 * out + z2
                z2[:] = b2 * y - a2 * out
                y = out
            if self._all_sos:
                q = y
            else:
                q[self._sos_lanes] = y
        u += q
        # the common tick: no lane at its limit (u == limit counts, as in the run's limit-cycle test)
        at_high, at_low = u >= self.limit, u <= self._negative_limit
        self.at_limit = at_limit = at_high | at_low
        if not at_limit.any():
            self._integral = self._integral + step
            return u
        high, low = u > self.limit, u < self._negative_limit
        # clamping anti-windup: hold the integrator while saturated and the error pushes further
        hold = (high & ~(step < 0)) | (low & ~(step > 0))
        self._integral = np.where(hold, self._integral, self._integral + step)
        u[high] = self.limit[high]
        u[low] = self._negative_limit[low]
        return u
