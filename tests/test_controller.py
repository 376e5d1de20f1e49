"""Controller and filters, exactly, without MuJoCo."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import signal

from jtfsim.controller import DiscreteFilter, JointController, PidGains, SosRunner
from jtfsim.sim.sensing import Sampler

DT = 1e-3
GAINS = PidGains(kp=789.6, ki=4961.0, kd=25.13, derivative_filter_hz=50.0, dt=DT)


def pid_only(limit=float("inf")):
    """The controller with Q = 0: just the PID."""
    return JointController(GAINS, DiscreteFilter.gain(0.0, DT), torque_limit=limit)


def test_pid_ticks_by_hand():
    pid = pid_only()
    alpha, w = 2 / DT, 2 * math.pi * 50.0
    a, b = (alpha - w) / (alpha + w), 25.13 * w * alpha / (alpha + w)
    # tick 0: e = 0.1, y = 0: P + half of the trapezoid (previous error taken equal), no derivative kick
    u0 = pid.update(0.1, 0.0, 0.0)
    assert u0 == pytest.approx(789.6 * 0.1 + 0.5 * 4961 * DT * (0.1 + 0.1))
    integral = 0.5 * 4961 * DT * 0.2
    # tick 1: r = 0.1, theta = 0.05 (e = 0.05): derivative on the measurement only
    u1 = pid.update(0.1, 0.05, 0.0)
    d1 = a * 0.0 - b * 0.05
    assert u1 == pytest.approx(789.6 * 0.05 + integral + 0.5 * 4961 * DT * (0.05 + 0.1) + d1)


def test_integrator_clamps_while_saturated():
    ctl = pid_only(limit=10.0)
    for _ in range(200):
        assert ctl.update(1.0, 0.0, 0.0) == 10.0  # kp * 1 alone exceeds the limit
    assert ctl.integral == 0.0  # clamping: error pushes further into the limit
    # out of saturation the trapezoid integrates again: (e_k + e_k-1) dt ki / 2
    ctl.update(-0.001, 0.0, 0.0)
    assert ctl.integral == pytest.approx(0.5 * 4961 * DT * (1.0 - 0.001))


def test_pid_transfer_function_matches_the_runner():
    # C(z) is what linear analysis uses; with r = 0 it must equal the runner tick for tick
    # a leading zero sample starts the runner from rest, as lfilter assumes
    x = np.concatenate([[0.0], np.random.default_rng(0).standard_normal(300)])
    pid = pid_only()
    out = [pid.update(0.0, y, 0.0) for y in x]
    c = GAINS.transfer_function()
    expected = signal.lfilter(c.num, c.den, -x)
    assert_allclose(out, expected, rtol=1e-9, atol=1e-9)


def test_positive_torque_feedback_sign():
    ctl = JointController(GAINS, DiscreteFilter.gain(1.0, DT), torque_limit=150.0)
    # no error, no motion: the command is exactly the measured sensor torque (u = PID + Q tau_s)
    assert ctl.update(0.0, 0.0, 12.5) == pytest.approx(12.5)


@pytest.mark.parametrize(
    ("num", "den"), [([1.0], [1 / (2 * math.pi * 80), 1.0]), ([0.2, 1.0], [0.001, 0.05, 1.0])]
)
def test_tustin_equals_continuous_at_warped_frequency(num, den):
    # bilinear transform identity: H_d(exp(j w dt)) = H_c(j (2/dt) tan(w dt / 2)), exact
    filt = DiscreteFilter.from_continuous(num, den, DT)
    f = np.linspace(1, 450, 50)
    warped = (2 / DT) * np.tan(np.pi * f * DT)
    continuous = np.polyval(num, 1j * warped) / np.polyval(den, 1j * warped)
    assert_allclose(filt.frequency_response(f), continuous, rtol=1e-9)
    # and close to the unwarped response well below Nyquist (1 % up to a tenth of it)
    low = f[f <= 50]
    direct = np.polyval(num, 2j * np.pi * low) / np.polyval(den, 2j * np.pi * low)
    assert_allclose(filt.frequency_response(low), direct, rtol=1e-2)


def test_tustin_step_response_tracks_continuous():
    tau = 0.01
    filt = DiscreteFilter.from_continuous([1.0], [tau, 1.0], DT)
    t = np.arange(200) * DT
    y = filt.lfilter(np.ones_like(t))
    # Tustin acts like the continuous filter half a sample later: 1 - exp(-(t + dt/2)/tau),
    # within 0.5 % of the final value (the warping error of tau/dt = 10)
    assert_allclose(y, 1 - np.exp(-(t + DT / 2) / tau), atol=5e-3)


def test_sos_runner_equals_scipy():
    filt = DiscreteFilter.from_continuous([1, 30, 400], [1, 60, 9000], DT)
    x = np.random.default_rng(1).standard_normal(500)
    runner = SosRunner(filt)
    assert_allclose([runner.update(v) for v in x], filt.lfilter(x), rtol=1e-12, atol=1e-12)


def test_sampler_is_seeded_and_quantises():
    noise = np.random.default_rng(3).standard_normal(5) * 0.5
    a = Sampler(noise, 0.01)
    b = Sampler(noise.copy(), 0.01)
    sa = [a.sample(0.01234, 1.0) for _ in range(5)]
    sb = [b.sample(0.01234, 1.0) for _ in range(5)]
    assert_array_equal(sa, sb)
    assert all(theta == pytest.approx(0.01) for theta, _ in sa)
    assert len({tau for _, tau in sa}) == 5


@pytest.mark.parametrize(("p_weight", "d_weight"), [(1.0, 1.0), (1.0, 0.0), (0.5, 0.3)])
def test_setpoint_weights_by_hand(p_weight, d_weight):
    # u = kp (b r - y) + ki integral(r - y) + kd D(c r - y): two ticks of a moving reference
    gains = PidGains(789.6, 4961.0, 25.13, 50.0, DT, p_weight, d_weight)
    pid = JointController(gains, DiscreteFilter.gain(0.0, DT), torque_limit=float("inf"))
    a, g = gains.derivative_coefficients
    half = 0.5 * 4961 * DT
    u0 = pid.update(0.1, 0.0, 0.0)  # no derivative kick on the first sample
    assert u0 == pytest.approx(789.6 * p_weight * 0.1 + half * 0.2)
    u1 = pid.update(0.3, 0.05, 0.0)
    derivative = g * ((d_weight * 0.3 - 0.05) - (d_weight * 0.1 - 0.0))
    integral = half * 0.2 + half * (0.25 + 0.1)
    assert u1 == pytest.approx(789.6 * (p_weight * 0.3 - 0.05) + integral + derivative)


def test_setpoint_weights_leave_the_feedback_path_alone():
    # C(z) (from -y) does not depend on b and c; C_r(z) (from r) does: kp b + I(z) + c D(z)
    plain = PidGains(789.6, 4961.0, 25.13, 50.0, DT)
    weighted = PidGains(789.6, 4961.0, 25.13, 50.0, DT, 0.5, 0.0)
    assert weighted.transfer_function() == plain.transfer_function()
    assert plain.reference_transfer_function() == plain.transfer_function()
    # the runner's response to r with y = 0 is C_r(z)
    r = np.concatenate([[0.0], np.random.default_rng(2).standard_normal(200)])
    pid = JointController(weighted, DiscreteFilter.gain(0.0, DT), torque_limit=float("inf"))
    out = [pid.update(x, 0.0, 0.0) for x in r]
    c_r = weighted.reference_transfer_function()
    assert_allclose(out, signal.lfilter(c_r.num, c_r.den, r), rtol=1e-9, atol=1e-9)
