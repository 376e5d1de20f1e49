"""The sampled closed loop that the simulation runs: exact discretisation, poles, margins, boundaries.

PID C(z) + positive torque feedback Q(z) + the continuous plant (rotor, sensor spring, link,
actuator lag) behind a zero-order hold and the exact input delay, discretised exactly (matrix
exponential, and state augmentation for the fractional part of the delay; no Padé). Its poles
decide stability. Signs: rotor ``J_r th'' = tau_d - tau_s - b th'``, sensor
``tau_s = k_s (th - th_l) + c_s (th' - th_l')``, link ``J_l th_l'' = tau_s - m g r th_l``
(gravity linearised about hanging straight down, only with ``plant.gravity``), control
``u_k = PID(r_k - th_k) + Q(z) tau_s,k`` (docs/model.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize

from jtfsim.controller import DiscreteFilter, PidGains
from jtfsim.errors import JtfsimError
from jtfsim.plant.actuator import split_delay
from jtfsim.plant.parameters import JointParameters, joint_parameters
from jtfsim.scenario import Scenario


def continuous_plant(p: JointParameters, rigid_rotor_only: bool = False):
    """(A, B, C) of the plant, input u into the actuator lag, outputs [theta, tau_s]."""
    if rigid_rotor_only:  # x = [theta, omega, tau_d]: the paper's C H M loop
        a = np.array(
            [
                [0.0, 1.0, 0.0],
                [0.0, -p.rotor_damping / p.rotor_inertia, 1.0 / p.rotor_inertia],
                [0.0, 0.0, -1.0 / p.time_constant],
            ]
        )
        b = np.array([[0.0], [0.0], [1.0 / p.time_constant]])
        c = np.array([[1.0, 0.0, 0.0]])
        return a, b, c
    jr, jl, k, cs = p.rotor_inertia, p.load_inertia, p.sensor_stiffness, p.sensor_damping
    # x = [theta, omega, theta_l, omega_l, tau_d]
    a = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [-k / jr, -(cs + p.rotor_damping) / jr, k / jr, cs / jr, 1.0 / jr],
            [0.0, 0.0, 0.0, 1.0, 0.0],
            [k / jl, cs / jl, -(k + p.gravity_stiffness) / jl, -cs / jl, 0.0],
            [0.0, 0.0, 0.0, 0.0, -1.0 / p.time_constant],
        ]
    )
    b = np.array([[0.0], [0.0], [0.0], [0.0], [1.0 / p.time_constant]])
    c = np.array([[1.0, 0.0, 0.0, 0.0, 0.0], [k, cs, -k, -cs, 0.0]])
    return a, b, c


def _hold_integrals(a: np.ndarray, b: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(e^{A t}, int_0^t e^{A s} ds B) from one matrix exponential."""
    n, m = b.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = a, b
    e = linalg.expm(big * t)
    return e[:n, :n], e[:n, n:]


def sampled_plant(p: JointParameters, rigid_rotor_only: bool = False):
    """Exact ZOH discretisation with the input delay T = d dt + f, 0 <= f < dt.

    On [t_k, t_k + f) the plant sees u_{k-d-1}, on [t_k + f, t_k + dt) it sees u_{k-d}, so
    x_{k+1} = Phi x_k + G_old u_{k-d-1} + G_new u_{k-d}. Returns (Phi, G_old, G_new, C, d).
    ``rigid_rotor_only``: the rotor and actuator alone (the paper's H M), output theta.
    """
    a, b, c = continuous_plant(p, rigid_rotor_only)
    d, f = split_delay(p.delay, p.dt)
    phi, g_new = _hold_integrals(a, b, p.dt - f)
    e_f, g_f = _hold_integrals(a, b, f)
    return phi @ e_f, phi @ g_f, g_new, c, d


def _filter_ss(filt: DiscreteFilter):
    """Discrete (A, B, C, D) of a DiscreteFilter (controllable canonical form).

    The realisation of scipy.signal.tf2ss, element for element (num and den share a length
    and den[0] = 1), without importing scipy.signal.
    """
    if filt.order == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[filt.num[0]]])
    num, den = np.asarray(filt.num, float), np.asarray(filt.den, float)
    n = filt.order
    a = np.vstack([-den[None, 1:], np.eye(n - 1, n)])
    c = (num[1:] - num[0] * den[1:])[None, :]
    return a, np.eye(n, 1), c, np.array([[num[0]]])


