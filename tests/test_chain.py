"""Any mechanism: a three-link vertical chain with per-joint laws, effects and a user's law in both
engines; its linear loop against the simulated mode; the arm's user law and linear loop against
the built-in ones; the closed-form load ranges against MuJoCo's mass matrix."""

from __future__ import annotations

import math

import control
import mujoco
import numpy as np
import pytest
import yaml
from numpy.testing import assert_array_equal
from scipy.optimize import linear_sum_assignment

import jtfsim
from jtfsim import assembly
from jtfsim.controller import Realisation
from jtfsim.files import resources
from jtfsim.linear import loop, mechanism, sampled
from jtfsim.plant import mjcf
from jtfsim.plant.parameters import joint_parameters
from jtfsim.plant.stepped import stepped_plant
from jtfsim.scenario import from_dict
from jtfsim.scenario.mechanism import load_behind
from jtfsim.sim import lockstep, single

LINKS = [
    {"length": 0.35, "mass": 2.0, "com": 0.175, "inertia": 0.0204, "motor_mass": 5.0},
    {"length": 0.30, "mass": 1.5, "com": 0.15, "inertia": 0.01125, "motor_mass": 3.0},
    {"length": 0.25, "mass": 1.0, "com": 0.125, "inertia": 0.0052, "motor_mass": 2.0},
]
COGGING = {"type": "cogging", "harmonics": [{"periods_per_rev": 8, "amplitude": 0.05}]}


def _chain(duration=1.5, **extra):
    """Three links hanging straight down (joint 1 at -pi/2), a 2 mrad step on every joint."""
    data = {
        "duration_s": duration,
        "mechanism": {"type": "chain", "plane": "vertical", "links": LINKS, "payload": {"mass": 1.0}},
        "reference": {"type": "step", "amplitude": 0.002, "time_s": 0.05},
        "joints": [
            {"reference": {"type": "sine", "amplitude": 0.0, "offset": -math.pi / 2}, "plant": {"effects": [COGGING]}},
            {"controller": {"law": "pid_dob"}},
            {},
        ],
        "controller": {"torque_feedback": "unity"},
        **extra,
    }
    return from_dict(data)


class Pd:
    """A user's law on every joint: u = kp (r - theta) - kd (theta - theta_prev)/dt + g tau_s."""

    def __init__(self, kp, kd, g, dt):
        self.kp, self.kd, self.g, self.dt, self.prev = np.asarray(kp), np.asarray(kd), np.asarray(g), dt, None

    def reset(self):
        self.prev = None

    def update(self, m):
        prev = m.theta if self.prev is None else self.prev
        self.prev = m.theta.copy()
        return self.kp * (m.r - m.theta) - self.kd * (m.theta - prev) / self.dt + self.g * m.tau_s

    def realisation(self, dt):
        # written out here, independently of the law's code: state theta_(k-1) per joint
        n, kd = self.kp.size, self.kd / dt
        b, d = np.zeros((n, 3 * n)), np.zeros((n, 3 * n))
        for i in range(n):
            b[i, 3 * i + 1] = 1.0
            d[i, 3 * i], d[i, 3 * i + 1], d[i, 3 * i + 2] = self.kp[i], -(self.kp[i] + kd[i]), self.g[i]
        return Realisation(np.zeros((n, n)), b, np.diag(kd), d, dt)


def _pd(scenario, g1=1.0):
    return Pd([2500.0, 1500.0, 800.0], [60.0, 30.0, 15.0], [g1, 1.0, 1.0], scenario.control_period_s)


def _assert_same_runs(a, b):
    assert list(a.timeseries) == list(b.timeseries)
    for name in a.timeseries:
        assert_array_equal(a.timeseries[name], b.timeseries[name], err_msg=name)
    assert a.metrics == b.metrics and a.joint_metrics == b.joint_metrics


