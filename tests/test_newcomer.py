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


# item 4: shipped scenario names wherever a scenario path is accepted


def test_run_takes_a_shipped_name_from_any_directory(tmp_path):
    code, stdout, stderr = run_cli(
        "run", "dynamic_load_1.9_unity", "--set", "duration_s=0.2", "--no-plots", "--out", "x", cwd=tmp_path
    )
    assert code == 0, stderr
    written = (tmp_path / "x" / "scenario.yaml").read_text()
    assert "name: dynamic-load-1.9-unity" in written and "load_inertia: 1.9" in written
    assert stderr == ""  # no file of that name competes here


@pytest.mark.parametrize("command", [["design"], ["analyze", "--grid-points", "10"]])
def test_design_and_analyze_take_a_shipped_name(command, tmp_path):
    code, stdout, stderr = run_cli(*command, "ramp_disturbance_hinf", "--json", cwd=tmp_path)
    assert code == 0, stderr
    assert json.loads(stdout)


def test_a_file_of_the_same_name_is_read_and_the_choice_is_said(tmp_path):
    (tmp_path / "dynamic_load_1.9_unity").write_text("name: mine\nduration_s: 0.2\n")
    code, stdout, stderr = run_cli("run", "dynamic_load_1.9_unity", "--no-plots", "--out", "x", cwd=tmp_path)
    assert code == 0, stderr
    assert "name: mine" in (tmp_path / "x" / "scenario.yaml").read_text()
    assert stderr.startswith("warning: dynamic_load_1.9_unity: read the file")
    (tmp_path / "dynamic_load_1.9_unity").unlink()
    (tmp_path / "dynamic_load_1.9_unity.yaml").write_text("name: mine\nduration_s: 0.2\n")
    code, stdout, stderr = run_cli(
        "run", "dynamic_load_1.9_unity", "--set", "duration_s=0.2", "--no-plots", "--out", "y", cwd=tmp_path
    )
    assert code == 0 and "read the shipped scenario dynamic_load_1.9_unity, not the file" in stderr


def test_an_unknown_name_is_refused_in_one_line(tmp_path):
    code, _, stderr = run_cli("run", "dynamic_load_9_unity", "--out", "x", cwd=tmp_path)
    assert_one_error_line(code, stderr, "dynamic_load_9_unity")
    assert list(tmp_path.iterdir()) == []


def test_a_sweep_base_may_be_a_shipped_name(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        "base: dynamic_load_0.7_unity\nset: {duration_s: 0.2}\n"
        "grid: {plant.link.load_inertia: [0.5]}\nboundaries: {enabled: false}\n"
    )
    code, stdout, stderr = run_cli("sweep", sweep, "--out", tmp_path / "out", "--json", "--no-plots")
    assert code == 0, stderr
    assert "name: dynamic-load-0.7-unity" in (tmp_path / "out" / "base_scenario.yaml").read_text()


def test_scenarios_lists_every_shipped_file_and_shows_one(tmp_path):
    code, stdout, _ = run_cli("scenarios")
    listed = [line.split()[0] for line in stdout.splitlines()]
    assert code == 0 and listed == sorted(p.stem for p in SCENARIOS.glob("*.yaml"))
    code, stdout, _ = run_cli("scenarios", "--show", "dynamic_load_1.9_unity")
    assert code == 0 and stdout == (SCENARIOS / "dynamic_load_1.9_unity.yaml").read_text()
    # what is shown is a scenario file a user can save and run
    (tmp_path / "my.yaml").write_text(stdout)
    assert scenario.load(tmp_path / "my.yaml") == jtfsim.load_scenario("dynamic_load_1.9_unity")
    code, _, stderr = run_cli("scenarios", "--show", "dynamic_load_19_unity")
    assert_one_error_line(code, stderr, "did you mean dynamic_load_1.9_unity?")


def test_bash_completion_offers_the_shipped_names(tmp_path):
    import shutil
    import subprocess

    if shutil.which("bash") is None:
        pytest.skip("no bash")
    code, script, _ = run_cli("--print-completion", "bash")
    (tmp_path / "jtfsim.bash").write_text(script)
    (tmp_path / "dynamic_notes.txt").write_text("")
    shell = (
        f"source {tmp_path / 'jtfsim.bash'}; COMP_WORDS=(jtfsim run dynamic_load_1.9_u); COMP_CWORD=2; "
        "COMP_LINE='jtfsim run dynamic_load_1.9_u'; COMP_POINT=${#COMP_LINE}; _shtab_jtfsim; "
        "printf '%s\\n' \"${COMPREPLY[@]}\"; COMP_WORDS=(jtfsim run dyn); COMP_LINE='jtfsim run dyn'; "
        "COMP_POINT=${#COMP_LINE}; COMPREPLY=(); _shtab_jtfsim; printf '%s\\n' \"${COMPREPLY[@]}\""
    )
    proc = subprocess.run(["bash", "-c", shell], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    offered = proc.stdout.split()
    assert "dynamic_load_1.9_unity" in offered, proc
    assert "dynamic_notes.txt" in offered  # files are still completed
    assert "sweep_hinf_w2" not in offered


# item 5: each --set variant gets a default directory of its own


def test_set_variants_get_distinct_default_directories(tmp_path):
    runs = []
    for value in ("0.2", "0.3"):
        code, stdout, stderr = run_cli(
            "run", UNITY, "--set", f"duration_s={value}", "--no-plots", cwd=tmp_path
        )
        assert code == 0, stderr
        runs.append(stdout.strip().rsplit(" -> ", 1)[1])
    assert runs[0] != runs[1]
    for out, value in zip(runs, ("0.2", "0.3"), strict=True):
        assert out.startswith("runs/dynamic-load-0.7-unity-set-")
        assert f"duration_s: {value}" in (tmp_path / out / "scenario.yaml").read_text()
    code, stdout, _ = run_cli("run", UNITY, "--set", "duration_s=0.2", "--no-plots", "--json", cwd=tmp_path)
    assert code == 2  # the same variant again: its own directory, which jtfsim wrote
    code, stdout, _ = run_cli(
        "run", UNITY, "--no-plots", "--set", "duration_s=0.2", "--overwrite", cwd=tmp_path
    )
    assert code == 0 and stdout.strip().endswith(runs[0])