def closed_loop_matrix(
    p: JointParameters,
    pid: DiscreteFilter,
    torque_filter: DiscreteFilter | None,
) -> np.ndarray:
    """State matrix of the sampled loop [plant x; past inputs; PID state; Q state] (r = 0)."""
    phi, g_old, g_new, c_p, d = sampled_plant(p)
    n = phi.shape[0]
    a_c, b_c, c_c, d_c = _filter_ss(pid)
    q = DiscreteFilter.gain(0.0, p.dt) if torque_filter is None else torque_filter
    a_q, b_q, c_q, d_q = _filter_ss(q)
    nc, nq, nu = a_c.shape[0], a_q.shape[0], d + 1
    theta, tau_s = c_p[0:1], c_p[1:2]
    # u_k = kx x + kc [xi_C; xi_Q]: PID on e = -theta, positive feedback of tau_s through Q
    kx = -d_c @ theta + d_q @ tau_s
    kc = np.hstack([c_c, c_q])
    total = n + nu + nc + nq
    big = np.zeros((total, total))
    ix, ic = slice(0, n), slice(n + nu, total)

    def u_row():  # row vector giving u_k in terms of the whole state
        row = np.zeros((1, total))
        row[:, ix], row[:, ic] = kx, kc
        return row

    # x_{k+1} = Phi x + G_old U[d] + G_new (u_k if d == 0 else U[d-1]); U = [u_{k-1} .. u_{k-d-1}]
    big[ix, ix] = phi
    big[ix, n + d] += g_old[:, 0]
    if d == 0:
        big[ix, :] += g_new @ u_row()
    else:
        big[ix, n + d - 1] += g_new[:, 0]
    big[n, :] = u_row()[0]
    for i in range(1, nu):
        big[n + i, n + i - 1] = 1.0
    # controller states driven by theta (PID, through -1) and tau_s (Q)
    big[n + nu : n + nu + nc, ix] = -b_c @ theta
    big[n + nu : n + nu + nc, n + nu : n + nu + nc] = a_c
    big[n + nu + nc :, ix] = b_q @ tau_s
    big[n + nu + nc :, n + nu + nc :] = a_q
    return big


@dataclass(frozen=True)
class ClosedLoop:
    """Poles of the sampled closed loop and its dominant mode."""

    load_inertia: float
    poles: np.ndarray  # z-plane
    max_pole_magnitude: float
    stable: bool
    dominant_pole: complex
    dominant_frequency_hz: float
    growth_rate_per_s: float  # ln|z_dom|/dt: > 0 grows, < 0 decays
    dt: float


def closed_loop(
    scenario: Scenario, torque_filter: DiscreteFilter | None, load_inertia: float | None = None
) -> ClosedLoop:
    """Sampled closed loop of PID + Q + the full plant (exact delay), at the scenario's or a given load.

    ``torque_filter`` is the Q the loop runs (None: no torque feedback); pass the scenario's
    own (`jtfsim.setup.compile(scenario).torque_filter`) to analyse what it simulates.
    The dominant pole is the one of largest |z| (ties: the oscillatory one). No pole is
    excluded: the PID integrator and the rigid-body modes are all closed through the position
    loop, so a pole near z = 1 is a real slow mode of the loop and counts like any other; the
    delay-buffer poles sit at z = 0 and never dominate.
    """
    p = joint_parameters(scenario, load_inertia)
    if torque_filter is not None and abs(torque_filter.dt - p.dt) > 1e-12 * p.dt:
        raise JtfsimError(f"torque filter dt = {torque_filter.dt} s differs from the control period {p.dt} s")
    pid = PidGains.from_scenario(scenario).transfer_function()
    poles = np.linalg.eigvals(closed_loop_matrix(p, pid, torque_filter))
    return _summarise(poles, p)


def _summarise(poles: np.ndarray, p: JointParameters) -> ClosedLoop:
    mags = np.abs(poles)
    top = mags.max()
    # among poles within 1e-9 of the largest magnitude prefer the one with positive imaginary part
    near = np.flatnonzero(mags >= top * (1 - 1e-9))
    dom = poles[near[np.argmax(poles[near].imag)]]
    frequency = abs(np.angle(dom)) / (2 * math.pi * p.dt)
    growth = math.log(max(abs(dom), 1e-300)) / p.dt
    return ClosedLoop(
        load_inertia=p.load_inertia,
        poles=poles,
        max_pole_magnitude=float(top),
        stable=bool(top < 1.0),
        dominant_pole=complex(dom),
        dominant_frequency_hz=float(frequency),
        growth_rate_per_s=float(growth),
        dt=p.dt,
    )