def test_a_three_link_chain_runs_its_per_joint_laws_and_effects_bit_identically_in_both_engines():
    quiet = {"controller": {"torque_feedback": "none"}}  # a stable chain: the disturbance's effect stands out
    s = _chain(0.5, disturbance={"type": "step", "amplitude": 0.5, "time_s": 0.2, "joint": 3}, **quiet)
    compiled = assembly.assemble(s)
    alone = single.run(compiled)
    assert alone.metrics.final_time_s == pytest.approx(s.duration_s)  # the whole run, no early end
    (batched,) = lockstep.run_batch([compiled], nthread=1)
    _assert_same_runs(alone, batched)
    # the effect, the disturbance and the observer law act where they were put, and only there
    ts = alone.timeseries
    assert "cogging_torque_1" in ts and "cogging_torque_2" not in ts
    assert np.abs(ts["disturbance_3"]).max() == 0.5 and not ts["disturbance_1"].any()
    assert [type(j.law).__name__ for j in compiled.joints] == ["PidJtf", "PidCompensated", "PidJtf"]
    cogging = 0.05 * np.sin(8 * ts["theta_1"])  # the section's harmonic at the logged angle
    np.testing.assert_allclose(ts["cogging_torque_1"], cogging, rtol=0, atol=1e-12)
    # a torque d along joint 3 on its link is carried by its sensor: tau_s_3 moves by -d (the
    # link's J th_l'' = tau_s + d, near rest), as the one joint's does; measured -0.50 N m
    undisturbed = single.run(assembly.assemble(_chain(0.5, **quiet))).timeseries
    late = ts["t"] > 0.3
    assert np.mean(ts["tau_s_3"][late] - undisturbed["tau_s_3"][late]) == pytest.approx(-0.5, rel=0.2)


def test_a_users_law_on_every_joint_runs_bit_identically_in_both_engines():
    s = _chain(0.4)
    compiled = assembly.assemble(s).with_law(_pd(s))
    alone = single.run(compiled)
    batched = lockstep.run_batch([compiled, compiled], nthread=2)
    for result in batched:
        _assert_same_runs(alone, result)


@pytest.mark.parametrize("g1", [1.0, 0.8])
def test_the_chains_linear_loop_has_the_simulated_dominant_mode(g1):
    s = _chain(duration=2.0, joints=[{"reference": {"type": "sine", "amplitude": 0.0, "offset": -math.pi / 2}}, {}, {}])
    law = _pd(s, g1)
    loop = jtfsim.linearize(s, law=law)
    poles = control.poles(loop)
    dominant = poles[np.argmax(np.abs(poles))]
    growth = math.log(abs(dominant)) / s.control_period_s
    mode = jtfsim.simulate(s, law=law).joint_metrics[0].dominant_mode
    # measured: growth +2.887 linear and +2.885 /s simulated (g1 = 1), -8.706 and -8.709 (g1 = 0.8)
    assert (growth > 0) == (g1 == 1.0)
    assert mode.growth_rate_per_s == pytest.approx(growth, rel=0.02)
    assert mode.frequency_hz == pytest.approx(abs(np.angle(dominant)) / (2 * math.pi * s.control_period_s), rel=0.01)


class ProportionalJtf:
    """pid_jtf with ki = kd = 0 restated as a user's law: u = kp (b r - theta) + q tau_s, clipped."""

    def __init__(self, kp, weight, q):
        self.kp, self.weight, self.q = kp, weight, q

    def update(self, m):
        return self.kp * (self.weight * m.r - m.theta) + self.q * m.tau_s


