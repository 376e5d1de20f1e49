"""Linear model of the joint: the reference points of docs/model.md §3 and independent cross-checks."""

import math

import control
import numpy as np
import pytest
from numpy.testing import assert_allclose

from jtfsim.controller import DiscreteFilter, PidGains
from jtfsim.errors import JtfsimError
from jtfsim.linear import sampled
from jtfsim.plant import discrete, parameters, transfer
from jtfsim.scenario import from_dict

DEFAULT = from_dict({})
UNITY = DiscreteFilter.gain(1.0, DEFAULT.control_period_s)


def test_unity_gain_critical_inertia_matches_design_notes():
    # docs/model.md §3: unity gain critical load inertia about 1.04 kg m² (within 3 %)
    transitions = sampled.critical_load_inertias(DEFAULT, UNITY, 0.05, 6.0, 25)
    assert [t.becomes for t in transitions] == ["unstable"]
    assert transitions[0].load_inertia == pytest.approx(1.04, rel=0.03)


@pytest.mark.parametrize(
    ("inertia", "growth", "frequency"),
    [
        (0.7, -5.7, 15.6),  # docs/model.md §3: at 0.7 decays at about 5.7 /s (about 15.6 Hz)
        (1.9, 5.7, 10.8),  # docs/model.md §3: at 1.9 grows at about 5.7 /s (about 10.8 Hz)
    ],
)
def test_unity_gain_dominant_pole(inertia, growth, frequency):
    loop = sampled.closed_loop(DEFAULT, UNITY, inertia)
    assert loop.growth_rate_per_s == pytest.approx(growth, abs=0.3)
    assert loop.dominant_frequency_hz == pytest.approx(frequency, abs=0.3)
    assert loop.stable == (growth < 0)


def test_no_feedback_boundary():
    # docs/model.md §3: no JTF stable up to about 3.6 kg m² without gravity
    no_gravity = from_dict({"plant": {"gravity": False}})
    (edge,) = sampled.critical_load_inertias(no_gravity, None, 0.05, 6.0, 20)
    assert edge.becomes == "unstable"
    assert edge.load_inertia == pytest.approx(3.6, rel=0.03)
    # the hanging payload adds a gravity stiffness m g r (about 50 N m/rad at these radii) to the
    # link, a few per cent of the position loop's kp: the boundary moves out, by under 10 %
    (with_gravity,) = sampled.critical_load_inertias(DEFAULT, None, 0.05, 6.0, 20)
    assert with_gravity.becomes == "unstable"
    assert 1.0 < with_gravity.load_inertia / edge.load_inertia < 1.10


def test_margins_agree_with_a_direct_frequency_sweep():
    # independent of python-control's margin code: L(e^{jw dt}) = C(z) P(z) evaluated point by
    # point with numpy on a dense grid, crossovers located by linear interpolation
    mine = sampled.pid_margins(DEFAULT)
    plant = sampled.rotor_plant(parameters.joint_parameters(DEFAULT))
    a, b, c = (np.asarray(m) for m in (plant.A, plant.B, plant.C))
    pid = PidGains.from_scenario(DEFAULT).transfer_function()
    f = np.linspace(1.0, 499.0, 100_001)
    z = np.exp(2j * np.pi * f * DEFAULT.control_period_s)
    resolvent = np.linalg.solve(
        z[:, None, None] * np.eye(a.shape[0]) - a, np.broadcast_to(b, (f.size, *b.shape))
    )
    loop = pid.frequency_response(f) * (c @ resolvent)[:, 0, 0]
    i = np.flatnonzero(np.diff(np.sign(np.abs(loop) - 1)))[0]
    crossover = np.interp(1.0, np.abs(loop[[i + 1, i]]), f[[i + 1, i]])
    phase = np.interp(crossover, f[i : i + 2], np.unwrap(np.angle(loop[i : i + 2], deg=True), period=360))
    assert mine.crossover_hz == pytest.approx(crossover, rel=1e-4)
    assert mine.phase_margin_deg == pytest.approx(180.0 + phase, abs=0.01)
    # -180 deg crossings below unit gain: the gain margin is the smallest factor that closes one
    crossings = np.flatnonzero(
        (np.diff(np.sign(loop.imag)) != 0) & (loop.real[:-1] < 0) & (np.abs(loop[:-1]) < 1)
    )
    gains = [np.interp(0.0, *sorted_pair(loop.imag[j : j + 2], np.abs(loop[j : j + 2]))) for j in crossings]
    assert mine.gain_margin == pytest.approx(1.0 / max(gains), rel=1e-4)


