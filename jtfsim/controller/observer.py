"""Laws that add an observer's estimate to the PID: u = PID(r - theta) + d_hat, clipped.

The observer is a discrete state-space system (`Compensator`) from w_k = (u_{k-1}, theta_k,
tau_s,k) to d_hat_k: the command it sees is the previous tick's (the one the plant has
responded to by tick k; u_k is not known until d_hat_k is), clipped as applied. `pid_dob`
(a disturbance observer on the rotor's nominal model) and `pid_kalman` (a steady-state
Kalman filter) are both this law with their own compensator (`jtfsim.plant.observers`
designs them). The PID is `JointController` with unity Q fed d_hat in place of tau_s, so its
anti-windup sees the whole command as pid_jtf's does; without a compensator (a DOB of
bandwidth 0, a Kalman law with compensation off) the kernel is pid_jtf's with Q = 0, so the
run is the no-torque-feedback run bit for bit. numpy only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from jtfsim.controller.filters import DiscreteFilter
from jtfsim.controller.joint import JointController, VectorController
from jtfsim.controller.law import Realisation
from jtfsim.controller.pid import PidGains
from jtfsim.controller.pid_jtf import PidJtf

#: the compensator's inputs, in this order
COMPENSATOR_INPUTS = ("u_previous", "theta", "tau_s")


@dataclass(frozen=True, eq=False)
class Compensator:
    """s_{k+1} = a s_k + b w_k, d_hat_k = c s_k + d w_k, w = (u_{k-1}, theta_k, tau_s,k)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray  # one row
    d: np.ndarray  # one row

    def rest_state(self, theta: float) -> np.ndarray:
        """The state at rest at angle `theta` with no command and no sensor torque (constant inputs)."""
        n = self.a.shape[0]
        return np.linalg.solve(np.eye(n) - self.a, self.b @ np.array([0.0, theta, 0.0]))


def _terms(row: list[float], names: list[str]) -> str:
    return " + ".join(f"{value!r} * {name}" for value, name in zip(row, names, strict=True)) or "0.0"


def unrolled_step(compensator: Compensator):
    """The compensator's tick as one generated Python function of plain floats:
    ``f(u_prev, theta, tau_s, s_0, .., s_n-1) -> (d_hat, s_0', .., s_n-1')``.

    Each output is one expression, inputs first, then the states, with the matrices' entries as
    exact float literals (repr round-trips): a Kalman filter's 7 states cost 80 multiply-adds a
    tick, and a loop over rows and columns costs about three times the arithmetic in the
    interpreter's overhead (measured), where the tick is MuJoCo's 10 physics steps.
    """
    n = compensator.a.shape[0]
    states = [f"s{i}" for i in range(n)]
    inputs = ["u_prev", "theta", "tau_s"]
    names = inputs + states
    rows = [[*compensator.d.reshape(-1).tolist(), *compensator.c.reshape(-1).tolist()]]
    rows += [[*b, *a] for a, b in zip(compensator.a.tolist(), compensator.b.tolist(), strict=True)]
    body = ",\n        ".join(_terms(row, names) for row in rows)
    source = f"def step({', '.join(names)}):\n    return (\n        {body},\n    )\n"
    namespace: dict = {}
    exec(compile(source, f"<compensator step, {n} states>", "exec"), namespace)  # noqa: S102 - numbers only
    return namespace["step"]


class CompensatedKernel:
    """One joint's per-tick law: d_hat from the compensator, then the PID with d_hat added."""

    __slots__ = ("_pid", "limit", "_step", "_s", "_rest", "_u")

    def __init__(self, pid: PidGains, compensator: Compensator, limit: float, step=None):
        self._pid = JointController(pid, DiscreteFilter.gain(1.0, pid.dt), limit)
        self.limit = limit
        self._step = unrolled_step(compensator) if step is None else step
        self._rest = compensator.rest_state
        self._s: tuple[float, ...] = (0.0,) * compensator.a.shape[0]
        self._u = 0.0

    def preset(self, reference: float, theta: float, integral: float, derivative: float) -> None:
        """The PID's bumpless start; the observer at rest at `theta` (its estimate starts near 0)."""
        self._pid.preset(reference, theta, integral, derivative)
        self._s = tuple(self._rest(theta).tolist())

    def update(self, reference: float, theta: float, tau_s: float) -> float:
        """One tick: d_hat_k from (u_{k-1}, theta_k, tau_s,k), then u_k = PID + d_hat_k, clipped."""
        d_hat, *s = self._step(self._u, theta, tau_s, *self._s)
        self._s = s
        self._u = u = self._pid.update(reference, theta, d_hat)
        return u


