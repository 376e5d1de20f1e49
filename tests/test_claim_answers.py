"""The arm's, the ripple's, the friction's and the inner loops' claims fed hand-built summaries at
and beyond each criterion's edge (no simulation), and the arm's stability map fed growth rates
whose sign is known."""

import copy

import pytest
from test_claims import holds, passing_summary
from test_inner_loops import _summary as inner_summary

from jtfsim.experiments import arm2, arm2_boundaries, friction, ripple
from jtfsim.experiments.inner_loop_claims import inner_loop_claims


def _held(claims) -> dict[str, bool]:
    return {c.id: c.holds for c in claims}


def test_significantly_needs_unity_as_well_as_hinf():
    """(d): 'reduced significantly when either unity gain or H-inf ... are applied': no JTF's error
    2.9 x unity's (below the factor 3) fails it even with H-inf's factor 4.3."""
    s = passing_summary()
    s["dynamic_load"]["cases"]["0.7/unity"]["rms_error_rad"] = 1.5e-3 / 2.9
    assert not holds(s)["d"]
    assert holds(passing_summary())["d"]


def _arm():
    stable = {"verdict": "stable"}
    grid = {"stable_fraction": 1.0, "elbow_rad": [0.0, 2.6], "payload_kg": [0.0, 3.0]}
    return {"arm2": {
        "coupling": {"cases": {
            "none": {"reduction": 1.0, "predicted_reduction": 1.0, "linear_stable": True, **stable},
            "hinf": {"reduction": 6.0, "predicted_reduction": 6.0, "linear_stable": True, **stable},
        }},
        "invariance": {"laws": {
            "hinf": {"bandwidth_spread": 1.1, "peak_sensitivity_spread_db": 0.5},
            "none": {"bandwidth_spread": 1.8, "peak_sensitivity_spread_db": 3.0},
        }},
        "boundaries": {
            "hinf_map": dict(grid), "hinf_disturbance_map": dict(grid), "payload_for_elbow_kg": 2.0,
            "elbow": {"linear": 1.0, "simulated": 1.01, "relative_difference": 0.01},
            "payload": {"linear": 2.0, "simulated": 2.02, "relative_difference": 0.01},
        },
        "gravity": {"cases": {"hinf": {"peak_sag_1_rad": 0.1, **stable}, "none": {"peak_sag_1_rad": 1.0, **stable}}},
        "pick_up": {"mass_kg": 2.0, "cases": {"none": {"change": 2.0, **stable}, "hinf": {"change": 1.1, **stable}}},
    }}


def _arm_with(change):
    s = copy.deepcopy(_arm())
    change(s["arm2"])
    return _held(arm2.arm_claims(s))


def test_the_arms_passing_summary_passes():
    assert all(_held(arm2.arm_claims(_arm())).values())


@pytest.mark.parametrize(("simulated", "holds_"), [(6.0 * 1.19, True), (6.0 * 1.21, False), (6.0 * 0.79, False)])
def test_arm1_holds_within_20_percent_of_the_linear_prediction(simulated, holds_):
    assert _arm_with(lambda a: a["coupling"]["cases"]["hinf"].update(reduction=simulated))["arm1"] is holds_


@pytest.mark.parametrize("law", ["none", "hinf"])
def test_arm1_needs_both_compared_loops_linearly_stable(law):
    assert not _arm_with(lambda a: a["coupling"]["cases"][law].update(linear_stable=False))["arm1"]


@pytest.mark.parametrize(("key", "claim"), [("hinf_map", "arm6a"), ("hinf_disturbance_map", "arm6b")])
def test_arm6_needs_every_point_of_its_own_map(key, claim):
    held = _arm_with(lambda a: a["boundaries"][key].update(stable_fraction=0.96))
    assert not held[claim]
    assert held["arm6b" if claim == "arm6a" else "arm6a"]


