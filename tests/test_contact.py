"""The environment: the wall renders k_e and b_e exactly, the engines agree bit for bit, and the
loop in contact predicts what the simulation does."""

import math

import mujoco
import numpy as np
import pytest
from numpy.testing import assert_array_equal

from jtfsim import assembly
from jtfsim.errors import JtfsimError
from jtfsim.experiments.bisection import Bracket
from jtfsim.experiments.contact_cases import pressed, refine
from jtfsim.linear.contact import contact_loop, stiffness_boundaries, with_stiffness
from jtfsim.plant.mjcf import build
from jtfsim.scenario import from_dict
from jtfsim.sim import lockstep, single

K_E, B_E, WALL = 2.0e4, 20.0, 0.1
MJ_MIN_IMPEDANCE = 1e-4  # MuJoCo's mjMINIMP (modeling chapter, "Impedance")


def wall(**values):
    data = {"plant": {"gravity": False}, "environment": {"type": "wall", "position_rad": WALL,
                                                          "stiffness": K_E, "damping": B_E}}
    for key, value in values.items():
        data[key] = value
    return from_dict(data)


def test_the_wall_renders_its_stiffness_and_damping_exactly():
    """The wall's torque from a run, fitted on penetration, link speed and link acceleration: k_e, b_e
    and the added inertia d/(1 - d) J_l that MuJoCo's soft-constraint equation predicts."""
    s = wall()
    mech = build(s)
    m = mech.model
    m.actuator_dynprm[0, 0] = 1e-6  # the motor's torque follows ctrl at once: a sine drives the contact
    d = mujoco.MjData(m)
    d.qpos[mech.joints[0].rotor_qpos] = WALL
    rows = []
    for i in range(3000):
        d.ctrl[0] = 60.0 + 40.0 * math.sin(2 * math.pi * 7.0 * i * m.opt.timestep)
        mujoco.mj_forward(m, d)
        link_angle = d.qpos[0] + d.qpos[1]
        rows.append((d.efc_force[:d.nefc].sum(), link_angle - WALL, d.qvel.sum(), d.qacc.sum()))
        mujoco.mj_step(m, d)
    rows = np.array(rows)
    touching = rows[:, 1] > 0
    assert touching.mean() > 0.9  # the run stays in contact: the fit sees the wall
    assert np.all(rows[~touching, 0] == 0.0)  # untouched: no force
    assert np.all(rows[:, 0] >= 0.0)  # the wall never pulls
    coefficients, *_ = np.linalg.lstsq(rows[touching, 1:], rows[touching, 0], rcond=None)
    link_inertia = s.plant.link.inertia
    added = MJ_MIN_IMPEDANCE / (1 - MJ_MIN_IMPEDANCE) * link_inertia
    # measured agreement ~1e-12 (round-off); tolerance 1e-8
    np.testing.assert_allclose(coefficients, [K_E, B_E, added], rtol=1e-8)


def test_static_stiffness_is_k_e():
    """A constant torque on the link, at rest against the wall: torque / penetration = k_e."""
    s = wall()
    mech = build(s)
    m, d = mech.model, mujoco.MjData(build(s).model)
    d.qpos[mech.joints[0].rotor_qpos] = WALL
    torque = 50.0
    d.xfrc_applied[mech.joints[0].link_body, 4] = mech.joints[0].axis * torque
    mujoco.mj_step(m, d, 40000)
    penetration = d.qpos[0] + d.qpos[1] - WALL
    assert abs(d.qvel).max() < 1e-9
    assert torque / penetration == pytest.approx(K_E, rel=1e-9)  # measured 3e-14


