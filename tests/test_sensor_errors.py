"""Torque-sensor imperfections (controller.sensor_resolution_nm, sensor_offset_nm, sensor_drift_nm_per_s)."""

import numpy as np
import pytest
from conftest import simulate

from jtfsim import assembly, scenario
from jtfsim.errors import JtfsimError
from jtfsim.sim import lockstep

ERRORS = {"sensor_resolution_nm": 0.05, "sensor_offset_nm": 0.8, "sensor_drift_nm_per_s": -0.3}


def _scenario(feedback, **controller):
    return scenario.from_dict(
        {"duration_s": 1.0, "controller": {"torque_feedback": feedback, **controller}, "plant": {"gravity": True}}
    )


def test_measured_torque_is_the_offset_drifting_torque_quantised():
    # closed form: tau_m = q round((tau_s + o + d t)/q): on the grid of q, within q/2 of the biased torque
    ts = simulate(_scenario("unity", **ERRORS)).timeseries
    biased = ts["tau_s"] + 0.8 - 0.3 * ts["t"]
    q = 0.05
    assert np.max(np.abs(ts["tau_s_measured"] - biased)) <= q / 2 * (1 + 1e-12)
    steps = ts["tau_s_measured"] / q
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-9)
    assert np.ptp(ts["tau_s_measured"] - ts["tau_s"]) > 0.25  # the drift over 1 s is there


def test_without_torque_feedback_the_sensor_errors_change_nothing_but_the_log():
    ideal, flawed = simulate(_scenario("none")).timeseries, simulate(_scenario("none", **ERRORS)).timeseries
    for name in ("theta", "theta_link", "u", "tau_s"):
        np.testing.assert_array_equal(flawed[name], ideal[name])
    assert not np.array_equal(flawed["tau_s_measured"], ideal["tau_s_measured"])


def test_unity_feedback_feeds_the_offset_forward():
    # with Q = 1 an offset o is an extra o in the command at once (the integrator then trims it away):
    # the first tick's command differs by exactly the first measured torque's difference
    ideal, flawed = simulate(_scenario("unity")).timeseries, simulate(_scenario("unity", sensor_offset_nm=0.8)).timeseries
    assert flawed["u"][0] - ideal["u"][0] == pytest.approx(0.8, abs=1e-12)


def test_lockstep_equals_single_runs_with_sensor_errors():
    cases = [
        _scenario("unity", **ERRORS),
        _scenario("unity"),
        _scenario("unity", sensor_resolution_nm=0.02, sensor_noise_rms=0.1, encoder_resolution_rad=1e-5),
        _scenario("unity", sensor_drift_nm_per_s=0.5),
    ]
    batch = lockstep.run_batch([assembly.assemble(s) for s in cases], nthread=1)
    for s, together in zip(cases, batch, strict=True):
        for name, column in simulate(s).timeseries.items():
            np.testing.assert_array_equal(together.timeseries[name], column, err_msg=name)


def test_negative_resolution_is_refused_in_one_line():
    with pytest.raises(JtfsimError, match=r"^controller\.sensor_resolution_nm: .*greater than or equal to 0"):
        scenario.from_dict({"controller": {"sensor_resolution_nm": -0.1}})


def test_the_lane_sampler_gives_the_serial_samplers_signed_zeros():
    """Values quantised to zero from below: Python's round gives +0.0 (an int 0), numpy's rint -0.0.

    The two samplers must agree bit for bit, the sign of zero included (assert_array_equal would not see it).
    """
    import numpy as np

    from jtfsim.sim.sensing import LaneSampler, Sampler, SensorErrors

    errors = SensorErrors(quantum=0.01, dt=0.001)
    theta = np.array([-4e-5, -1e-9, 3e-5, -0.0, 0.25])  # encoder quantum 1e-4 rad
    tau = np.array([-0.004, -1e-12, 0.004, -0.0, 0.3])
    lanes = LaneSampler(np.full(theta.size, 1e-4), np.zeros((1, theta.size)), np.zeros(theta.size, bool), [errors] * theta.size)
    lane_theta, lane_tau = lanes.sample(0, theta, tau)
    serial = [Sampler(None, 1e-4, errors).sample(float(a), float(b)) for a, b in zip(theta, tau, strict=True)]
    expected_theta, expected_tau = (np.array(column) for column in zip(*serial, strict=True))
    assert np.array_equal(np.signbit(lane_theta), np.signbit(expected_theta)), (lane_theta, expected_theta)
    assert np.array_equal(np.signbit(lane_tau), np.signbit(expected_tau)), (lane_tau, expected_tau)
    np.testing.assert_array_equal(lane_theta, expected_theta)
    np.testing.assert_array_equal(lane_tau, expected_tau)
