"""The sampled closed loop as one state-space system with named inputs and outputs.

The loop the engines run, linearised about the link hanging straight down (gravity as the
stiffness m g r, with ``plant.gravity``), torque limit and encoder quantum left out:

    u_k = C_r(z) r_k - C(z) theta_k + Q(z) (tau_s,k + n_k)

with the 2-DOF PID's reference path C_r(z) and feedback path C(z) sharing their states,
Q(z) on the sampled sensor torque plus the sensor noise n_k, the command held over the tick
and delayed by the actuator (`jtfsim.plant.discrete`), and the external link torque held
over the tick as the engines apply it. The reference path changes only the input matrices:
the poles are those of the feedback loop, whatever the setpoint weights. numpy/scipy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from jtfsim.controller import DiscreteFilter
from jtfsim.plant.discrete import delayed_plant, filter_realisation, shared_realisation
from jtfsim.plant.parameters import JointParameters

INPUTS = ("r", "tau_ext", "sensor_noise")
OUTPUTS = ("theta", "theta_link", "tau_s", "tau_s_measured", "u", "tau_d", "error")


@dataclass(frozen=True)
class SampledLoop:
    """x_{k+1} = a x_k + b w_k, y_k = c x_k + d w_k at the control ticks (w: INPUTS, y: OUTPUTS)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    dt: float
    states: tuple[str, ...]
    inputs: tuple[str, ...] = INPUTS
    outputs: tuple[str, ...] = OUTPUTS


def sampled_loop(
    p: JointParameters,
    feedback: DiscreteFilter,
    reference: DiscreteFilter | None,
    torque_filter: DiscreteFilter | None,
    inputs: bool = True,
) -> SampledLoop:
    """The closed loop of PID (feedback path C(z), reference path C_r(z)) + Q(z) + the sampled plant.

    State order: plant x, the delay line, the PID's states, Q's states (``reference`` None:
    no reference path, r enters nowhere; ``torque_filter`` None: no torque feedback;
    ``inputs`` False: the state matrix is all that is wanted, tau_ext's column stays zero).
    """
    plant = delayed_plant(p, link_torque=inputs)
    q = DiscreteFilter.gain(0.0, p.dt) if torque_filter is None else torque_filter
    ref = DiscreteFilter.from_coefficients([0.0] * len(feedback.den), feedback.den, p.dt)
    a_c, b_c, c_c, d_c = shared_realisation([ref if reference is None else reference, feedback])
    a_q, b_q, c_q, d_q = filter_realisation(q)
    nz, nc, nq = plant.a.shape[0], a_c.shape[0], a_q.shape[0]
    total = nz + nc + nq
    iz, ic, iq = slice(0, nz), slice(nz, nz + nc), slice(nz + nc, total)
    theta, tau_s = plant.c[0:1], plant.c[1:2]

    def state_row(row: np.ndarray) -> np.ndarray:  # a row over the plant states, padded
        out = np.zeros((1, total))
        out[:, iz] = row
        return out

    # u_k = k x_k + k_w w_k: C_r on r, C on -theta, Q on tau_s + n
    k = state_row(-d_c[:, 1:2] @ theta + d_q @ tau_s)
    k[:, ic], k[:, iq] = c_c, c_q
    k_w = np.array([[d_c[0, 0], 0.0, d_q[0, 0]]])

    a = np.zeros((total, total))
    b = np.zeros((total, len(INPUTS)))
    a[iz, iz] = plant.a
    a[iz] += plant.b @ k
    b[iz] = plant.b @ k_w
    b[iz, 1:2] += plant.e
    a[ic, iz] = -b_c[:, 1:2] @ theta
    a[ic, ic] = a_c
    b[ic, 0:1] = b_c[:, 0:1]
    a[iq, iz] = b_q @ tau_s
    a[iq, iq] = a_q
    b[iq, 2:3] = b_q

    link, tau_d = np.zeros((1, nz)), np.zeros((1, nz))
    link[0, plant.states.index("theta_link")] = 1.0
    tau_d[0, plant.states.index("tau_d")] = 1.0
    rows = {
        "theta": (state_row(theta), [0.0, 0.0, 0.0]),
        "theta_link": (state_row(link), [0.0, 0.0, 0.0]),
        "tau_s": (state_row(tau_s), [0.0, 0.0, 0.0]),
        "tau_s_measured": (state_row(tau_s), [0.0, 0.0, 1.0]),
        "u": (k, k_w[0]),
        "tau_d": (state_row(tau_d), [0.0, 0.0, 0.0]),
        "error": (-state_row(theta), [1.0, 0.0, 0.0]),
    }
    c = np.vstack([rows[name][0] for name in OUTPUTS])
    d = np.array([rows[name][1] for name in OUTPUTS], float)
    states = (*plant.states, *(f"pid[{i}]" for i in range(nc)), *(f"q[{i}]" for i in range(nq)))
    return SampledLoop(a, b, c, d, p.dt, states)


def closed_loop_matrix(
    p: JointParameters, pid: DiscreteFilter, torque_filter: DiscreteFilter | None
) -> np.ndarray:
    """State matrix of the sampled loop [plant x; past inputs; PID state; Q state]."""
    return sampled_loop(p, pid, None, torque_filter, inputs=False).a