def test_the_held_mass_spring_damper():
    """Its inertia adds to the link's; its spring and damper act on the link angle."""
    stiffness, inertia = 3.0e3, 0.25
    s = from_dict({"plant": {"gravity": False},
                   "environment": {"type": "mass_spring_damper", "inertia": inertia, "stiffness": stiffness,
                                   "damping": 5.0, "position_rad": 0.0}})
    free = build(from_dict({"plant": {"gravity": False}})).model
    m = build(s).model
    full, bare = np.zeros((2, 2)), np.zeros((2, 2))
    for model, out in ((m, full), (free, bare)):
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, out)
    np.testing.assert_allclose(full - bare, inertia * np.ones((2, 2)), rtol=1e-12)  # the link's angle carries it
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = [0.01, 0.0], [0.3, 0.0]  # the link at 0.01 rad, turning at 0.3 rad/s, the sensor relaxed
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.qfrc_spring, [-stiffness * 0.01] * 2, rtol=1e-12)
    assert d.qfrc_damper[1] == pytest.approx(-5.0 * 0.3, rel=1e-12)  # on the sensor hinge: the tendon's alone


def test_a_chain_refuses_an_environment():
    with pytest.raises(JtfsimError, match="^environment: acts on the one-joint link only"):
        from_dict({"mechanism": {"type": "chain"}, "environment": {"type": "wall"}})
    with pytest.raises(JtfsimError, match="environment.stifness: unknown key; did you mean stiffness"):
        from_dict({"environment": {"type": "wall", "stifness": 1.0}})


def test_lockstep_equals_single_runs_with_the_wall():
    """Bit for bit, with the link driven into the wall and pressed against it, two laws."""
    from jtfsim.experiments.contact_cases import driven

    cases = [
        driven(wall(controller={"torque_feedback": "unity"}), 1e5, 0.5, 0.02, 20.0, 0.12),
        pressed(wall(), 2e4, 0.15),
        driven(wall(controller={"law": "pid_dob"}), 3e5, 0.2, 0.01, 10.0, 0.2),
    ]
    setups = [assembly.assemble(c) for c in cases]
    batch = lockstep.run_batch(setups, nthread=2)
    for s, together in zip(setups, batch, strict=True):
        alone = single.run(s)
        assert together.metrics == alone.metrics
        for name in ("theta", "theta_link", "tau_s", "u", "tau_d"):
            assert_array_equal(together.timeseries[name], alone.timeseries[name])
    assert np.max(np.abs(batch[0].timeseries["tau_s"])) > 5.0  # the wall was struck: the runs saw it


def test_the_integration_limit_of_a_stiff_wall():
    """The link on the wall is integrated stably while omega h < 2 (symplectic Euler, springs explicit):
    k_e + k_s < 4 J_l / h^2, the added inertia with it. The linear loop finds that limit."""
    s = wall(controller={"torque_feedback": "unity"})
    found = stiffness_boundaries(assembly.assemble(s), 1e8, 1e9, 3, rtol=1e-4)
    assert [t.becomes for t in found] == ["unstable"]
    h, link = s.simulation.timestep_s, s.plant.link.inertia * (1 + MJ_MIN_IMPEDANCE)
    closed_form = 4 * link / h**2 - s.plant.sensor.stiffness
    assert found[0].stiffness == pytest.approx(closed_form, rel=3e-3)  # measured 6e-4 (the rotor's coupling)


def test_the_loop_in_contact_predicts_the_run():
    """No torque feedback on a 1e5 N m/rad wall: the linear loop's growing mode is the run's."""
    base = wall(controller={"torque_feedback": "none"}, environment={"type": "wall", "stiffness": 1e5})
    run = single.run(assembly.assemble(pressed(base, 1e5, 2.0)))
    loop = contact_loop(with_stiffness(assembly.assemble(base), 1e5))
    mode = run.metrics.dominant_mode
    assert loop.growth_rate_per_s > 0.5 and run.metrics.stable is False
    assert mode.frequency_hz == pytest.approx(loop.dominant_frequency_hz, rel=2e-3)  # measured 1e-4
    assert mode.growth_rate_per_s == pytest.approx(loop.growth_rate_per_s, abs=0.03)  # measured 0.003 /s


