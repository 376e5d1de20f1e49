"""The serial engine's compiled whole run (numba) against its Python loop, bit for bit, over every family it covers."""

import warnings
from importlib import metadata

import numpy as np
import pytest
from conftest import ROOT
from numpy.testing import assert_array_equal

from jtfsim import assembly, scenario
from jtfsim.sim import compiled_tick, single

pytest.importorskip("numba")

# a fourth-order low-pass Q at 200 Hz (two second-order sections), designed by no cache
W = 2 * np.pi * 200
LOW_PASS = {"num": [W**4], "den": [1.0, 4 * W, 6 * W**2, 4 * W**3, W**4]}

# (scenario, overrides, with_values): short runs of each shipped family, and runs that end early
CASES = {
    "link none": ("dynamic_load_0.7_none", ["duration_s=0.2"], {}),
    "link unity": ("dynamic_load_0.7_unity", ["duration_s=0.2"], {}),
    "link H-inf": ("dynamic_load_0.7_hinf", ["duration_s=0.2"], {}),
    # from rest, 20 mrad off its reference: the first sample starts the derivative and the integral
    "link unity from rest": ("dynamic_load_0.7_unity", ["duration_s=0.2", "start_on_reference=false", "reference.offset=0.02"], {}),
    "link low-pass Q, setpoint weights": (
        "dynamic_load_0.7_unity", ["duration_s=0.2", "controller.pid.setpoint_weight.p=0.5",
                                   "controller.pid.setpoint_weight.d=0.0"], {"controller.torque_feedback": LOW_PASS},
    ),
    # unity at 1.9 kg m^2 grows into the torque limit: the anti-windup holds the integrator,
    # and saturated blocks end the run in a limit cycle
    "link unity 1.9, limit cycle": ("dynamic_load_1.9_unity", ["actuator.torque_limit=20", "stability.max_saturated_s=0.3"], {}),
    "link unity 1.9, error bound": ("dynamic_load_1.9_unity", ["stability.max_error_rad=0.002"], {}),
    # the sampler: seeded noise, encoder and torque quantisation, the sensor's offset and its drift
    "link sensor errors": (
        "dynamic_load_0.7_unity", ["duration_s=0.2", "controller.sensor_noise_rms=0.5", "controller.encoder_resolution_rad=1e-5",
                                   "controller.sensor_resolution_nm=0.05", "controller.sensor_offset_nm=0.3",
                                   "controller.sensor_drift_nm_per_s=2.0"], {},
    ),
    "chain, noise on joint 2": ("arm2_vertical_unity", ["duration_s=0.2"],
                                {"joints": [{}, {"reference": {"type": "sine", "amplitude": 0.0, "offset": 0.5},
                                                 "controller": {"sensor_noise_rms": 0.2}}]}),
    "disturbance push": ("ramp_disturbance_unity", ["duration_s=0.3"], {}),
    "chain unity, saturating": ("arm2_vertical_unity", ["duration_s=0.3", "actuator.torque_limit=30"], {}),
    "chain H-inf": ("arm2_horizontal_hinf", ["duration_s=0.2"], {}),
    "friction": ("friction_unity", ["duration_s=0.2"], {}),
    "ripple and cogging": ("ripple_unity", ["duration_s=0.2"], {}),
}