def test_on_the_arm_a_users_proportional_jtf_is_the_built_in_law():
    s = jtfsim.load_scenario("arm2_vertical_unity", {"duration_s": 0.5, "controller.pid.ki": 0.0, "controller.pid.kd": 0.0})
    pid = s.controller.pid
    built_in = jtfsim.simulate(s)
    users = jtfsim.simulate(s, law=ProportionalJtf(pid.kp, pid.setpoint_weight.p, 1.0))
    worst = max(np.abs(built_in[f"theta_{i}"] - users[f"theta_{i}"]).max() for i in (1, 2))
    assert worst <= 1e-9  # the bound; measured 0 (the same floats)
    # and the arm sags under gravity, so the comparison is not of two motionless runs
    assert np.abs(built_in["theta_1"] - built_in["theta_1"][0]).max() > 1e-3


@pytest.mark.slow  # the full report (a 5 x 27 stability map); the linear loop itself is checked above
def test_on_the_arm_linearize_has_the_poles_analyze_reports():
    report = jtfsim.analyze("arm2_horizontal_unity")
    poles = control.poles(jtfsim.linearize("arm2_horizontal_unity"))
    assert np.abs(poles).max() == pytest.approx(report["max_pole_magnitude"], rel=1e-9)
    shown = sorted((p["magnitude"], p["frequency_hz"]) for p in report["poles"])
    found = sorted(
        (abs(p), abs(np.angle(p)) / (2 * math.pi * 1e-3)) for p in poles if p.imag >= 0 and abs(p) >= shown[0][0]
    )
    np.testing.assert_allclose(found[-len(shown):], shown, rtol=1e-9)


def test_the_closed_form_load_behind_each_sensor_is_mujocos_on_three_links():
    s = _chain(joints=[])
    m = mjcf.build(s).model
    d = mujoco.MjData(m)
    rotors = [s.plant.rotor.inertia] * 3
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(10):
        q = rng.uniform(-math.pi, math.pi, 3)
        d.qpos[:] = [q[0], 0.0, q[1], 0.0, q[2], 0.0]  # rotor, sensor per joint; sensors undeflected
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        for joint, sensor_dof in ((1, 1), (2, 3), (3, 5)):  # the sensor coordinate moves everything behind it
            closed = load_behind(s.chain, joint, rotors, tuple(q[joint:]), 1.0)
            worst = max(worst, abs(full[sensor_dof, sensor_dof] - closed))
    assert worst <= 1e-9  # measured: round-off (1e-15 kg m^2)


def test_every_entry_point_answers_for_a_chains_joint_or_refuses_in_one_line():
    for call in (
        lambda: jtfsim.transfer_functions("arm2_horizontal_none"),
        lambda: jtfsim.pid_loop("arm2_horizontal_none"),
        lambda: jtfsim.design_q("arm2_horizontal_hinf"),
        lambda: jtfsim.linearize("arm2_horizontal_none", load_inertia=1.0),
        lambda: jtfsim.analyze(_chain()),
    ):
        with pytest.raises(jtfsim.JtfsimError) as err:
            call()
        assert "\n" not in str(err.value)
    # per joint: the joint's own scenario, its load the one behind its sensor at the start
    own = jtfsim.load_scenario("arm2_horizontal_none").joint(2)
    tf = jtfsim.transfer_functions("arm2_horizontal_none", joint=2)
    assert tf.Lambda.dcgain() == pytest.approx(jtfsim.transfer_functions(own).Lambda.dcgain(), rel=1e-12)


def _one_joint_shipped() -> list[str]:
    """The shipped scenarios on the one-joint link (no ``mechanism``, or ``type: link``), read from their files."""
    names = []
    for name in jtfsim.shipped_scenarios():
        data = yaml.safe_load(resources.scenario_file(name).read_text())
        if (data.get("mechanism") or {}).get("type", "link") == "link":
            names.append(name)
    return names


# the link starts on the wall's edge: the contact is on for one side of the centred difference and
# off for the other, so MuJoCo's linearisation holds half the wall's stiffness (measured: the oracle
# with k_e / 2 on the link matches it to 1.1e-5, the free link's misses by 0.22); no linear model holds there
AT_A_CONTACT_EDGE = {"contact_wall"}