def sorted_pair(x, y):
    """Two samples ordered by x, as np.interp needs."""
    order = np.argsort(x)
    return x[order], y[order]


def test_sampled_plant_matches_fine_step_simulation():
    # exact ZOH + fractional delay against brute force: piecewise-constant delayed input,
    # integrated with matrix exponentials over 1/100 of a period
    p = parameters.joint_parameters(DEFAULT, 0.7)
    a, b, _ = discrete.continuous_plant(p)
    phi, g_old, g_new, _, d = discrete.sampled_plant(p)
    assert d == 0
    rng = np.random.default_rng(1)
    u = rng.standard_normal(12)
    x_exact = np.zeros(5)
    x_fine = np.zeros(5)
    sub = 100
    e_sub, g_sub = discrete.hold_integrals(a, b, p.dt / sub)
    for k in range(1, len(u)):
        x_exact = phi @ x_exact + g_old[:, 0] * u[k - 1] + g_new[:, 0] * u[k]
        for i in range(sub):
            t = i * p.dt / sub
            x_fine = e_sub @ x_fine + g_sub[:, 0] * (u[k - 1] if t < p.delay - 1e-12 else u[k])
    assert np.allclose(x_exact, x_fine, rtol=1e-9, atol=1e-12)


def test_sampled_plant_whole_period_delay():
    # a delay of exactly one period: x_{k+1} depends on u_{k-1} only
    scenario = from_dict({"actuator": {"delay_s": 0.001}})
    _, g_old, g_new, _, d = discrete.sampled_plant(parameters.joint_parameters(scenario))
    assert d == 1
    assert np.allclose(g_old, 0) and not np.allclose(g_new, 0)


def test_load_transfer_function_limits():
    # Lambda = tau_s/tau_n: ≈ J_l/J_r between the rotor pole b/J_r and the link resonance
    # sqrt(k_s/J_l) (rigid coupling), peaking at that resonance
    scenario = from_dict({"plant": {"gravity": False}})
    j = 1.9
    assert abs(transfer.load_response(scenario, [5.0], j)[0]) == pytest.approx(j / 0.2, rel=0.05)
    f = np.linspace(40, 65, 5001)
    peak = f[np.argmax(np.abs(transfer.load_response(scenario, f, j)))]
    assert peak == pytest.approx(math.sqrt(2.0e5 / j) / (2 * math.pi), rel=2e-3)
    tf = transfer.load_tf(scenario, j)
    assert np.allclose(tf(2j * np.pi * f[:50]), transfer.load_response(scenario, f[:50], j), rtol=1e-8)


def test_sensitivity_of_unity_feedback_at_20_hz():
    # S_t = S_d chi with chi = H Q - 1 (paper eq. 8): unity against no JTF is |H - 1| / |-1|,
    # in closed form from H = e^{-sT}/(tau s + 1), with and without the hold's (1 - e^{-s dt})/(s dt)
    s = 2j * np.pi * 20.0
    h = np.exp(-s * 0.0005) / (0.0015 * s + 1)
    hold = (1 - np.exp(-s * 0.001)) / (s * 0.001)
    for sampled_hold, expected in ((False, abs(h - 1)), (True, abs(h * hold - 1))):
        none = transfer.sensitivities(DEFAULT, [20.0], None, sampled=sampled_hold).torque
        unity = transfer.sensitivities(DEFAULT, [20.0], UNITY, sampled=sampled_hold).torque
        assert abs(unity / none)[0] == pytest.approx(expected, rel=1e-12)
    # docs/model.md §3: "about 12 dB" without the hold, about 10 dB with it
    assert 20 * np.log10(abs(h - 1)) == pytest.approx(-12.0, abs=0.5)
    assert 20 * np.log10(abs(h * hold - 1)) == pytest.approx(-10.0, abs=0.5)


def test_continuous_sensitivity_is_stable_and_close_to_sampled_at_low_frequency():
    s_d = transfer.sensitivity_tf(DEFAULT, 3, DEFAULT.control_period_s / 2)
    assert np.all(np.real(s_d.poles()) < 0)
    f = np.array([1.0, 5.0])
    sampled = transfer.sensitivities(DEFAULT, f, None).disturbance
    # measured 6.0e-5 relative (the Padé delay and the half-tick lag against the exact hold), held to 3e-4
    assert np.allclose(s_d(2j * np.pi * f), sampled, rtol=3e-4, atol=0)


