"""The link as a continuous-time port: a continuous velocity imposed on the sampled loop's link.

`jtfsim.linear.link_port` pairs a torque held over each tick with the tick's mean velocity:
the port of an environment that acts through the engines' held external torque. Colgate and
Brown's theorem is about another port: a human or an environment that imposes *any*
continuous velocity v(t) on the link of a sampled virtual wall behind a zero-order hold.
Imposed velocity makes the link a velocity source; the rest of the joint (rotor, actuator lag,
delay, law) still runs sampled, so a sinusoid at w excites every alias w_m = w + m w_s of the
hold's staircase, and the sampler folds every alias of v back onto w. The lifted frequency
response at w maps the alias amplitudes V_m to the port torques F_m:

    F_m = D(s_m) V_m + a_m * sum_k c_k V_k,     s_m = j w_m,

D the joint's impedance with the command held at zero (the sensor spring, the rotor behind
it, the link's inertia: all continuous and passive), a_m the held command's torque at the
link at alias m (delay and lag included: e^{-s_m T} (1 - e^{-j w dt})/(s_m dt)), c_k the
command per unit alias velocity through the sampled closed loop (the law's C(z) over
1 - C(z) G(z), G the exactly sampled plant with the link clamped). The joint is passive
against every continuous velocity iff that loop is stable and the Hermitian part
diag(Re D_m) + (a c^T + conj(c) a^H)/2 is positive semidefinite at every w up to Nyquist,
and the joint's stiffness at DC, the residue of Z's pole at s = 0, is not negative (Re Z is
blind to it: a spring K/s has Re Z = 0 whatever the sign of K).
It is a diagonal plus rank two: with D_m > 0 it is positive iff 1 + min eig(S G) >= 0 for
the 2 x 2 Gram G = U^H diag(Re D)^{-1} U, U = [a, conj(c)], S = [[0, 1/2], [1/2, 0]].

For Colgate and Brown's device (a rotor of damping b, a wall H(z) = K + B (1 - z^-1)/dt)
this is exactly their condition b >= dt/(2 (1 - cos w dt)) Re{(1 - e^{-j w dt}) H(e^{j w dt})},
i.e. b > K dt/2 + |B|: the alias sum sum_m 1/w_m^2 = dt^2/(2 (1 - cos w dt)) is what the
held-torque port lacks. ``aliases``: |m| <= M, the environment's velocity content below
(M + 1/2) sampling frequencies (an ideal sampler with no anti-alias filter folds a sensor
damper's direct velocity term from every alias, so a bandless environment would make any
torque feedback through c_s non-passive). numpy/scipy only.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from jtfsim.controller import Realisation
from jtfsim.errors import JtfsimError
from jtfsim.plant.actuator import split_delay
from jtfsim.plant.discrete import continuous_plant, hold_integrals, with_delay_line
from jtfsim.plant.parameters import JointParameters

ALIASES = 200  # |m| <= 200: the environment's velocity below 200.5 sampling frequencies
LINK = (2, 3)  # theta_link, omega_link in `continuous_plant`'s state
LINK_ACCELERATION_ROW = 3
STATIC_ROUNDOFF = 1e-9  # relative to the sensor's stiffness: a static stiffness below -that is negative
MARGINAL_POLE = 1e-12  # a clamped-loop pole this close to z = 1 leaves the stiffness at DC undetermined


@dataclass(frozen=True)
class ContinuousPassivity:
    """Passivity of the link against every continuous velocity (band-limited to the aliases).

    ``margin``: per frequency 1 + min eig(S G), the fraction of the joint's own dissipation
    left after the sampled loop's worst alias combination (>= 0 passive; 1: the loop takes
    nothing); ``min_margin`` its least value, at ``at_hz``; ``stable``: the loop with the
    link clamped (a velocity source holds it) has every pole inside the unit circle;
    ``dissipative``: Re D_m > 0 at every alias (the joint with its command held dissipates);
    ``static_stiffness``: the joint's stiffness at the link at DC (`static_stiffness`; nan when the
    clamped loop is unstable or has a pole at z = 1), which must not be negative: Re Z of a spring is zero at every
    frequency whatever its sign, and a negative one returns more energy than it was given.
    """

    passive: bool
    stable: bool
    dissipative: bool
    min_margin: float
    at_hz: float
    frequency_hz: np.ndarray
    margin: np.ndarray
    fundamental: np.ndarray  # F_0 / V_0 with V at w alone: the describing impedance [N m s/rad]
    static_stiffness: float = math.nan  # [N m/rad]


def _split(p: JointParameters):
    a, b, c = continuous_plant(p)
    rotor = [i for i in range(a.shape[0]) if i not in LINK]
    link = list(LINK)
    return {
        "a_rr": a[np.ix_(rotor, rotor)], "a_rl": a[np.ix_(rotor, link)], "b_r": b[rotor],
        "c_r": c[:, rotor], "c_l": c[:, link],
        "acc_r": a[LINK_ACCELERATION_ROW, rotor], "acc_l": a[LINK_ACCELERATION_ROW, link],
    }


@functools.lru_cache(maxsize=16)
def clamped_sampled_plant(p: JointParameters):
    """(a, b, c) of the exactly sampled plant with the link clamped: u_k -> [theta, tau_s] at the ticks,
    the delay T = d dt + f as the delay line's states (as `jtfsim.plant.discrete.delayed_plant`)."""
    m = _split(p)
    a_c, b_c = m["a_rr"], m["b_r"]
    d, f = split_delay(p.delay, p.dt)
    phi, g_new = hold_integrals(a_c, b_c, p.dt - f)
    e_f, g_f = hold_integrals(a_c, b_c, f)
    phi, g_old = phi @ e_f, phi @ g_f
    a, b = with_delay_line(phi, g_old, g_new, d)
    nu = d + 1
    return a, b, np.hstack([m["c_r"], np.zeros((m["c_r"].shape[0], nu))])


