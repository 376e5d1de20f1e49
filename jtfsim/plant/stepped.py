"""The linear joint as the MuJoCo engine steps it: the physics step's integrator, not the continuous plant.

`jtfsim.plant.discrete` samples the continuous plant exactly; the engines integrate it with
MuJoCo's ``implicitfast`` step of h = ``simulation.timestep_s`` (docs/model.md §4), and at the
identification's precision the two differ (the step alone moves a fitted actuator lag and delay
by up to a few per cent). Here each physics step is written out as MuJoCo takes it, in the
hinge coordinates q = (theta, phi), phi = theta_l - theta the sensor hinge:

- the rotor receives the actuator's state at the start of the step, a_n (``filterexact``
  without ``actearly``); the actuator then advances exactly over the step,
  a_{n+1} = e^{-h/tau} a_n + (1 - e^{-h/tau}) u(t_n - T), its input read from the delayed
  command history (a zero-order hold at the physics step);
- velocities implicit in the joint dampings, positions semi-implicit:
  (M + h diag(b, c_s)) (v_{n+1} - v_n) = h f(q_n, v_n, a_n), q_{n+1} = q_n + h v_{n+1},
  M = [[J_r + J_l, J_l], [J_l, J_l]], f = [a - b w - K_g theta_l, -k_s phi - c_s phi' - K_g theta_l]
  (gravity linearised about the hanging link as the stiffness K_g = m g r, as everywhere).

Ticks of dt = N h: the command u_k is set at t_k and held. A delay of a whole number of physics
steps is what the engines run; a delay between two (the fit's delay is a free parameter) reads
the two neighbouring commands over the step in the proportions of the continuous filter's hold,
so the model is continuous in the delay and equal to the engine's at every whole step. The
result is a `DelayedPlant` at the ticks in the states of `jtfsim.plant.discrete`, which every
caller of the exactly sampled plant can take instead. numpy only.
"""

from __future__ import annotations

import math

import numpy as np

from jtfsim.errors import JtfsimError
from jtfsim.plant.discrete import PLANT_STATES, DelayedPlant
from jtfsim.plant.parameters import JointParameters
from jtfsim.scenario.timing import is_whole

_WHOLE = 1e-9  # relative: a delay this close to a whole number of steps is that number


def _step_matrices(p: JointParameters, h: float, rotor_stiffness: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One physics step x_{n+1} = phi x_n + g_old u_old + g_new u_new on x = [theta, w, theta_l, w_l, a]
    for a step whose delayed input switches at its start (g_old unused then: the caller splits)."""
    jr, jl, k, c, b, kg = (
        p.rotor_inertia, p.load_inertia, p.sensor_stiffness, p.sensor_damping, p.rotor_damping, p.gravity_stiffness,
    )  # fmt: skip
    mass = np.array([[jr + jl, jl], [jl, jl]])
    implicit = mass + h * np.diag([b, c])
    # f in hinge coordinates as a linear map of (theta, phi, w, phi', a)
    force = np.array(
        [
            [-kg - rotor_stiffness, -kg, -b, 0.0, 1.0],
            [-kg, -k - kg, 0.0, -c, 0.0],
        ]
    )
    dv = h * np.linalg.solve(implicit, force)  # v_{n+1} - v_n
    # hinge state y = (theta, phi, w, phi', a)
    step = np.eye(5)
    step[2:4] += dv
    step[0:2] += h * step[2:4]  # q_{n+1} = q_n + h v_{n+1}
    decay = math.exp(-h / p.time_constant)
    step[4] = 0.0
    step[4, 4] = decay
    # to the plant's states x = [theta, w, theta_l, w_l, a] and back
    to_x = np.array(
        [
            [1, 0, 0, 0, 0],
            [0, 0, 1, 0, 0],
            [1, 1, 0, 0, 0],
            [0, 0, 1, 1, 0],
            [0, 0, 0, 0, 1],
        ],
        float,
    )
    phi = to_x @ step @ np.linalg.inv(to_x)
    return phi, decay, to_x


def stepped_plant(
    p: JointParameters, timestep_s: float, link_torque: bool = False, *, rotor_stiffness: float = 0.0
) -> DelayedPlant:
    """The plant over one control tick as the engine integrates it (module doc), with its delay line.

    ``z = [x; u_{k-1} .. u_{k-L}]``, x the states of `jtfsim.plant.discrete.PLANT_STATES`; rows of
    ``c`` theta and tau_s. No current loop and no link torque input (the identification's model).
    ``rotor_stiffness``: a position-dependent torque's slope on the rotor at the operating point
    [N m/rad] (cogging's ``sum A n cos(n theta_0 + phi)``, which MuJoCo's dcmotor applies from the
    step's start position: explicit, as the gravity term), so the model is the engine's linearised
    step with it too; `JointParameters` leaves cogging out as nonlinear.
    """
    if p.current_loop_hz > 0:
        raise JtfsimError("the stepped plant has no current loop (actuator.unmodelled): use the sampled plant")
    if link_torque:
        raise JtfsimError("the stepped plant has no link torque input: use the sampled plant")
    h = float(timestep_s)
    if not is_whole(p.dt, h):
        raise JtfsimError(f"control period {p.dt:g} s is not a whole number of physics steps of {h:g} s")
    n_steps = round(p.dt / h)
    if p.delay < 0:
        raise JtfsimError(f"actuator delay = {p.delay} s must be >= 0")
    phi, decay, _ = _step_matrices(p, h, rotor_stiffness)
    whole = math.floor(p.delay / h + _WHOLE)
    frac = max(p.delay / h - whole, 0.0) if p.delay / h - whole > _WHOLE else 0.0
    # the filter's input over a step whose delayed command switches a fraction frac into it:
    # the older command for frac h, the newer for the rest (exact for the filter's own hold)
    late = math.exp(-(1.0 - frac) * h / p.time_constant)
    gains = {"old": late * (1.0 - math.exp(-frac * h / p.time_constant)), "new": 1.0 - late}
    lags = 1 + math.ceil((whole + 1) / n_steps)  # u_k .. u_{k-L}
    n = len(PLANT_STATES)
    # x at the end of the tick as a linear map of [x_k, u_k, u_{k-1}, ..., u_{k-L+1}]
    x_map = np.hstack([np.eye(n), np.zeros((n, lags))])
    for j in range(n_steps):
        nxt = phi @ x_map
        for kind, shift in (("new", whole), ("old", whole + 1)):
            # the command read at t_k + j h - shift h: u_{k + floor((j - shift)/N)}
            lag = -math.floor((j - shift) / n_steps)
            nxt[4, n + lag] += gains[kind]
        x_map = nxt
    if decay <= 0:
        raise JtfsimError("actuator time constant must be positive")
    delay_line = lags - 1  # u_{k-1} .. u_{k-L+1} carried as states
    total = n + delay_line
    a = np.zeros((total, total))
    b = np.zeros((total, 1))
    a[:n, :n] = x_map[:, :n]
    b[:n, 0] = x_map[:, n]
    a[:n, n:] = x_map[:, n + 1 :]
    if delay_line:
        b[n, 0] = 1.0
        a[n + 1 :, n : total - 1] = np.eye(delay_line - 1)
    k, cs = p.sensor_stiffness, p.sensor_damping
    c = np.zeros((2, total))
    c[0, 0] = 1.0
    c[1, :4] = [k, cs, -k, -cs]
    return DelayedPlant(a, b, np.zeros((total, 1)), c, n, max(delay_line - 1, 0))