def test_pid_helpers_are_the_controller():
    assert PidGains.from_scenario(DEFAULT) == PidGains(789.6, 4961.0, 25.13, 50.0, 0.001)
    c = PidGains.from_scenario(DEFAULT).transfer_function()
    # Tustin image of the continuous PID
    cont = transfer.pid_continuous(DEFAULT)
    f = np.array([0.5, 5.0, 20.0])
    warped = 2 / c.dt * np.tan(np.pi * f * c.dt)
    assert np.allclose(c.frequency_response(f), cont(1j * warped), rtol=1e-9)


def test_closed_loop_matrix_matches_python_control_feedback():
    # the hand-built sampled loop against python-control's interconnection of the same parts
    p = parameters.joint_parameters(DEFAULT, 0.7)
    phi, g_old, g_new, c_p, _ = discrete.sampled_plant(p)
    n = phi.shape[0]
    a = np.block([[phi, g_old], [np.zeros((1, n)), np.zeros((1, 1))]])
    b = np.vstack([g_new, [[1.0]]])
    plant = control.ss(a, b, np.hstack([c_p, np.zeros((2, 1))]), 0, p.dt)
    q = DiscreteFilter.from_continuous([0.003, 1.0], [0.001, 1.0], p.dt)
    pid = PidGains.from_scenario(DEFAULT).transfer_function()
    ctrl = control.ss(
        control.tf([[(-np.array(pid.num)).tolist(), list(q.num)]], [[list(pid.den), list(q.den)]], p.dt)
    )
    loop = control.feedback(plant, ctrl, sign=1)
    expected = np.sort_complex(np.linalg.eigvals(loop.A))
    mine = sampled.closed_loop(DEFAULT, q, 0.7).poles
    assert np.allclose(np.sort(np.abs(mine))[-6:], np.sort(np.abs(expected))[-6:], rtol=1e-8)


def test_critical_inertia_rejects_bad_range():
    with pytest.raises(JtfsimError, match="0 < lo < hi"):
        sampled.critical_load_inertias(DEFAULT, UNITY, 2.0, 1.0)


@pytest.mark.parametrize(
    "load_inertia, effects",
    [(0.7, []), (1.9, []), (0.7, [{"type": "armature", "inertia": 0.1}])],  # an effect's linear part too
)
def test_plant_matches_mujocos_own_linearisation(load_inertia, effects):
    import mujoco

    from jtfsim.plant import mjcf as model

    s = from_dict({"plant": {"link": {"load_inertia": load_inertia}, "effects": effects}})
    # mjd_transitionFD refuses actuators with a history buffer: linearise a copy without the
    # delay, and add the delay back analytically (the same e^{-jwT} on both sides)
    spec = model.build_spec(
        from_dict({**s.to_dict(), "actuator": {**s.to_dict()["actuator"], "delay_s": 0.0}})
    )
    spec.actuator("motor").nsample = 0
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)  # hanging at rest: the point the linear model linearises about
    n = 2 * m.nv + m.na
    a_fd, b_fd = np.zeros((n, n)), np.zeros((n, m.nu))
    mujoco.mjd_transitionFD(m, d, 1e-7, True, a_fd, b_fd, None, None)
    h = m.opt.timestep
    # MuJoCo's z = [q_rotor, q_sensor, v_rotor, v_sensor, act] -> x = [theta, omega, theta_l, omega_l, tau_d]
    t = np.array([[1, 0, 0, 0, 0], [0, 0, 1, 0, 0], [1, 1, 0, 0, 0], [0, 0, 1, 1, 0], [0, 0, 0, 0, 1.0]])
    a_d, b_d = t @ a_fd @ np.linalg.inv(t), t @ b_fd
    a, b, c = discrete.continuous_plant(parameters.joint_parameters(s))

    # poles: ln(eig)/h of the one-step map against the continuous model (implicitfast at
    # w h <= 0.25 is first-order in h: 0.2 % here, for the sensor mode at w h ~ 0.1)
    fd_poles = np.sort_complex(np.log(np.linalg.eigvals(a_d).astype(complex)) / h)
    assert_allclose(fd_poles, np.sort_complex(np.linalg.eigvals(a)), rtol=2e-3)

    delay = s.actuator.delay_s
    for f in (1.0, 5.0, 20.0, 50.0, 100.0):
        w = 2 * np.pi * f
        z = np.exp(1j * w * h)
        # u -> [theta, tau_s]; MuJoCo applies a step's force from its start: half a step of lag
        mujoco_side = (c @ np.linalg.solve(z * np.eye(5) - a_d, b_d)).ravel() * np.exp(
            -1j * w * (delay - h / 2)
        )
        model_side = (c @ np.linalg.solve(1j * w * np.eye(5) - a, b)).ravel() * np.exp(-1j * w * delay)
        assert_allclose(mujoco_side, model_side, rtol=5e-3)