def load(name, overrides=(), values=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a robot description's dropped meshes
        s = scenario.load(ROOT / "scenarios" / f"{name}.yaml", list(overrides))
    return s.with_values(values) if values else s


@pytest.fixture
def compiled_calls(monkeypatch):
    """The number of compiled whole runs so far (a spy on `WholeRun.__call__`)."""
    calls = []
    original = compiled_tick.WholeRun.__call__

    def spy(self):
        calls.append(self)
        return original(self)

    monkeypatch.setattr(compiled_tick.WholeRun, "__call__", spy)
    return calls


def both_paths(s, monkeypatch, compiled_calls):
    """The run through the Python loop (everything Python), then through the compiled whole run."""
    setup = assembly.assemble(s)
    monkeypatch.setenv("JTFSIM_PYTHON_EFFECTS", "1")
    python = single.run(setup)
    monkeypatch.setenv("JTFSIM_PYTHON_EFFECTS", "0")
    before = len(compiled_calls)
    fast = single.run(setup)
    assert len(compiled_calls) == before + 1, "the compiled whole run was not used"
    return python, fast


def assert_identical(python, fast):
    assert fast.timeseries.keys() == python.timeseries.keys()
    for key, column in python.timeseries.items():
        assert_array_equal(fast.timeseries[key], column, err_msg=key, strict=True)
        # bit for bit: the signs of zeros too
        assert_array_equal(np.signbit(fast.timeseries[key]), np.signbit(column), err_msg=key)
    assert fast.metrics == python.metrics
    assert fast.joint_metrics == python.joint_metrics


@pytest.mark.parametrize("case", list(CASES))
def test_the_compiled_run_equals_the_python_loop(case, monkeypatch, compiled_calls):
    python, fast = both_paths(load(*CASES[case]), monkeypatch, compiled_calls)
    assert_identical(python, fast)
    if "limit cycle" in case:
        assert python.metrics.divergence.startswith("torque limit cycle")
        assert python.metrics.saturated_fraction > 0.05
    if "error bound" in case:
        assert python.metrics.divergence.startswith("tracking error beyond")
    if "saturating" in case:
        assert python.metrics.saturated_fraction > 0.05


def test_the_robot_with_a_filter_per_joint_equals_the_python_loop(monkeypatch, compiled_calls):
    try:
        metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed (the robots extra)")
    s = load("robot_panda_hinf", ["duration_s=0.1"], {"controller.torque_feedback": LOW_PASS})
    bent = [0.0, 0.3, 0.0, -1.8, 0.0, 1.8, 0.0]  # the shipped pose; unity Q on joints 1, 4 and 7
    s = s.with_values({"joints": [
        {"reference": {"type": "sine", "amplitude": 0.0, "offset": a}, **({"controller": {"torque_feedback": "unity"}} if i % 3 == 0 else {})}
        for i, a in enumerate(bent)
    ]})
    assert {j.torque_filter.order for j in assembly.assemble(s).joints} == {0, 4}
    python, fast = both_paths(s, monkeypatch, compiled_calls)
    assert_identical(python, fast)


@pytest.mark.parametrize("overrides", [["controller.law=pid_dob"], ["controller.law=pid_kalman"]])
def test_other_built_in_laws_take_the_python_loop(overrides, monkeypatch, compiled_calls):
    monkeypatch.setenv("JTFSIM_PYTHON_EFFECTS", "0")
    single.run(assembly.assemble(load("dynamic_load_0.7_unity", ["duration_s=0.05", *overrides])))
    assert compiled_calls == []


def test_a_users_law_an_observer_a_pick_up_and_the_switch_take_the_python_loop(monkeypatch, compiled_calls):
    monkeypatch.setenv("JTFSIM_PYTHON_EFFECTS", "0")
    setup = assembly.assemble(load("dynamic_load_0.7_unity", ["duration_s=0.05"]))

    class Proportional:
        def update(self, m):
            return 100.0 * (m.r - m.theta)

    single.run(setup.with_law(Proportional()))
    single.run(setup, observe=lambda k, m, d: None)
    single.run(assembly.assemble(load("arm2_vertical_unity", ["duration_s=0.05", "mechanism.payload.pick_up_s=0.02"])))
    monkeypatch.setenv("JTFSIM_PYTHON_TICKS", "1")
    single.run(setup)
    assert compiled_calls == []
    monkeypatch.setenv("JTFSIM_PYTHON_TICKS", "0")
    single.run(setup)
    assert len(compiled_calls) == 1


def test_an_effect_subclass_keeps_its_channels_in_python():
    from jtfsim.plant.rotor_effects import CoggingEffect

    class Shifted(CoggingEffect):  # a subclass may change what it logs
        def torque(self, theta):
            return super().torque(theta) + 1.0

    section = scenario.load(ROOT / "scenarios" / "ripple_unity.yaml").plant.effects[0]
    assert CoggingEffect(section).channel_terms() is not None
    assert Shifted(section).channel_terms() is None


def test_the_compiled_channels_equal_each_effects_log_bit_for_bit():
    # at rest (rate 0, no delivered torque) friction logs -0.0 and ripple 0 times its harmonic
    # sum, -0.0 where that sum is negative: the signs of zeros too; then random states
    from jtfsim.plant.rotor_effects import CoggingEffect, FrictionEffect, RippleEffect
    from jtfsim.sim.compiled_effects import channel_log
    from jtfsim.sim.effect_steps import channel_values

    effects = scenario.load(ROOT / "scenarios" / "ripple_unity.yaml").plant.effects
    own = [CoggingEffect(effects[0]), RippleEffect(effects[1]),
           FrictionEffect(scenario.load(ROOT / "scenarios" / "friction_unity.yaml").plant.effects[0])]
    rng = np.random.default_rng(3)
    theta = np.concatenate([[0.0, 3.0, -0.0], rng.uniform(-20, 20, 500)])
    omega = np.concatenate([[0.0, -0.0, 0.0], rng.normal(0, 0.1, 500)])
    tau_a = np.concatenate([[0.0, 0.0, -0.0], rng.normal(0, 50, 500)])
    expected = np.array([channel_values(own, *x) for x in zip(theta.tolist(), omega.tolist(), tau_a.tolist(), strict=True)])
    assert np.signbit(expected[:3]).any() and not np.signbit(expected[:3]).all()
    found = channel_log(own, theta, omega, tau_a)
    assert_array_equal(found, expected, strict=True)
    assert_array_equal(np.signbit(found), np.signbit(expected))
