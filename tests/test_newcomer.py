"""What a newcomer trips over (issue 22): typos, alternatives, wording and scales of what is printed."""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import assert_one_error_line, run_cli
from conftest import SCENARIOS

import jtfsim
from jtfsim import scenario
from jtfsim.errors import JtfsimError
from jtfsim.viz.replay import Replay

UNITY = SCENARIOS / "dynamic_load_0.7_unity.yaml"


# item 8: a typo gets the nearest key or name, and the accepted forms


@pytest.mark.parametrize(
    "data, expected",
    [
        (
            {"plant": {"link": {"load_inertai": 1.0}}},
            "plant.link.load_inertai: unknown key; did you mean load_inertia?",
        ),
        ({"durations": 1.0}, "durations: unknown key; did you mean duration_s?"),
        (
            {"controller": {"torque_feedback": {"hinf": {"orde": 4}}}},
            "controller.torque_feedback.hinf.orde: unknown key; did you mean order?",
        ),
        (
            {"reference": {"type": "sum", "terms": [{"type": "sine", "ampltude": 1}]}},
            "reference.terms.0.ampltude: unknown key; did you mean amplitude?",
        ),
        ({"reference": {"type": "sien"}}, "did you mean 'sine'?"),
    ],
)
def test_a_mistyped_key_gets_the_nearest_accepted_one(data, expected):
    with pytest.raises(JtfsimError) as err:
        scenario.from_dict(data)
    message = str(err.value)
    assert expected in message and "\n" not in message


def test_an_unknown_key_lists_the_keys_accepted_there():
    with pytest.raises(JtfsimError) as err:
        scenario.from_dict({"plant": {"link": {"load_inertai": 1.0}}})
    # the keys of plant.link, docs/model.md §7
    for key in ("mass", "payload_inertia", "load_inertia", "payload_radius"):
        assert key in str(err.value)


def test_a_mistyped_name_gets_the_nearest_name_and_every_form():
    with pytest.raises(JtfsimError) as err:
        scenario.from_dict({"controller": {"torque_feedback": "unty"}})
    message = str(err.value)
    assert message.startswith("controller.torque_feedback: 'unty'")
    assert "did you mean 'unity'?" in message
    for form in ("none", "unity", "{gain: g}", "{num: [...], den: [...]}", "{hinf: {...}}"):
        assert form in message, form


def test_a_mistyped_sweep_key_gets_the_nearest_one(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"base: {UNITY}\ngird: {{plant.link.load_inertia: [1.0]}}\n")
    code, _, stderr = run_cli("sweep", sweep, "--out", tmp_path / "out")
    assert_one_error_line(code, stderr, "gird: unknown key; did you mean grid?")
    assert not (tmp_path / "out").exists()


def test_a_mistyped_set_key_on_the_command_line_gets_the_nearest_one(tmp_path):
    code, _, stderr = run_cli("run", UNITY, "--set", "plant.link.load_inertai=1", "--out", tmp_path / "o")
    assert_one_error_line(code, stderr, "did you mean load_inertia?")


# item 13: one of two alternatives replaces the other


def test_payload_radius_replaces_a_given_load_inertia():
    s = jtfsim.load_scenario("dynamic_load_1.9_unity")
    assert s.plant.link.load_inertia == 1.9
    moved = s.with_values({"plant.link.payload_radius": 0.3})
    link = moved.plant.link
    assert link.load_inertia is None and link.payload_radius == 0.3
    # a point mass m at radius r adds m r^2 to the payload's own inertia (docs/model.md §2)
    assert link.inertia == pytest.approx(link.payload_inertia + link.mass * 0.3**2)
    back = moved.with_values({"plant.link.load_inertia": 1.2})
    assert back.plant.link.payload_radius is None and back.plant.link.inertia == 1.2


def test_set_payload_radius_on_the_command_line_replaces_the_files_load_inertia(tmp_path):
    code, stdout, stderr = run_cli(
        "run",
        SCENARIOS / "dynamic_load_1.9_unity.yaml",
        "--set",
        "plant.link.payload_radius=0.3",
        "--set",
        "duration_s=0.2",
        "--no-plots",
        "--out",
        tmp_path / "o",
        "--json",
    )
    assert code == 0, stderr
    written = (tmp_path / "o" / "scenario.yaml").read_text()
    assert "payload_radius: 0.3" in written and "load_inertia: null" in written


def test_both_alternatives_given_in_one_mapping_are_still_refused():
    with pytest.raises(JtfsimError, match="give load_inertia or payload_radius, not both"):
        scenario.from_dict({"plant": {"link": {"load_inertia": 1.0, "payload_radius": 0.3}}})


# item 9: words and scales as a reader expects


def test_analyze_says_decaying_for_a_negative_growth_rate():
    code, stdout, _ = run_cli("analyze", UNITY, "--grid-points", "10", "--json")
    rate = json.loads(stdout)["growth_rate_per_s"]
    assert code == 0 and rate < 0  # 0.7 kg m^2 with unity gain is stable (docs/model.md §3)
    code, stdout, _ = run_cli("analyze", UNITY, "--grid-points", "10")
    first = stdout.splitlines()[0]
    assert f"decaying at {abs(rate):.3g} /s" in first and "growing -" not in first


def test_the_sweep_summary_counts_probe_runs_apart_from_cases(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        f"base: {UNITY}\nset: {{duration_s: 1.0}}\n"
        "grid: {plant.link.load_inertia: [0.7, 1.5], controller.torque_feedback: [unity]}\n"
        "boundaries: {tolerance: 0.1, set: {duration_s: 2.0}}\n"
    )
    code, stdout, stderr = run_cli("sweep", sweep, "--out", tmp_path / "out", "--json", "--no-plots")
    assert code == 0, stderr
    result = json.loads(stdout)
    assert result["computed"] == 2  # the two cases of the grid
    assert result["probe_runs"] > 0  # the unity boundary near 1.04 kg m^2 lies in [0.7, 1.5]
    code, stdout, _ = run_cli("sweep", sweep, "--out", tmp_path / "again", "--no-plots")
    assert stdout.startswith(
        f"2 cases (2 run, 0 reused, 0 failed; {result['probe_runs']} probe and bisection runs)"
    )


def _replay(t: np.ndarray, error: np.ndarray) -> Replay:
    scen = scenario.from_dict({"duration_s": float(t[-1]) + 0.001})
    zero = np.zeros_like(t)
    return Replay("r", scen, t, error, zero, zero, zero, "stable", "")


def test_the_error_strip_is_scaled_on_the_span_shown():
    from jtfsim.viz import frames

    t = np.arange(0, 6, 0.001)
    error = np.where(t <= 1.0, 0.002 * np.sin(20 * t), 0.05)  # small in the first second, large after
    replays = [_replay(t, error)]
    shown = frames.error_scale(replays, 1.0)
    assert shown == pytest.approx(np.max(np.abs(0.002 * np.sin(20 * t[t <= 1.0]))))
    assert frames.error_scale(replays, 6.0) == pytest.approx(0.05)