# --- margins -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Margins:
    """Classical margins of the PID loop C H M (sampled, exact delay), from `control.stability_margins`."""

    gain_margin: float  # factor by which the loop gain may rise (inf if no -180 deg crossing)
    gain_margin_db: float
    phase_margin_deg: float
    crossover_hz: float  # gain crossover |L| = 1
    phase_crossover_hz: float  # -180 deg crossing that sets the gain margin (nan if none)


def rotor_plant(p: JointParameters):
    """The paper's P = H M sampled exactly: PID output v_k to the rotor angle theta_k (rigid rotor)."""
    import control  # the margins only: poles and stability boundaries need no python-control

    phi, g_old, g_new, c_p, d = sampled_plant(p, rigid_rotor_only=True)
    n, nu = phi.shape[0], d + 1
    total = n + nu
    # state [x; u_{k-1} .. u_{k-d-1}]: the commands still in the delay line
    a = np.zeros((total, total))
    b = np.zeros((total, 1))
    a[:n, :n] = phi
    a[:n, n + d] += g_old[:, 0]
    if d == 0:
        b[:n] = g_new
    else:
        a[:n, n + d - 1] += g_new[:, 0]
    b[n] = 1.0
    for i in range(1, nu):
        a[n + i, n + i - 1] = 1.0
    c = np.zeros((1, total))
    c[:, :n] = c_p[0:1]
    return control.ss(a, b, c, 0.0, p.dt)


def pid_loop(scenario: Scenario):
    """The loop broken at the PID output, L(z) = C(z) P(z): sampled PID, hold, delay, lag, rigid rotor."""
    import control

    pid = PidGains.from_scenario(scenario).transfer_function()
    c = control.tf(list(pid.num), list(pid.den), pid.dt)
    return control.ss(c) * rotor_plant(joint_parameters(scenario))


def pid_margins(scenario: Scenario) -> Margins:
    """Gain and phase margins of the paper's position loop C H M (interpolated frequency response:
    the polynomial route is ill-conditioned for this sampled loop)."""
    import control

    gm, pm, _, wpc, wgc, _ = control.stability_margins(pid_loop(scenario), method="frd")
    gm_db = 20 * math.log10(gm) if math.isfinite(gm) and gm > 0 else math.inf
    to_hz = 1 / (2 * math.pi)
    return Margins(
        float(gm),
        float(gm_db),
        float(pm),
        float(wgc * to_hz),
        float(wpc * to_hz) if math.isfinite(wpc) else math.nan,
    )


# --- stability boundaries in load inertia --------------------------------------------------------


@dataclass(frozen=True)
class Transition:
    """A load inertia where the sampled loop changes stability."""

    load_inertia: float
    becomes: str  # "unstable" or "stable" as the inertia increases through it
    dominant_frequency_hz: float  # of the pole crossing the unit circle


def critical_load_inertias(
    scenario: Scenario,
    torque_filter: DiscreteFilter | None,
    lo: float = 0.05,
    hi: float = 5.0,
    n: int = 60,
    rtol: float = 1e-5,
) -> list[Transition]:
    """Every stability transition of the sampled loop for load inertias in [lo, hi] (log grid).

    The grid has ``n`` points; each sign change of max|z| - 1 is refined by Brent's method in
    log inertia to a relative ``rtol``. Transitions between two grid points that cancel
    (stable-unstable-stable) are missed: use a finer grid if the loop is marginal over a
    narrow band.
    """
    if not 0 < lo < hi:
        raise JtfsimError(f"load inertia range [{lo}, {hi}] must satisfy 0 < lo < hi")
    if n < 2:
        raise JtfsimError(f"n = {n}: need at least 2 grid points")
    grid = np.geomspace(lo, hi, n)

    def margin(log_inertia: float) -> float:
        return closed_loop(scenario, torque_filter, math.exp(log_inertia)).max_pole_magnitude - 1.0

    values = [margin(math.log(j)) for j in grid]
    out = []
    for a, b, va, vb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
        if (va < 0) == (vb < 0):
            continue
        j = math.exp(optimize.brentq(margin, math.log(a), math.log(b), xtol=rtol))
        out.append(
            Transition(
                load_inertia=float(j),
                becomes="unstable" if va < 0 else "stable",
                dominant_frequency_hz=closed_loop(scenario, torque_filter, j).dominant_frequency_hz,
            )
        )
    return out