LAWS = {"none": {"torque_feedback": "none"}, "unity": {"torque_feedback": "unity"},
        "hinf": {"torque_feedback": {"hinf": {}}}, "dob": {"law": "pid_dob"}, "kalman": {"law": "pid_kalman"},
        # the impedance law around unity JTF (the interaction experiment's): one boundary, 7059 N m/rad
        "impedance": {"law": "impedance", "torque_feedback": "unity", "impedance": {"stiffness": 2000.0, "damping": 5.0}}}


@pytest.mark.slow
@pytest.mark.parametrize("law", LAWS)
def test_every_boundary_in_k_e_agrees_within_5_percent(law):
    """The simulated boundaries, bisected to 0.5 % by the runs' own verdicts, within 5 % of the
    linear loop's, and every probe's verdict the linear loop's (its dominant pole's sign)."""
    base = wall(controller=LAWS[law], environment={"type": "wall", "stiffness": 1e4})
    found = stiffness_boundaries(assembly.assemble(base), 1e2, 1e8, 49)
    searches = [Bracket(law, base, t.stiffness, t.becomes, t.dominant_frequency_hz,
                        0.95 * t.stiffness, 1.05 * t.stiffness) for t in found]
    refine(searches, 0.005, 3.0)
    for search in searches:
        assert not search.note
        assert abs(search.simulation / search.linear - 1) < 0.05
        for k, stable in search.verdicts.items():
            assert stable is contact_loop(with_stiffness(assembly.assemble(base), k)).stable, (law, k)
    if not searches:  # no boundary in the range: the runs across it are stable, as the loop is
        for k in (1e3, 1e5, 1e7):
            assert contact_loop(with_stiffness(assembly.assemble(base), k)).stable
            assert single.run(assembly.assemble(pressed(base, k, 3.0))).metrics.stable is True, (law, k)


def test_impact_measures_on_a_known_bounce():
    """Two half-sine contacts then a hold: peak, contacts, rebound and settling from the closed form."""
    from jtfsim.experiments.interaction import impact_measures

    t = np.arange(0, 1.0, 1e-3)
    torque = np.zeros_like(t)
    angle = np.full_like(t, -0.01)  # off the wall at 0
    first, second = (t >= 0.1) & (t < 0.12), (t >= 0.2) & (t < 0.22)
    torque[first] = 50 * np.sin(np.pi * (t[first] - 0.1) / 0.02)
    torque[second] = 30 * np.sin(np.pi * (t[second] - 0.2) / 0.02)
    held = t >= 0.3
    torque[held], angle[held] = 20.0, 1e-3
    angle[(t >= 0.12) & (t < 0.2)] = -0.004  # the rebound's gap
    angle[(t >= 0.22) & (t < 0.3)] = -0.002  # a smaller one after the second contact
    angle[first | second] = 1e-4
    m = impact_measures(t, torque, angle, 0.0)
    assert m["contact_time_s"] == pytest.approx(0.101)  # the first sample with a positive torque
    assert m["peak_torque_nm"] == pytest.approx(50.0, rel=1e-3)
    assert m["contacts"] == 3 and m["rebound_rad"] == pytest.approx(0.004)  # the largest gap after the first contact
    assert m["hold_torque_nm"] == pytest.approx(20.0)
    assert m["settling_s"] == pytest.approx(0.3 - 0.101)


