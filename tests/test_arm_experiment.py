"""`jtfsim experiment arm2 --quick`: its acceptance numbers, computed against independent estimates."""

import pytest
from test_claim_texts import assert_honest

from jtfsim.experiments import reproduce


@pytest.fixture(scope="module")
def arm():
    rep = reproduce.run_experiments(reproduce.named()["arm2"], quick=True)
    return rep.summary["arm2"], {c["id"]: c for c in rep.summary["claims"]}


def test_unity_boundaries_linear_against_bisection_in_simulation(arm):
    summary, _ = arm
    for key in ("elbow", "payload"):
        b = summary["boundaries"][key]
        # measured 0.02 % (elbow) and 0.04 % (payload); the bound 3 %
        assert b["linear"] is not None and b["simulated"] is not None
        assert abs(b["simulated"] - b["linear"]) <= 0.03 * abs(b["linear"])
    # unity loses stability as the elbow extends (stable folded, unstable stretched out)
    assert summary["boundaries"]["elbow"]["becomes"] == "stable"


def test_coupling_reduction_agrees_with_the_linear_prediction(arm):
    summary, claims = arm
    hinf = summary["coupling"]["cases"]["hinf"]
    # measured 6.28 simulated against 6.12 linear (2.6 %); the bound 20 %
    assert hinf["reduction"] > 1
    assert hinf["reduction"] == pytest.approx(hinf["predicted_reduction"], rel=0.2)
    assert claims["arm1"]["holds"]


def test_claims_quote_only_the_paper_and_label_the_self_consistency_checks(arm):
    _, claims = arm
    for c in claims.values():
        assert_honest(c)
    # the simulation against its own linearisation: a self-consistency check, not the paper's claim
    for key in ("arm1", "arm3"):
        assert claims[key]["source"] == "testbed" and "self-consistency check" in claims[key]["where"]


def test_claims_follow_their_numbers(arm):
    summary, claims = arm
    inv = summary["invariance"]["laws"]
    assert claims["arm2b"]["holds"] == (inv["hinf"]["peak_sensitivity_spread_db"] < inv["none"]["peak_sensitivity_spread_db"])
    for suffix, key in (("a", "hinf_map"), ("b", "hinf_disturbance_map")):
        assert claims[f"arm6{suffix}"]["holds"] == (summary["boundaries"][key]["stable_fraction"] == 1.0)
    # the coupling claim needs both compared loops linearly stable over the swing
    coupled = summary["coupling"]["cases"]
    if not (coupled["none"]["linear_stable"] and coupled["hinf"]["linear_stable"]):
        assert not claims["arm1"]["holds"]
    grav = summary["gravity"]["cases"]
    assert claims["arm5"]["holds"] == (grav["hinf"]["peak_sag_1_rad"] <= 0.5 * grav["none"]["peak_sag_1_rad"])


@pytest.mark.slow
def test_experiment_video_shows_none_and_hinf_side_by_side(tmp_path):
    import imageio_ffmpeg
    from cli_helpers import run_cli

    out = tmp_path / "arm2"
    code, _, err = run_cli("experiment", "arm2", "--quick", "--video", "--out", out)
    assert code == 0, err
    video = out / "arm2_coupling.mp4"
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(video))
    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    width, height = meta["size"]
    # two panels (none | H-inf) of 640 px: 2 s at half speed and 30 frames/s of video
    assert (width, frames) == (1280, 120)
    assert "arm2_coupling.mp4" in (out / "report.md").read_text()


def test_the_boundary_maps_one_arm_per_payload_gives_each_elbows_own_linear_loop_bit_for_bit():
    # the boundaries reuse one assembled arm per payload for every elbow angle: each growth must
    # be the one of the arm assembled at that elbow, linearised there, and a repeat is not stale
    from jtfsim import assembly
    from jtfsim.experiments import arm2_boundaries as boundaries
    from jtfsim.linear import mechanism

    for law, payload, elbows in (("unity", 2.0, (0.3, 2.1)), ("unity", 1.0, (0.3,)), ("hinf", 1.0, (1.2,))):
        for elbow in elbows:
            fresh = assembly.assemble(boundaries._scenario({}, payload, elbow, 0.1, law))
            expected = mechanism.closed_loop(fresh, (0.0, elbow)).growth_rate_per_s
            assert boundaries.linear_growth({}, payload, elbow, law) == expected, (law, elbow)
    assert boundaries.linear_growth({}, 2.0, 0.3) != boundaries.linear_growth({}, 2.0, 2.1)
    boundaries._ARMS.clear()
    boundaries._GROWTH.clear()
