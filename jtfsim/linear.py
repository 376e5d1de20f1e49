"""Linear model of the joint (DESIGN.md §1): paper transfer functions and the exact sampled loop.

numpy/scipy/python-control only (no MuJoCo). Two views of the same parameters:

- continuous transfer functions for synthesis and plots: rotor ``M(s) = 1/(J_r s^2 + b s)``,
  actuator ``H(s) = e^{-sT}/(tau_a s + 1)`` (Padé of a chosen order, or the exact delay in every
  frequency response), ``S_d = -M/(1 + C H M)``, ``chi = H Q - 1``, ``S_t = S_d chi`` and the
  rotor-load transfer function ``Lambda = tau_s/tau_n`` of the rotor-sensor-link model;
- the SAMPLED closed loop actually simulated: PID C(z) + positive torque feedback Q(z) + the
  continuous plant (rotor, sensor spring, link, actuator lag) behind a zero-order hold and the
  exact input delay, discretised exactly (matrix exponential plus state augmentation for the
  fractional delay, no Padé). Its poles decide stability.

Signs (DESIGN.md §1): rotor ``J_r th'' = tau_d - tau_s - b th'``, sensor
``tau_s = k_s (th - th_l) + c_s (th' - th_l')``, link ``J_l th_l'' = tau_s - m g r th_l``
(gravity linearised about hanging straight down, only if ``plant.gravity``), control
``u_k = PID(r_k - th_k) + Q(z) tau_s,k`` (positive torque feedback).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from scipy import linalg, optimize, signal

from jtfsim.errors import JtfsimError
from jtfsim.feedback import pid_gains
from jtfsim.filters import DiscreteFilter, zoh_response
from jtfsim.scenario import Scenario

GRAVITY = 9.81  # m/s^2, the value the MJCF model uses for the hanging link


# --- parameters ------------------------------------------------------------------------------


@dataclass(frozen=True)
class JointParameters:
    """Resolved physical parameters of the linear model (SI units)."""

    rotor_inertia: float
    rotor_damping: float
    sensor_stiffness: float
    sensor_damping: float
    load_inertia: float
    gravity_stiffness: float  # m g r_c of the hanging payload, 0 without gravity
    time_constant: float
    delay: float
    dt: float


def joint_parameters(scenario: Scenario, load_inertia: float | None = None) -> JointParameters:
    """Physical parameters of the scenario, optionally with the load inertia replaced."""
    plant, link = scenario.plant, scenario.plant.link
    if load_inertia is None:
        inertia, radius = link.inertia, link.radius
    else:
        inertia = float(load_inertia)
        if inertia <= 0:
            raise JtfsimError(f"load_inertia = {inertia} kg m^2 must be positive")
        # the payload is moved along the link: radius from the parallel-axis theorem
        radius = math.sqrt(max(inertia - link.payload_inertia, 0.0) / link.mass)
    stiffness = link.mass * GRAVITY * radius if plant.gravity else 0.0
    return JointParameters(
        rotor_inertia=plant.rotor.inertia,
        rotor_damping=plant.rotor.damping,
        sensor_stiffness=plant.sensor.stiffness,
        sensor_damping=plant.sensor.damping,
        load_inertia=inertia,
        gravity_stiffness=stiffness,
        time_constant=scenario.actuator.time_constant_s,
        delay=scenario.actuator.delay_s,
        dt=scenario.control_period_s,
    )


def pid_filter(scenario: Scenario) -> DiscreteFilter:
    """The exact discrete PID C(z) from error to output that the simulation runs."""
    return pid_gains(scenario).transfer_function()


def pid_continuous(scenario: Scenario) -> control.TransferFunction:
    """Continuous PID kp + ki/s + kd w s/(s + w) that C(z) is the Tustin image of."""
    pid = scenario.controller.pid
    w = 2 * math.pi * pid.derivative_filter_hz
    s = control.tf("s")
    return pid.kp + pid.ki / s + pid.kd * w * s / (s + w)


# --- continuous transfer functions -----------------------------------------------------------


def rotor_tf(scenario: Scenario) -> control.TransferFunction:
    """M(s) = theta/tau_n = 1/(J_r s^2 + b s) (paper eq. 7)."""
    rotor = scenario.plant.rotor
    return control.tf([1.0], [rotor.inertia, rotor.damping, 0.0])


def pade_delay(delay_s: float, order: int) -> control.TransferFunction:
    """Padé approximant of e^{-s delay} (unity for a zero delay)."""
    if delay_s <= 0:
        return control.tf([1.0], [1.0])
    num, den = control.pade(delay_s, order)
    return control.tf(num, den)


def actuator_tf(
    scenario: Scenario, pade_order: int = 3, extra_delay_s: float = 0.0
) -> control.TransferFunction:
    """H(s) = e^{-s(T + extra)}/(tau_a s + 1) with the delay replaced by a Padé approximant."""
    lag = control.tf([1.0], [scenario.actuator.time_constant_s, 1.0])
    return lag * pade_delay(scenario.actuator.delay_s + extra_delay_s, pade_order)


def actuator_response(scenario: Scenario, frequency_hz, extra_delay_s: float = 0.0) -> np.ndarray:
    """H(jw) with the exact delay."""
    s = 2j * np.pi * np.asarray(frequency_hz, float)
    delay = scenario.actuator.delay_s + extra_delay_s
    return np.exp(-s * delay) / (scenario.actuator.time_constant_s * s + 1.0)


def rotor_response(scenario: Scenario, frequency_hz) -> np.ndarray:
    """M(jw)."""
    s = 2j * np.pi * np.asarray(frequency_hz, float)
    rotor = scenario.plant.rotor
    return 1.0 / (rotor.inertia * s**2 + rotor.damping * s)


def load_tf(scenario: Scenario, load_inertia: float | None = None) -> control.TransferFunction:
    """Rotor-load transfer function Lambda(s) = tau_s/tau_n of the rotor-sensor-link model (eq. 9).

    Lambda = k(s) (J_l s^2 + K_g) / ((J_r s^2 + b s)(J_l s^2 + k(s) + K_g)), k(s) = c_s s + k_s,
    K_g = m g r the linearised gravity stiffness (0 without gravity). Without gravity the free
    rotor's pole at s = 0 cancels against the link's s^2 and Lambda is in H-infinity.
    """
    p = joint_parameters(scenario, load_inertia)
    k = np.array([p.sensor_damping, p.sensor_stiffness])
    link = np.array([p.load_inertia, 0.0, p.gravity_stiffness])
    num = np.polymul(k, link)
    den = np.polymul([p.rotor_inertia, p.rotor_damping, 0.0], np.polyadd(link, k))
    return control.minreal(control.tf(num, den), verbose=False)


def load_response(scenario: Scenario, frequency_hz, load_inertia: float | None = None) -> np.ndarray:
    """Lambda(jw) for the scenario's (or the given) load inertia."""
    p = joint_parameters(scenario, load_inertia)
    s = 2j * np.pi * np.asarray(frequency_hz, float)
    k = p.sensor_damping * s + p.sensor_stiffness
    link = p.load_inertia * s**2 + p.gravity_stiffness
    return k * link / ((p.rotor_inertia * s**2 + p.rotor_damping * s) * (link + k))


