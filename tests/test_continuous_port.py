"""The link as a continuous-time port: Colgate & Brown's virtual wall against any continuous velocity.

Expected values come from Colgate & Brown's condition evaluated here,
b >= dt/(2 (1 - cos w dt)) Re{(1 - e^{-j w dt}) H(e^{j w dt})} with H(z) = K + B (1 - z^-1)/dt,
whose worst frequency gives b > K dt/2 + |B|, and from a time-stepped simulation of the device
with the link driven at constant speed through each tick, reversing at every sample (the worst
continuous velocity at Nyquist for a rigid device), its energy into the joint per second.
"""

import math

import numpy as np
import pytest
from scipy import linalg

import jtfsim
from jtfsim.controller import Realisation
from jtfsim.linear import continuous_port, link_port, link_port_report
from jtfsim.plant.discrete import continuous_plant
from jtfsim.plant.parameters import joint_parameters

B_ROTOR, DT = 0.5, 1e-3


def rigid_device(rate_hz=1000.0):
    """Colgate & Brown's device: a rotor of damping b and (nearly) no inertia, rigidly on the link (a
    1e9 N m/rad undamped sensor: its mode at 5 MHz), no gravity, no actuator lag (1 us) or delay."""
    return {
        "reference": {"type": "step", "amplitude": 0.0},
        "plant": {"rotor": {"inertia": 1e-6, "damping": B_ROTOR}, "link": {"load_inertia": 0.01}, "gravity": False,
                  "sensor": {"stiffness": 1e9, "damping": 0.0}},
        "actuator": {"time_constant_s": 1e-6, "delay_s": 0.0},
        "controller": {"rate_hz": rate_hz, "law": "impedance", "impedance": {"stiffness": 0.0}},
    }


@pytest.fixture(scope="module")
def device():
    s = jtfsim.load_scenario(rigid_device())
    return joint_parameters(s), link_port.impedance_laws(s)


def colgate_brown(b, damping, dt):
    """Colgate & Brown's largest passive K: b > K dt/2 + |B|."""
    return 2.0 * (b - abs(damping)) / dt


def colgate_brown_margin(b, stiffness, damping, dt, frequency_hz):
    """1 - (their right-hand side)/b at each frequency, from H(z) = K + B (1 - z^-1)/dt; at most 1 (the
    joint's own dissipation is all an input orthogonal to the loop's sees)."""
    z = np.exp(2j * np.pi * frequency_hz * dt)
    h = stiffness + damping * (1 - 1 / z) / dt
    leak = dt / (2 * (1 - np.cos(2 * np.pi * frequency_hz * dt))) * ((1 - 1 / z) * h).real
    return np.minimum(1.0, 1.0 - leak / b)


@pytest.mark.parametrize("damping", [-0.2, 0.0, 0.2])
def test_the_continuous_ports_limit_is_colgate_and_browns(device, damping):
    # measured: -0.22 % (B = -0.2), -0.23 % (B = 0), +0.31 % (B = +0.2) from the closed form; held to 5 %
    p, laws = device
    expected = colgate_brown(B_ROTOR, damping, DT)
    found = link_port.stiffness_limit(
        lambda k: continuous_port.continuous_passivity(p, laws(k, damping)).passive, np.linspace(0, 2 * expected, 5)
    )
    assert found == pytest.approx(expected, rel=0.05)


@pytest.mark.parametrize(("stiffness", "damping"), [(500.0, 0.2), (300.0, -0.2), (800.0, 0.0)])
def test_the_margin_at_each_frequency_is_colgate_and_browns_condition(device, stiffness, damping):
    # measured within 0.002 of the closed form (the 1e9 sensor, 200 aliases); held to 0.01
    p, laws = device
    f = np.array([1.0, 100.0, 300.0, 450.0, 500.0])
    found = continuous_port.continuous_passivity(p, laws(stiffness, damping), f).margin
    assert found == pytest.approx(colgate_brown_margin(B_ROTOR, stiffness, damping, DT, f), abs=0.01)


