"""A link that starts on its wall's edge (contact_wall): each side's loop against closed forms, never the average.

The oracle is the analytic loop on the stepped plant (jtfsim.plant.stepped: MuJoCo's implicitfast
step in closed form, no finite difference, no MuJoCo call) with the wall's k_e on the link as a
spring to ground (the link's gravity stiffness, explicit as MuJoCo integrates the wall) and, in
contact, the wall's added inertia d/(1 - d) J_l (docs/contact.md); free, without it.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import jtfsim
from jtfsim import assembly
from jtfsim.linear import contact, loop, mechanism, sampled
from jtfsim.plant.parameters import joint_parameters
from jtfsim.plant.stepped import stepped_plant

WALL = "contact_wall"


@pytest.fixture(scope="module")
def wall():
    s = jtfsim.load_scenario(WALL)
    return s, assembly.assemble(s)


def _oracle(s, compiled, stiffness: float, added_inertia: float) -> np.ndarray:
    """Poles of the stepped analytic loop with `stiffness` on the link and its inertia (1 + added_inertia) J_l."""
    p = joint_parameters(s)
    p = dataclasses.replace(
        p, gravity_stiffness=p.gravity_stiffness + stiffness, load_inertia=p.load_inertia * (1 + added_inertia)
    )
    realisation = sampled.law_realisation(s, compiled.torque_filter, compiled.law)
    plant = stepped_plant(p, s.simulation.timestep_s)
    return np.linalg.eigvals(loop.sampled_loop(p, realisation, inputs=False, plant=plant).a)


def _in_contact(s, compiled) -> np.ndarray:
    d = mujoco.mjMINIMP  # the wall's constant impedance (docs/contact.md)
    return _oracle(s, compiled, s.environment.stiffness, d / (1 - d))


def _worst_matched(poles: np.ndarray, oracle: np.ndarray) -> float:
    cost = np.abs(poles[:, None] - oracle[None, :])
    rows, cols = linear_sum_assignment(cost)
    return float(np.max(cost[rows, cols] / np.abs(oracle[cols])))


def test_analyze_on_the_wall_edge_reports_both_sides_and_is_stable_only_if_both_are(wall):
    s, compiled = wall
    free, touching = np.abs(_oracle(s, compiled, 0.0, 0.0)).max(), np.abs(_in_contact(s, compiled)).max()
    half = np.abs(_oracle(s, compiled, s.environment.stiffness / 2, 0.0)).max()  # what a centred difference holds
    assert free < 1 < touching and half < 1  # the oracle's sides: free decays, in contact grows (no JTF, 1e5)
    report = jtfsim.analyze(WALL, grid_points=8)
    edge = report["contact_edge"]
    # the analytic sides sample the continuous plant exactly: MuJoCo's step differs by its integrator,
    # measured 2.0e-8 (free) and 2.3e-6 (in contact) in |z|; tolerance 2e-5 (the half-wall loop is 1.4e-3 away)
    assert edge["free"]["max_pole_magnitude"] == pytest.approx(free, rel=2e-5)
    assert edge["in_contact"]["max_pole_magnitude"] == pytest.approx(touching, rel=2e-5)
    assert abs(edge["in_contact"]["max_pole_magnitude"] - half) > 50 * 2e-5
    growth = np.log(touching) / s.control_period_s  # +1.294 /s; the analytic side +1.292 (0.18 %)
    assert edge["in_contact"]["growth_rate_per_s"] == pytest.approx(growth, rel=5e-3)
    assert edge["free"]["stable"] and not edge["in_contact"]["stable"]
    assert report["stable"] is False and edge["stable"] is False
    assert report["max_pole_magnitude"] == pytest.approx(touching, rel=2e-5)  # the worse side's mode
    assert any("wall's edge" in w for w in report["warnings"])


def test_the_n_joint_loop_refuses_the_edge_and_its_two_sides_are_the_closed_forms(wall):
    s, compiled = wall
    with pytest.raises(jtfsim.JtfsimError) as err:
        mechanism.closed_loop(compiled)
    assert "\n" not in str(err.value) and "wall's edge" in str(err.value)
    # the free side at the start angle without the wall: the stepped loop to round-off (measured 6.0e-13)
    assert _worst_matched(contact.free_loop(compiled).poles, _oracle(s, compiled, 0.0, 0.0)) < 1e-9
    # pressed 1 mrad in: k_e and the added inertia on the link (measured 7.1e-8, pole by pole)
    assert _worst_matched(contact.contact_loop(compiled).poles, _in_contact(s, compiled)) < 1e-6


def test_a_link_within_the_differences_reach_of_the_wall_is_an_edge_and_one_beyond_it_is_not():
    for past, edge in ((5e-7, True), (-5e-7, True), (2e-6, False), (-2e-6, False)):
        # the wall at -past: the link at 0 rad is `past` into it (negative: clear of it)
        s = jtfsim.load_scenario(WALL).with_values({"environment.position_rad": -past})
        compiled = assembly.assemble(s)
        if edge:
            with pytest.raises(jtfsim.JtfsimError, match="wall's edge"):
                mechanism.closed_loop(compiled)
        else:
            mechanism.closed_loop(compiled)
        assert ("contact_edge" in jtfsim.analyze(s, grid_points=4)) is edge


def test_the_one_model_entry_points_refuse_the_edge_in_one_line_and_answer_off_it():
    for call in (jtfsim.linearize, jtfsim.sampled_loop, jtfsim.transfer_functions):
        with pytest.raises(jtfsim.JtfsimError) as err:
            call(WALL)
        assert "\n" not in str(err.value) and "wall's edge" in str(err.value)
    clear = jtfsim.load_scenario(WALL).with_values({"environment.position_rad": 0.01})
    import control

    free = jtfsim.linearize(clear)  # 10 mrad clear: the free link's loop, as without the wall
    bare = jtfsim.linearize(clear.with_values({"environment": {"type": "none"}}))
    assert np.abs(control.poles(free)).max() == pytest.approx(np.abs(control.poles(bare)).max(), rel=1e-12)


def test_check_calls_the_edge_stable_only_if_both_sides_are(tmp_path):
    from cli_helpers import run_cli

    data = jtfsim.load_scenario(WALL).with_values({"duration_s": 0.05}).to_dict()
    data["expect"] = {"linear": "stable"}
    import yaml

    path = tmp_path / "wall.yaml"
    path.write_text(yaml.safe_dump(data))
    code, out, _ = run_cli("check", path)
    assert code == 1, out
    assert "linear: expected stable, measured unstable" in out and "in-contact side" in out


def test_analyze_interaction_names_both_sides_of_the_scenarios_wall(wall):
    from jtfsim.linear.link_port_report import interaction_report, report_lines

    s, compiled = wall
    report = interaction_report(s, compiled.torque_filter, points=(2, 2))
    edge = report["contact_edge"]
    assert edge["in_contact"]["max_pole_magnitude"] == pytest.approx(np.abs(_in_contact(s, compiled)).max(), rel=2e-5)
    assert edge["free"]["stable"] and not edge["stable"]
    assert any("NOT stable on both sides" in line for line in report_lines(s.name, report))