def sensitivity_tf(scenario: Scenario, pade_order: int = 3, extra_delay_s: float = 0.0):
    """Continuous S_d = -M/(1 + C H M) with the continuous PID and a Padé delay (eq. 3)."""
    m = rotor_tf(scenario)
    loop = pid_continuous(scenario) * actuator_tf(scenario, pade_order, extra_delay_s) * m
    return control.minreal(-m / (1 + loop), verbose=False)


@dataclass(frozen=True)
class SensitivityResponse:
    """Paper sensitivities on a frequency grid (complex)."""

    frequency_hz: np.ndarray
    disturbance: np.ndarray  # S_d = -M/(1 + C H M)
    chi: np.ndarray  # chi = H Q - 1
    torque: np.ndarray  # S_t = S_d chi


def sensitivities(
    scenario: Scenario, frequency_hz, torque_filter: DiscreteFilter | None = None, sampled: bool = True
) -> SensitivityResponse:
    """S_d, chi and S_t of the sampled controller with the exact delay, on a frequency grid.

    C and Q are evaluated at z = e^{jw dt}; with ``sampled`` the zero-order hold enters as its
    baseband response (1 - e^{-jw dt})/(jw dt) (aliasing neglected, accurate well below Nyquist).
    Q = None means no torque feedback (chi = -1).
    """
    f = np.asarray(frequency_hz, float)
    dt = scenario.control_period_s
    hold = zoh_response(f, dt) if sampled else np.ones_like(f, complex)
    h = actuator_response(scenario, f) * hold
    m = rotor_response(scenario, f)
    c = pid_filter(scenario).frequency_response(f)
    q = np.zeros_like(h) if torque_filter is None else torque_filter.frequency_response(f)
    s_d = -m / (1 + c * h * m)
    chi = h * q - 1
    return SensitivityResponse(f, s_d, chi, s_d * chi)


# --- the sampled closed loop -------------------------------------------------------------------