def test_against_held_torques_positive_damping_raises_the_limit_instead(device):
    # the held-torque port cannot impose Nyquist velocities on the rotor: B = +0.2 raises its limit above
    # B = 0's 2 b/dt (measured 1296 N m/rad), where the continuous port's falls to 2 (b - B)/dt (601.9)
    p, laws = device
    held = link_port.stiffness_limit(lambda k: link_port.passivity(p, laws(k, 0.2)).passive, np.linspace(0, 2000, 5))
    assert held > 1.2 * colgate_brown(B_ROTOR, 0.0, DT)


def test_the_sampled_plant_is_the_alias_sum_of_the_held_command(device):
    # G(e^{j w dt}) from the matrix exponential against sum_m P(j w_m) (1 - e^{-j w dt})/(j w_m dt), the
    # continuous rotor's response to the staircase: both the theta row (1e-6) and tau_s
    p, _ = device
    a_p, b_p, c_p = continuous_port.clamped_sampled_plant(p)
    a, b, c = continuous_plant(p)
    rotor = [0, 1, 4]
    for f in (3.0, 250.0, 500.0):
        z = np.exp(2j * np.pi * f * DT)
        exact = (c_p @ np.linalg.solve(z * np.eye(a_p.shape[0]) - a_p, b_p))[:, 0]
        w = 2 * np.pi * (f + np.arange(-20000, 20001) / DT)
        x = np.linalg.solve((1j * w)[:, None, None] * np.eye(3) - a[np.ix_(rotor, rotor)], b[rotor][None])[..., 0]
        summed = (x @ c[:, rotor].T * ((1 - 1 / z) / (1j * w * DT))[:, None]).sum(axis=0)
        assert summed[0] == pytest.approx(exact[0], rel=1e-3)