@dataclass(frozen=True, eq=False)
class PidCompensated:
    """PID + an observer's estimate (``compensator`` None: the PID alone, pid_jtf with Q = 0)."""

    pid: PidGains
    compensator: Compensator | None
    torque_limit: float
    name: str = "pid_dob"

    def _bare(self) -> PidJtf:
        return PidJtf(self.pid, DiscreteFilter.gain(0.0, self.pid.dt), self.torque_limit)

    def kernel(self):
        """A fresh per-tick law (plain floats)."""
        if self.compensator is None:
            return self._bare().kernel()
        # the step is generated afresh (well under a millisecond), so the law holds only arrays and
        # pickles to a worker process like any other
        return CompensatedKernel(self.pid, self.compensator, self.torque_limit)

    @classmethod
    def lanes(cls, laws: Sequence[PidCompensated]):
        """Many laws as array lanes (`CompensatedLanes`), each bit-identical to its `kernel()`; laws
        without a compensator run as pid_jtf's vectorised lanes."""
        if all(law.compensator is None for law in laws):
            return PidJtf.lanes([law._bare() for law in laws])
        return CompensatedLanes(laws)

    def realisation(self) -> Realisation:
        """States: the PID's, the compensator's, then u_{k-1}; inputs (r, theta, tau_s)."""
        bare = self._bare().realisation()
        if self.compensator is None:
            return bare
        comp = self.compensator
        n_p, n_s = bare.a.shape[0], comp.a.shape[0]
        n = n_p + n_s + 1
        iu = n - 1
        # u_k = c_u X_k + d_u v_k, X = [pid; s; u_{k-1}], v = (r, theta, tau_s)
        c_u = np.zeros((1, n))
        c_u[0, :n_p], c_u[0, n_p:iu], c_u[0, iu] = bare.c[0], comp.c.reshape(-1), comp.d.reshape(-1)[0]
        d_u = bare.d.copy()
        d_u[0, 1:] += comp.d.reshape(-1)[1:]
        a = np.zeros((n, n))
        b = np.zeros((n, 3))
        a[:n_p, :n_p], b[:n_p] = bare.a, bare.b
        a[n_p:iu, n_p:iu] = comp.a
        a[n_p:iu, iu] = comp.b[:, 0]
        b[n_p:iu, 1:] = comp.b[:, 1:]
        a[iu], b[iu] = c_u[0], d_u[0]
        states = (*bare.states, *(f"{self.name}[{i}]" for i in range(n_s)), "u[k-1]")
        return Realisation(a, b, c_u, d_u, self.pid.dt, states)


class CompensatedLanes:
    """`CompensatedKernel` over arrays: one lane per law, compensators padded to one size.

    Each lane's output and next state are summed in the generated kernel's order (inputs, then
    states, one column at a time), so each lane is bit-identical to its kernel; padded entries are
    zeros that add exact zeros, and a lane without a compensator is one of zeros (d_hat = 0, the
    value its bare kernel adds with Q = 0). The PID is `VectorController` with unity Q fed d_hat.
    """

    def __init__(self, laws: Sequence[PidCompensated]):
        comps = [law.compensator for law in laws]
        width = max((c.a.shape[0] for c in comps if c is not None), default=0)
        table = np.zeros((len(laws), width + 1, 3 + width))  # rows: d_hat, states; columns: w, states
        for lane, c in enumerate(comps):
            if c is not None:
                n = c.a.shape[0]
                table[lane, 0, :3], table[lane, 0, 3 : 3 + n] = c.d.reshape(-1), c.c.reshape(-1)
                table[lane, 1 : 1 + n, :3], table[lane, 1 : 1 + n, 3 : 3 + n] = c.b, c.a
        self._columns = [table[:, :, j].copy() for j in range(3 + width)]
        self._comps = comps
        self._pid = VectorController(
            [law.pid for law in laws], [DiscreteFilter.gain(1.0, law.pid.dt) for law in laws],
            [law.torque_limit for law in laws],
        )
        self.limit = self._pid.limit
        self._s = np.zeros((len(laws), width))
        self._u = np.zeros(len(laws))
        self.at_limit = np.zeros(len(laws), bool)

    def preset(self, lane: int, reference: float, theta: float, integral: float, derivative: float) -> None:
        """Lane `lane`'s bumpless start (`CompensatedKernel.preset`)."""
        self._pid.preset(lane, reference, theta, integral, derivative)
        comp = self._comps[lane]
        if comp is not None:
            self._s[lane, : comp.a.shape[0]] = comp.rest_state(theta)

    def update(self, reference: np.ndarray, theta: np.ndarray, tau_s: np.ndarray) -> np.ndarray:
        """One tick for every lane: d_hat and the next states, then the PID with d_hat, clipped."""
        columns, s = self._columns, self._s
        acc = columns[0] * self._u[:, None]
        acc = acc + columns[1] * theta[:, None]
        acc = acc + columns[2] * tau_s[:, None]
        for j in range(s.shape[1]):
            acc = acc + columns[3 + j] * s[:, j : j + 1]
        self._s = acc[:, 1:]
        u = self._pid.update(reference, theta, acc[:, 0].copy())
        self.at_limit = self._pid.at_limit
        self._u = u.copy()
        return u