@pytest.mark.slow
def test_the_interaction_experiment_quick(tmp_path):
    """The quick experiment: every claim evaluated from its numbers, the report written."""
    from jtfsim.experiments import report
    from jtfsim.experiments.reproduce import named, run_experiments

    rep = run_experiments(named()["interaction"], quick=True)
    claims = {c["id"]: c for c in rep.summary["claims"]}
    assert set(claims) == {"i1", "i2", "i3", "i4", "i5", "i6", "p1", "z1", "z2", "z3", "z4"}
    assert all(c["holds"] is not None for c in claims.values())
    assert claims["i1"]["holds"] and claims["z4"]["holds"]  # every boundary within 5 %, the impedance law's too
    report.write(rep, tmp_path)
    assert (tmp_path / "report.md").read_text().count("Rampeltshammer") >= 2
    assert (tmp_path / "contact_growth.png").exists() and (tmp_path / "report.html").exists()


def test_a_wall_too_stiff_for_the_step_ends_cleanly():
    """Beyond the integration limit (omega h > 2) the run ends with a verdict, its logs finite."""
    run = single.run(assembly.assemble(pressed(wall(), 1e9, 0.4)))
    assert run.metrics.verdict in ("unstable", "non_finite") and run.metrics.stable is False
    assert all(np.all(np.isfinite(run.timeseries[name])) for name in ("theta", "tau_s", "u"))


def _summary(**changes):
    """A small interaction summary whose every claim holds (numbers chosen by hand), with `changes`."""
    def bound(linear, becomes, lo, hi):
        return {"becomes": becomes, "linear": linear, "dominant_frequency_hz": 50.0, "simulation": (lo * hi) ** 0.5,
                "bracket": [lo, hi], "relative_difference": (lo * hi) ** 0.5 / linear - 1, "runs": 2, "note": "",
                "verdicts": [[lo, becomes == "unstable"], [hi, becomes != "unstable"]]}
    band = [bound(1e5, "unstable", 0.95e5, 1.05e5), bound(1e6, "stable", 0.95e6, 1.05e6)]
    laws = ("none", "unity", "hinf", "dob", "kalman")
    s = {
        "agreement": 0.05, "resolution": 0.12,
        "boundaries": {"none": band, "unity": [], "hinf": [], "dob": band, "kalman": band},
        "checks": {"unity": [[1e3, "stable"]], "hinf": [[1e3, "stable"]]},
        "growth_per_s": {law: [-1.0, -0.5] for law in laws},
        "integration_limit": {"linear": 2.8e8, "closed_form": 2.8e8 * (1 - 1e-3), "timestep_s": 1e-4},
        "impact": {"passive_peak_nm": 60.0, "settle_band": 0.05, "laws": {
            law: {"peak_torque_nm": 60.0 + i, "contacts": 1 if law in ("unity", "hinf") else 3} for i, law in enumerate(laws)}},
        "comparison": {"laws": {law: {"noise_gain": 2.0 if law in ("unity", "hinf") else 0.1, "bandwidth_hz": 10.0,
                                      "contact_stable_everywhere": law in ("unity", "hinf")} for law in laws}},
    }
    for path, value in changes.items():
        node = s
        *head, last = path.split("__")
        for key in head:
            node = node[int(key)] if isinstance(node, list) else node[key]
        node[last] = value
    return {"interaction": s}


def test_the_interaction_claims_fail_when_their_numbers_do():
    from jtfsim.experiments.interaction_claims import interaction_claims

    def holds(**changes):
        return {c.id: c.holds for c in interaction_claims(_summary(**changes))}

    assert all(holds().values())
    assert holds(boundaries__none__0__bracket=[0.9e5, 1.05e5])["i1"] is False  # a bracket wider than 5 %
    assert holds(checks__unity=[[1e3, "unstable"]])["i1"] is False
    assert holds(growth_per_s__unity=[-1.0, 0.1])["i2"] is False
    assert holds(boundaries__kalman=[])["i3"] is False
    assert holds(integration_limit__closed_form=2.8e8 * 0.99)["i4"] is False
    assert holds(impact__laws__unity__peak_torque_nm=50.0)["i5"] is False
    assert holds(impact__laws__hinf__contacts=2)["i6"] is False
    assert holds(comparison__laws__kalman__noise_gain=3.0)["p1"] is False