def clamped_loop_poles(p: JointParameters, law: Realisation) -> np.ndarray:
    """Poles of the sampled loop with the link clamped (reference zero)."""
    a_p, b_p, c_p = clamped_sampled_plant(p)
    d_y, b_y = law.d[:, 1:3], law.b[:, 1:3]
    top = np.hstack([a_p + b_p @ d_y @ c_p, b_p @ law.c])
    bottom = np.hstack([b_y @ c_p, law.a])
    return np.linalg.eigvals(np.vstack([top, bottom]))


def _solve(a: np.ndarray, s: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """(s_i I - a)^{-1} rhs for each s_i: shape (len(s), n, rhs columns)."""
    n = a.shape[0]
    return np.linalg.solve(s[:, None, None] * np.eye(n) - a, np.broadcast_to(rhs, (s.size, *rhs.shape)))


def lifted_response(p: JointParameters, law: Realisation, frequency_hz, aliases: int = ALIASES):
    """(D, a, c) at alias frequencies f + m/dt, |m| <= aliases, for each f: F = diag(D) V + a (c . V).

    Arrays of shape (len(f), 2 aliases + 1). D [N m s/rad]: the joint's impedance with the
    command held at zero; a [N m per unit command]: the held command's link torque; c [command
    per rad/s]: the command the sampled loop makes of each alias's velocity."""
    f = np.atleast_1d(np.asarray(frequency_hz, float))
    if not np.all((f > 0.0) & (f <= 0.5 / p.dt * (1 + 1e-12))):
        raise JtfsimError(f"continuous port: frequencies must be in (0, Nyquist {0.5 / p.dt} Hz]")
    d_m, x_u, y_v = _alias_terms(p, tuple(f.tolist()), aliases)
    z = np.exp(2j * np.pi * f * p.dt)
    a_p, b_p, c_p = clamped_sampled_plant(p)
    g_yu = (c_p @ _solve(a_p, z, b_p))[:, :, 0]  # (F, 2): [theta, tau_s] per unit command, sampled
    c_law = (law.c @ _solve(law.a, z, law.b[:, 1:3]))[:, 0, :] + law.d[0, 1:3]  # (F, 2)
    hold = (1.0 - 1.0 / z)[:, None] / (2j * np.pi * _alias_frequencies(p, f, aliases) * p.dt)
    a_m = x_u * hold
    c_m = np.einsum("fmk,fk->fm", y_v, c_law) / (1.0 - np.einsum("fk,fk->f", c_law, g_yu))[:, None]
    return d_m, a_m, c_m


def _alias_frequencies(p: JointParameters, f: np.ndarray, aliases: int) -> np.ndarray:
    return f[:, None] + np.arange(-aliases, aliases + 1)[None, :] / p.dt


@functools.lru_cache(maxsize=16)
def _alias_terms(p: JointParameters, frequencies: tuple[float, ...], aliases: int):
    """The continuous plant at every alias: D, the delayed command's link torque, and [theta, tau_s] per
    unit velocity (cached: a Z-width map evaluates many laws on one plant and grid)."""
    f = np.asarray(frequencies)
    m = _split(p)
    s = (2j * np.pi * _alias_frequencies(p, f, aliases)).reshape(-1)
    link = np.stack([1.0 / s, np.ones_like(s)], axis=1)  # [theta_l, omega_l] per unit velocity
    x_v = _solve(m["a_rr"], s, m["a_rl"]) @ link[:, :, None]  # rotor states per unit velocity
    x_u = _solve(m["a_rr"], s, m["b_r"])[:, :, 0]  # rotor states per unit continuous command
    jl = p.load_inertia
    d_m = jl * (s - (x_v[:, :, 0] @ m["acc_r"]) - link @ m["acc_l"])
    torque = -jl * (x_u @ m["acc_r"]) * np.exp(-s * p.delay)
    y_v = (x_v[:, :, 0] @ m["c_r"].T) + link @ m["c_l"].T
    shape = (f.size, 2 * aliases + 1)
    return d_m.reshape(shape), torque.reshape(shape), y_v.reshape(*shape, 2)


def static_stiffness(p: JointParameters, law: Realisation) -> float:
    """The joint's stiffness at its link at DC [N m/rad]: the torque it holds, the loop settled, on a
    link clamped one radian off; the residue of the port impedance's pole at s = 0 (Z ~ K/s).

    The loop with the link clamped must be stable: in the steady state the command is constant, so
    the hold and the delay drop out and the rotor, the law's states and the command solve one linear
    system. nan when the loop has a pole within `MARGINAL_POLE` of z = 1 (no steady state)."""
    m = _split(p)
    nr, nl = m["a_rr"].shape[0], law.a.shape[0]
    c_y, d_y, b_y = m["c_r"], law.d[:, 1:3], law.b[:, 1:3]
    clamp = np.array([1.0, 0.0])  # theta_l, omega_l
    y_link = m["c_l"] @ clamp  # the link's part of [theta, tau_s]
    # unknowns [rotor states, law states, command]
    lhs = np.block([
        [m["a_rr"], np.zeros((nr, nl)), m["b_r"]],
        [-b_y @ c_y, np.eye(nl) - law.a, np.zeros((nl, 1))],
        [-d_y @ c_y, -law.c, np.ones((1, 1))],
    ])
    rhs = np.concatenate([-m["a_rl"] @ clamp, b_y @ y_link, d_y @ y_link])
    if np.abs(clamped_loop_poles(p, law) - 1.0).min() < MARGINAL_POLE:
        return math.nan  # a pole at z = 1 within roundoff: no steady state, no stiffness to read
    x_r = np.linalg.solve(lhs, rhs)[:nr]
    return float(-p.load_inertia * (m["acc_r"] @ x_r + m["acc_l"] @ clamp))


def passivity_margin(d_m: np.ndarray, a_m: np.ndarray, c_m: np.ndarray) -> np.ndarray:
    """1 + min eig(S G) per frequency (rows): >= 0 iff diag(Re D) + (a c^T + conj(c) a^H)/2 >= 0 (Re D > 0)."""
    u = np.stack([a_m, np.conj(c_m)], axis=-1)  # (F, aliases, 2)
    gram = np.conj(np.swapaxes(u, -1, -2)) @ (u / d_m.real[..., None])
    w, v = np.linalg.eigh(gram)
    root = (v * np.sqrt(np.clip(w, 0.0, None))[..., None, :]) @ np.conj(np.swapaxes(v, -1, -2))
    s = np.array([[0.0, 0.5], [0.5, 0.0]])
    return 1.0 + np.linalg.eigvalsh(root @ s @ root).min(axis=-1)


def continuous_passivity(
    p: JointParameters, law: Realisation, frequency_hz: np.ndarray | None = None, aliases: int = ALIASES
) -> ContinuousPassivity:
    """Is the joint passive against every continuous velocity on its link? (module docstring)

    Default grid: 200 log-spaced frequencies from 1e-4 of Nyquist up to Nyquist itself.
    """
    nyquist = 0.5 / p.dt
    f = np.geomspace(1e-4 * nyquist, nyquist, 200) if frequency_hz is None else np.asarray(frequency_hz, float)
    d_m, a_m, c_m = lifted_response(p, law, f, aliases)
    positive = d_m.real > 0
    dissipative = bool(positive.all())
    margin = np.where(positive.all(axis=1), passivity_margin(np.where(positive, d_m, 1.0), a_m, c_m), -np.inf)
    fundamental = d_m[:, aliases] + a_m[:, aliases] * c_m[:, aliases]
    stable = bool(np.abs(clamped_loop_poles(p, law)).max() < 1.0)
    at = int(np.argmin(margin))
    static = static_stiffness(p, law) if stable else math.nan
    # a spring that holds nothing reads zero only to the roundoff of the sensor's stiffness; with a
    # pole at z = 1 (an observer law at K = 0) there is no steady state to read, and the rest decides
    spring = stable and (math.isnan(static) or static >= -STATIC_ROUNDOFF * p.sensor_stiffness)
    passive = spring and dissipative and bool(margin.min() >= 0.0)
    return ContinuousPassivity(passive, stable, dissipative, float(margin[at]), float(f[at]), f, margin, fundamental,
                               static)