def _continuous_plant(p: JointParameters, rigid_rotor_only: bool = False):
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
    """
    a, b, c = _continuous_plant(p, rigid_rotor_only)
    dt = p.dt
    d = int(math.floor(p.delay / dt + 1e-12))
    f = max(p.delay - d * dt, 0.0)
    if f < 1e-12 * dt:
        f = 0.0
    phi, g_new = _hold_integrals(a, b, dt - f)
    e_f, g_f = _hold_integrals(a, b, f)
    phi_full = phi @ e_f
    g_old = phi @ g_f
    return phi_full, g_old, g_new, c, d


def _filter_ss(filt: DiscreteFilter):
    """Discrete (A, B, C, D) of a DiscreteFilter (controllable canonical form)."""
    if filt.order == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[filt.num[0]]])
    a, b, c, d = signal.tf2ss(filt.num, filt.den)
    return a, b, c, d


def closed_loop_matrix(
    p: JointParameters,
    pid: DiscreteFilter,
    torque_filter: DiscreteFilter | None,
    rigid_rotor_only: bool = False,
) -> np.ndarray:
    """State matrix of the sampled loop [plant x; past inputs; PID state; Q state] (r = 0)."""
    phi, g_old, g_new, c_p, d = sampled_plant(p, rigid_rotor_only)
    n = phi.shape[0]
    a_c, b_c, c_c, d_c = _filter_ss(pid)
    q = DiscreteFilter.gain(0.0, p.dt) if torque_filter is None else torque_filter
    if rigid_rotor_only:
        q = DiscreteFilter.gain(0.0, p.dt)  # no sensor in the rotor-only loop
    a_q, b_q, c_q, d_q = _filter_ss(q)
    nc, nq, nu = a_c.shape[0], a_q.shape[0], d + 1
    theta = c_p[0:1]
    tau_s = c_p[1:2] if c_p.shape[0] > 1 else np.zeros_like(theta)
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

    def summary(self) -> dict:
        """JSON-able summary."""
        return {
            "load_inertia": self.load_inertia,
            "max_pole_magnitude": self.max_pole_magnitude,
            "stable": self.stable,
            "dominant_frequency_hz": self.dominant_frequency_hz,
            "growth_rate_per_s": self.growth_rate_per_s,
        }


def closed_loop(
    scenario: Scenario, torque_filter: DiscreteFilter | None = None, load_inertia: float | None = None
) -> ClosedLoop:
    """Sampled closed loop of PID + Q + the full plant (exact delay), at the scenario's or a given load.

    The dominant pole is the one of largest |z| (ties: the oscillatory one). No pole is excluded:
    the PID integrator and the rigid-body modes are all closed through the position loop, so a
    pole near z = 1 is a real slow mode of the loop (it sets how fast an offset is removed) and
    counts like any other; the delay-buffer poles sit at z = 0 and never dominate.
    """
    p = joint_parameters(scenario, load_inertia)
    if torque_filter is not None and abs(torque_filter.dt - p.dt) > 1e-12 * p.dt:
        raise JtfsimError(f"torque filter dt = {torque_filter.dt} s differs from the control period {p.dt} s")
    big = closed_loop_matrix(p, pid_filter(scenario), torque_filter)
    poles = np.linalg.eigvals(big)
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
    """Classical margins of the loop broken at the PID output (sampled, exact delay)."""

    gain_margin: float  # factor by which the loop gain may rise (inf if no -180 crossing above)
    gain_margin_db: float
    phase_margin_deg: float
    crossover_hz: float  # gain crossover |L| = 1
    phase_crossover_hz: float  # -180 deg crossing that sets the gain margin (nan if none)


def _sampled_siso(p: JointParameters, rigid_rotor_only: bool, torque_filter: DiscreteFilter | None):
    """Discrete (A, B, C, D) from the PID output v to theta, Q loop closed (u = v + Q tau_s)."""
    phi, g_old, g_new, c_p, d = sampled_plant(p, rigid_rotor_only)
    n, nu = phi.shape[0], d + 1
    q = DiscreteFilter.gain(0.0, p.dt) if torque_filter is None or rigid_rotor_only else torque_filter
    a_q, b_q, c_q, d_q = _filter_ss(q)
    nq = a_q.shape[0]
    tau_s = c_p[1:2] if c_p.shape[0] > 1 else np.zeros((1, n))
    total = n + nu + nq
    # u_k = v_k + d_q tau_s x + c_q xi
    u_state = np.zeros((1, total))
    u_state[:, :n] = d_q @ tau_s
    u_state[:, n + nu :] = c_q
    a = np.zeros((total, total))
    b = np.zeros((total, 1))
    a[:n, :n] = phi
    a[:n, n + d] += g_old[:, 0]
    if d == 0:
        a[:n] += g_new @ u_state
        b[:n] += g_new
    else:
        a[:n, n + d - 1] += g_new[:, 0]
    a[n] = u_state[0]
    b[n] = 1.0
    for i in range(1, nu):
        a[n + i, n + i - 1] = 1.0
    a[n + nu :, :n] = b_q @ tau_s
    a[n + nu :, n + nu :] = a_q
    c = np.zeros((1, total))
    c[:, :n] = c_p[0:1]
    return a, b, c


def loop_response(
    scenario: Scenario,
    frequency_hz,
    torque_filter: DiscreteFilter | None = None,
    load_inertia: float | None = None,
    rigid_rotor_only: bool = True,
) -> np.ndarray:
    """L(e^{jw dt}) = C(z) P(z), P the exact sampled plant from the PID output to theta."""
    p = joint_parameters(scenario, load_inertia)
    a, b, c = _sampled_siso(p, rigid_rotor_only, torque_filter)
    z = np.exp(2j * np.pi * np.asarray(frequency_hz, float) * p.dt)
    eye = np.eye(a.shape[0])
    plant = np.array([(c @ np.linalg.solve(zi * eye - a, b))[0, 0] for zi in np.atleast_1d(z)])
    pid = pid_filter(scenario)
    return np.polyval(pid.num, z) / np.polyval(pid.den, z) * plant.reshape(np.shape(z))


def pid_margins(
    scenario: Scenario,
    torque_filter: DiscreteFilter | None = None,
    load_inertia: float | None = None,
    rigid_rotor_only: bool = True,
) -> Margins:
    """Gain and phase margins of the PID loop.

    Default: the paper's loop C H M (sampled PID, ZOH, exact delay, actuator lag, rigid rotor).
    With ``rigid_rotor_only=False`` the loop is broken at the PID output of the full plant
    (sensor spring and the scenario's load) with the torque-feedback loop through Q closed.
    The gain margin is the smallest factor > 1 that brings a -180 deg crossing to |L| = 1.
    """
    nyquist = 0.5 / scenario.control_period_s
    f = np.geomspace(1e-2, nyquist * (1 - 1e-6), 20000)

    def loop(x):
        return loop_response(scenario, x, torque_filter, load_inertia, rigid_rotor_only)

    values = loop(f)
    mag = np.abs(values)
    crossings = np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0)
    pm, fc = math.inf, math.nan
    for i in crossings:
        root = optimize.brentq(lambda x: abs(loop(np.array([x]))[0]) - 1.0, f[i], f[i + 1], xtol=1e-12)
        phase = np.angle(loop(np.array([root]))[0], deg=True)
        margin = (phase + 180.0) % 360.0
        margin = margin - 360.0 if margin > 180.0 else margin
        if abs(margin) < abs(pm):
            pm, fc = margin, root
    # -180 crossings: Im L changes sign with Re L < 0
    gm, fp = math.inf, math.nan
    im = values.imag
    for i in np.flatnonzero(np.diff(np.sign(im)) != 0):
        root = optimize.brentq(lambda x: loop(np.array([x]))[0].imag, f[i], f[i + 1], xtol=1e-12)
        value = loop(np.array([root]))[0]
        if value.real < 0 and abs(value) < 1.0 and 1.0 / abs(value) < gm:
            gm, fp = 1.0 / abs(value), root
    gm_db = 20 * math.log10(gm) if math.isfinite(gm) else math.inf
    return Margins(float(gm), float(gm_db), float(pm), float(fc), float(fp))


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

    The grid has ``n`` points; each sign change of max|z| - 1 is refined by bisection to ``rtol``.
    Transitions between two grid points that cancel (stable-unstable-stable) are missed: use a
    finer grid if the loop is marginal over a narrow band.
    """
    if not 0 < lo < hi:
        raise JtfsimError(f"load inertia range [{lo}, {hi}] must satisfy 0 < lo < hi")
    if n < 2:
        raise JtfsimError(f"n = {n}: need at least 2 grid points")
    grid = np.geomspace(lo, hi, n)

    def margin(j):
        return closed_loop(scenario, torque_filter, j).max_pole_magnitude - 1.0

    values = [margin(j) for j in grid]
    out = []
    for a, b, va, vb in zip(grid[:-1], grid[1:], values[:-1], values[1:], strict=True):
        if (va < 0) == (vb < 0):
            continue
        left, right, vleft = a, b, va
        while right - left > rtol * left:
            mid = math.sqrt(left * right)
            vm = margin(mid)
            if (vm < 0) == (vleft < 0):
                left, vleft = mid, vm
            else:
                right = mid
        j = math.sqrt(left * right)
        out.append(
            Transition(
                load_inertia=float(j),
                becomes="unstable" if va < 0 else "stable",
                dominant_frequency_hz=closed_loop(scenario, torque_filter, j).dominant_frequency_hz,
            )
        )
    return out