def test_the_arm_map_counts_only_decaying_points_and_maps_each_design(monkeypatch):
    """Growth rates of known sign put in for the linear loop: the load design decays everywhere
    (-1 /s), the disturbance design grows slowly everywhere (+0.5 /s: unstable however slow)."""
    growth = {"unity": -1.0, "hinf": -1.0, "hinf_disturbance": 0.5}
    monkeypatch.setattr(arm2_boundaries, "linear_growth", lambda overrides, payload, elbow, law="unity": growth[law])
    monkeypatch.setattr(arm2_boundaries, "simulated_growth", lambda *args: -1.0)
    bounds = arm2_boundaries.unity_boundaries({}, quick=True)
    assert bounds["hinf_map"]["stable_fraction"] == 1.0
    assert bounds["hinf_disturbance_map"]["stable_fraction"] == 0.0


def _ripple(misfit_db):
    row = {"frequency_hz": 10.0, "effect": "cogging",
           "attenuation_db": {"unity": 12.0, "hinf": 20.0},
           "predicted_attenuation_db": {"unity": 12.0 + misfit_db, "hinf": 20.0 - misfit_db},
           "paper_ratio_db": {"unity": 5.0, "hinf": 5.0}}
    return {"ripple": {"harmonics": [row]}}


@pytest.mark.parametrize(("misfit", "holds_"), [(0.99, True), (1.01, False), (3.0, False)])
def test_ripple_prediction_claims_hold_within_1_db(misfit, holds_):
    held = _held(ripple.ripple_claims(_ripple(misfit)))
    assert held["r1"] is holds_ and held["r3"] is holds_


def _friction(main, other):
    case = {"finite": True, "verdict": "undetermined", "peak_growth_ratio": 1.0}
    return {"friction": {
        "cases": {"sine/none": case, "sine/unity": case, "sine/hinf": case},
        "window_s": [0.05, 0.3],
        "reversal_error_reduction_db": {"unity": main, "hinf": main},
        "reversal_error_reduction_db_by_window_end": {"0.2": {"unity": other, "hinf": other},
                                                      "0.4": {"unity": main, "hinf": main}},
    }}


@pytest.mark.parametrize(("main", "other", "holds_"), [(2.0, 1.0, True), (2.0, -0.1, False), (-0.1, 2.0, False)])
def test_friction_reduction_must_hold_at_every_window_shown(main, other, holds_):
    held = _held(friction.friction_claims(_friction(main, other)))
    assert held["f1"]
    assert held["f2"] is holds_ and held["f3"] is holds_


@pytest.mark.parametrize(
    ("ramp", "holds_"),
    [
        ({"verdict": "unstable", "limit_cycle": True, "diverged": False}, True),  # bounded, not decaying
        ({"verdict": "unstable", "limit_cycle": False, "diverged": False}, False),  # grows
        ({"verdict": "unstable", "limit_cycle": True, "diverged": True}, False),  # ended early
        ({"verdict": "stable", "limit_cycle": False, "diverged": False}, True),
    ],
)
def test_a_limit_cycle_is_bounded_for_f1_and_named(ramp, holds_):
    summary = _friction(2.0, 1.0)
    summary["friction"]["cases"]["slow_ramp/hinf"] = {"finite": True, **ramp}
    f1 = {c.id: c for c in friction.friction_claims(summary)}["f1"]
    assert f1.holds is holds_
    assert ("limit cycle (slow_ramp/hinf)" in f1.quantity) is ramp["limit_cycle"]


@pytest.mark.parametrize(("dob", "holds_"), [(12.0 - 2.9, True), (12.0 - 3.1, False), (12.0 + 3.1, False)])
def test_about_as_good_as_unity_is_within_3_db_either_way(dob, holds_):
    """An observer 3.1 dB better than unity is not 'about as good as' unity either."""
    assert _held(inner_loop_claims(inner_summary(dob_5_30=dob)))["i3"] is holds_