def energy_rate(p, law, speed=0.01, ticks=2000):
    """The energy per second [W] the environment puts into the joint, driving the link at +-speed and
    reversing at every sample (a triangle of position peaking at the ticks, the worst continuous velocity
    at Nyquist): the continuous plant integrated exactly over each half tick (one matrix exponential per
    direction), the law's realisation stepped at the ticks, its command held from the tick plus the
    actuator's delay (a whole number of half ticks), the rate fitted over the last half."""
    halves = round(2 * p.delay / p.dt)
    assert abs(halves * p.dt / 2 - p.delay) <= 1e-12 * p.dt
    a, b, c = continuous_plant(p)
    n = a.shape[0]
    steps = {}
    for sign in (1.0, -1.0):  # x = [plant (link rows imposed), energy, held u, 1]
        m = np.zeros((n + 3, n + 3))
        m[:n, :n], m[:n, n + 1] = a, b[:, 0]
        m[2, :], m[3, :] = 0.0, 0.0
        m[2, n + 2] = sign * speed  # theta_l' = v; omega_l stays v
        m[n, :n] = -sign * speed * c[1]  # the environment's power: -tau_s v
        steps[sign] = linalg.expm(m * p.dt / 2)
    x, x_law = np.zeros(n + 3), np.zeros(law.a.shape[0])
    x[n + 2] = 1.0
    commands = []  # u_k, computed at tick k, acts from half tick 2 k + halves on
    energy = np.empty(ticks)
    for k in range(ticks):
        sign = 1.0 if k % 2 == 0 else -1.0
        x[3] = sign * speed
        y = np.array([0.0, x[0], c[1] @ x[:n]])
        commands.append((law.c @ x_law + law.d @ y)[0])
        x_law = law.a @ x_law + law.b @ y
        for h in (2 * k, 2 * k + 1):
            acting = (h - halves) // 2
            x[n + 1] = commands[acting] if acting >= 0 else 0.0
            x = steps[sign] @ x
        energy[k] = x[n]
    t = np.arange(1, ticks + 1) * p.dt
    return float(np.polyfit(t[ticks // 2 :: 2], energy[ticks // 2 :: 2], 1)[0])


@pytest.mark.parametrize("damping", [0.0, 0.2])
def test_the_simulated_continuous_port_turns_active_at_colgate_and_browns_limit(device, damping):
    # the energy rate either side of the closed form, interpolated to zero. Measured: +1.0 % (B = +0.2),
    # +0.6 % (B = 0) from the closed form (the rotor's 1e-6 kg m^2 rings at each reversal: about 0.4 % of b);
    # held to 5 %. For B < 0 the worst frequency is the lowest, not this one (tests/test_link_port.py)
    p, laws = device
    expected = colgate_brown(B_ROTOR, damping, DT)
    stiffness = (0.95 * expected, 1.05 * expected)
    rate = [energy_rate(p, laws(k, damping)) for k in stiffness]
    assert rate[0] > 0 > rate[1]
    onset = stiffness[0] - rate[0] * (stiffness[1] - stiffness[0]) / (rate[1] - rate[0])
    assert onset == pytest.approx(expected, rel=0.05)


def test_the_reports_closed_form_is_colgate_and_browns():
    damping = np.array([-0.2, 0.0, 0.2, 0.6])
    found = link_port_report.colgate_brown_limit(B_ROTOR, damping, DT)
    expected = [colgate_brown(B_ROTOR, b, DT) for b in damping[:3]]
    assert found[:3] == pytest.approx(expected, rel=1e-12) and math.isnan(found[3])


def test_frequencies_outside_the_band_are_refused(device):
    p, laws = device
    with pytest.raises(jtfsim.JtfsimError, match="Nyquist"):
        continuous_port.lifted_response(p, laws(0.0, 0.0), [600.0])


SOFT_JOINT = {
    "reference": {"type": "step", "amplitude": 0.0},
    "plant": {"rotor": {"inertia": 0.02, "damping": 0.5}, "link": {"load_inertia": 0.01}, "gravity": False,
              "sensor": {"stiffness": 2e5, "damping": 0.0}},
    "actuator": {"time_constant_s": 1e-3, "delay_s": 0.0},
    "controller": {"rate_hz": 1000.0, "law": "impedance", "torque_feedback": "unity", "impedance": {"stiffness": 0.0}},
}


def lifted_power(p, law, speed, aliases=2000):
    """The power the square-wave velocity +-speed puts in by the lifted response at Nyquist:
    sum_m Re(conj(V_m) F_m), V_m = 2 v/(j w_m dt) at its aliases |m| <= `aliases`."""
    d, a, c = continuous_port.lifted_response(p, law, [0.5 / DT], aliases)
    w = 2 * np.pi * (0.5 / DT + np.arange(-aliases, aliases + 1) / DT)
    v = 2 * speed / (1j * w * DT)
    return float(np.real(np.conj(v) @ (d[0] * v + a[0] * (c[0] @ v))))


@pytest.mark.parametrize(("stiffness", "damping"), [(300.0, 2.0), (1000.0, 0.0)])
def test_the_lifted_response_predicts_the_simulated_power_of_a_soft_joint(stiffness, damping):
    # a light rotor on a sensor ringing at 500 Hz, unity torque feedback and an actuator lag, where the
    # sampled loop (C over 1 - C G, |C G| = 24 at Nyquist) matters: the power the square-wave velocity puts
    # in, sum_m Re(conj(V_m) F_m) with V_m = 2 v/(j w_m dt) at Nyquist's aliases, against the time-stepped
    # run. Measured 4e-6 (1 + C G in place of 1 - C G: +123 %); held to 1e-3
    s = jtfsim.load_scenario(SOFT_JOINT)
    p, law = joint_parameters(s), link_port.impedance_laws(s)(stiffness, damping)
    speed = 0.01
    assert lifted_power(p, law, speed) == pytest.approx(energy_rate(p, law, speed=speed, ticks=4000), rel=1e-3)


def test_the_lifted_response_predicts_the_simulated_power_of_a_delayed_joint():
    # the soft joint with a delay of 1.5 ticks: at Nyquist's aliases e^{-j w_m T} = +j, an advance
    # would give -j, so the simulated power tells the delay's sign. Measured 1.5e-6; held to 1e-3
    s = jtfsim.load_scenario({**SOFT_JOINT, "actuator": {"time_constant_s": 1e-3, "delay_s": 1.5 * DT}})
    p, law = joint_parameters(s), link_port.impedance_laws(s)(300.0, 2.0)
    speed = 0.01
    assert lifted_power(p, law, speed) == pytest.approx(energy_rate(p, law, speed=speed, ticks=4000), rel=1e-3)


def test_a_loop_that_grows_unseen_by_the_frequency_response_is_not_passive(device):
    # the law given a mode at z = 2 that no input drives but that adds to u: its transfer function,
    # hence every margin, is the passive wall's, yet u grows as 2^k from any start (the loop's pole at
    # 2, closed form: a state no input reaches keeps its eigenvalue). Stability decides
    p, laws = device
    law = laws(0.5 * colgate_brown(B_ROTOR, 0.0, DT), 0.0)
    n = law.a.shape[0]
    a = np.zeros((n + 1, n + 1))
    a[:n, :n], a[n, n] = law.a, 2.0
    grown = Realisation(a, np.vstack([law.b, np.zeros((1, 3))]), np.hstack([law.c, [[1.0]]]), law.d, law.dt,
                        (*law.states, "growing"))
    seen, hidden = continuous_port.continuous_passivity(p, law), continuous_port.continuous_passivity(p, grown)
    assert seen.passive and hidden.margin == pytest.approx(seen.margin, rel=1e-9, abs=1e-12)
    assert np.abs(continuous_port.clamped_loop_poles(p, grown) - 2.0).min() < 1e-9
    assert not hidden.stable and not hidden.passive


@pytest.mark.parametrize("stiffness", [-100.0, -1.0, 300.0])
def test_a_negative_spring_is_not_passive_though_its_real_part_is_zero(device, stiffness):
    # Re Z of K/s is zero for either sign, so the margin alone passes a negative spring; its static
    # stiffness, K in series with the 1e9 sensor, decides. Measured within 7e-8 N m/rad of the closed
    # form (the 1e9 sensor's roundoff); held to 1e-6
    p, laws = device
    found = continuous_port.continuous_passivity(p, laws(stiffness, 0.2))
    assert found.min_margin > 0 and found.stable  # the frequency test and the clamped loop pass
    assert found.static_stiffness == pytest.approx(stiffness * 1e9 / (stiffness + 1e9), abs=1e-6)
    assert found.passive is (stiffness >= 0)


@pytest.mark.parametrize(("inner", "stiffness"), [("none", -100.0), ("none", 500.0), ("none", 5e4), ("unity", 500.0)])
def test_the_static_stiffness_of_a_joint_with_a_soft_sensor(inner, stiffness):
    # the link clamped one radian off, settled: without torque feedback K at the rotor in series with the
    # sensor, beside the link's gravity spring; with unity feedback (Q(1) = 1) the command cancels the
    # sensor's torque, so the rotor settles where K holds nothing and the link meets k_s alone.
    # Measured within 2e-12 relative of the closed forms; held to 1e-9
    s = jtfsim.load_scenario(f"dynamic_load_0.7_{inner}")
    p = joint_parameters(s)
    k_s, g = p.sensor_stiffness, p.gravity_stiffness
    expected = (stiffness * k_s / (stiffness + k_s) if inner == "none" else k_s) + g
    law = link_port.impedance_laws(s)(stiffness, 1.0)
    assert continuous_port.static_stiffness(p, law) == pytest.approx(expected, rel=1e-9)


def test_a_pole_at_one_leaves_the_static_stiffness_undetermined():
    # the DOB around the impedance law at K = 0: its clamped loop has a pole at z = 1 within 1e-15
    # (no steady state to read); at K = 0.01 the pole moves 1.5e-9 inside and the link meets k_s
    from jtfsim.experiments.interaction import law_scenario

    s = law_scenario("dob", {})
    p, laws = joint_parameters(s), link_port.impedance_laws(s)
    assert np.abs(continuous_port.clamped_loop_poles(p, laws(0.0, 1.0)) - 1).min() < 1e-12
    assert math.isnan(continuous_port.static_stiffness(p, laws(0.0, 1.0)))
    assert continuous_port.static_stiffness(p, laws(0.01, 1.0)) == pytest.approx(p.sensor_stiffness, rel=1e-6)