def _cogging_stiffness(scenario, angle: float) -> float:
    """-d/dtheta of the cogging torque sum A sin(n theta + phi) at `angle`, in closed form [N m/rad]:
    the stiffness MuJoCo's passive dcmotor cogging puts on the rotor, which the linear model leaves out."""
    return -sum(
        h.amplitude * h.periods_per_rev * math.cos(h.periods_per_rev * angle + h.phase_rad)
        for effect in scenario.plant.effects or ()
        if effect.type == "cogging"
        for h in effect.harmonics
    )


def _worst_matched(poles: np.ndarray, oracle: np.ndarray) -> float:
    """max |z - z_oracle| / |z_oracle| over the pairing of the two sets that minimises the total distance."""
    assert poles.size == oracle.size
    cost = np.abs(poles[:, None] - oracle[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols] / np.abs(oracle[cols])))


@pytest.mark.parametrize("name", sorted(set(_one_joint_shipped()) - AT_A_CONTACT_EDGE))
def test_on_every_one_joint_scenario_the_n_joint_loop_has_the_stepped_analytic_loops_poles(name):
    """The N-joint loop (MuJoCo's step by finite differences, the delay restored on the step grid)
    against the analytic one-joint loop on the stepped plant (MuJoCo's implicit step in closed form,
    jtfsim.plant.stepped), each pole against its partner."""
    s = jtfsim.load_scenario(name)
    compiled = assembly.assemble(s)
    fd = mechanism.closed_loop(compiled).poles
    p = joint_parameters(s)
    plant = stepped_plant(p, s.simulation.timestep_s, rotor_stiffness=_cogging_stiffness(s, mechanism.start_angles(s)[0]))
    realisation = sampled.law_realisation(s, compiled.torque_filter, compiled.law)
    oracle = np.linalg.eigvals(loop.sampled_loop(p, realisation, inputs=False, plant=plant).a)
    # measured worst: 7.5e-13 without cogging; 1.3e-10 with it (the centred difference's truncation,
    # (n eps)^2 / 6 on the slope of a 288-per-revolution harmonic at eps = 1e-6)
    assert _worst_matched(fd, oracle) < 1e-9


def test_on_the_link_the_exactly_sampled_model_differs_from_the_n_joint_loop_by_the_integrator():
    """H-infinity's nominal plant samples the continuous plant exactly: it misses MuJoCo's step by
    the integrator's own error, which the stepped model above does not have."""
    s = jtfsim.load_scenario("dynamic_load_0.7_unity")
    compiled = assembly.assemble(s)
    fd = mechanism.closed_loop(compiled)  # MuJoCo's step, linearised
    exact = sampled.closed_loop(s, compiled.torque_filter, law=compiled.law)  # matrix exponentials
    # measured: |z| 8.9e-6 apart, growth 0.15 % (-5.741 and -5.750 /s), 15.57 Hz both: the
    # integrator's own error at the 0.1 ms step, not the 1e-9 of two exact models
    assert fd.max_pole_magnitude == pytest.approx(exact.max_pole_magnitude, rel=2e-5)
    assert fd.growth_rate_per_s == pytest.approx(exact.growth_rate_per_s, rel=5e-3)
    assert fd.dominant_frequency_hz == pytest.approx(exact.dominant_frequency_hz, rel=1e-3)


@pytest.mark.parametrize(
    ("command", "fragment"),
    [("design", "each joint of a chain has its own Q")],  # datasheet answers per joint: tests/test_datasheet_runs.py
)
def test_the_commands_that_answer_for_one_joint_refuse_a_chain_in_one_line(tmp_path, command, fragment):
    from cli_helpers import assert_one_error_line, run_cli

    code, _, stderr = run_cli(command, "arm2_horizontal_hinf", "--out", tmp_path / "out")
    assert_one_error_line(code, stderr, fragment)
    assert not (tmp_path / "out").exists()
