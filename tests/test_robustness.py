"""Hostile and careless input: refused at load with the field named, on one line, never a traceback."""

import math
import re
import subprocess
import sys

import pytest
import yaml
from cli_helpers import assert_one_error_line, run_cli
from conftest import ROOT, SCENARIOS
from strategies import NOT_NUMBERS, NUMERIC, scenario_with

from jtfsim import scenario
from jtfsim.errors import JtfsimError, one_line
from jtfsim.scenario import loading

BASE = SCENARIOS / "dynamic_load_0.7_unity.yaml"
HINF = SCENARIOS / "ramp_disturbance_hinf.yaml"


def test_every_numeric_field_refuses_non_numbers_and_names_itself():
    # no numeric field may coerce "0.5" or true into a number, or take NaN or Inf
    refused = 0
    for leaf in NUMERIC:
        for bad in NOT_NUMBERS:
            if bad is None and "null" in str(leaf.rule):
                continue  # an optional field: null is its "not given"
            with pytest.raises(JtfsimError) as info:
                scenario.from_dict(scenario_with(leaf, bad))
            message = str(info.value)
            assert re.match(rf"{re.escape(leaf.path)}\b", message), (leaf.path, bad, message)  # the field itself
            assert "\n" not in message and len(message) <= 300
            refused += 1
    assert refused >= len(NUMERIC) * (len(NOT_NUMBERS) - 1)


def test_ints_still_count_as_floats():
    s = scenario.from_dict({"plant": {"rotor": {"inertia": 1}}, "duration_s": 2})
    assert s.plant.rotor.inertia == 1.0 and isinstance(s.plant.rotor.inertia, float)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a: 2.0e5", {"a": 2.0e5}),  # YAML 1.2 floats that YAML 1.1 reads as strings
        ("a: 1e-3", {"a": 1e-3}),
        ("a: 2024-01-01", {"a": "2024-01-01"}),  # a date stays text: no datetime in scenario data
        ("base: &b {x: 1}\nuse: *b", {"base": {"x": 1}, "use": {"x": 1}}),  # modest aliases are fine
    ],
)
def test_yaml_is_read_as_json_like_data(text, expected):
    assert loading.parse_yaml(text, "t") == expected


def _alias_bomb(levels: int = 9, width: int = 9) -> str:
    lines = ["a0: &a0 [" + ", ".join(["x"] * width) + "]"]
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (_alias_bomb(), "once aliases are expanded"),  # 9 levels x 9 aliases: 9^9 nodes
        # a flat list within the size limit: counted as it is read, refused at node 20,001
        ("a: [" + ",".join(["1"] * (1024 * 1024 - 8)) + "]", "more than 20000 nodes"),
        ("a: " + "[" * 500 + "]" * 500, "nested deeper than"),  # not a RecursionError
        ("a: &x [*x]", "recursive"),  # an alias inside itself
        ("a: 1\na: 2", "duplicate key 'a'"),
        ("a: !!binary aGVsbG8=", "unsupported YAML type"),
    ],
)
def test_yaml_budget_refuses_bombs_and_ambiguity(text, fragment):
    with pytest.raises(JtfsimError, match=fragment) as info:
        loading.parse_yaml(text, "f.yaml")
    assert "\n" not in str(info.value) and len(str(info.value)) <= 300


def test_one_line_bounds_any_message():
    text = one_line("x" * 10**7 + "\n\x00\ud800")
    assert len(text) <= 300 and "\n" not in text and text.endswith("...")
    assert one_line("a\nb\x00c\ud800") == "a b\\x00c\\ud800"


def _write(tmp_path, name, data):
    path = tmp_path / name
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--set", "duration_s=[1"], ["--set duration_s", "not valid YAML"]),
        (["--set", "duration_s=.inf"], ["duration_s", "finite"]),
        (["--set", "duration_s=1e9"], ["duration_s", "--allow-large"]),
        (["--set", "duration_s=1e-5"], ["duration_s", "shorter than one control period"]),
        (["--set", "controller.rate_hz=.inf"], ["controller.rate_hz", "finite"]),
        (["--set", "reference.type=[1]"], ["reference", "type must be one of"]),
        (["--set", 'name="a\\0b"'], ["name", "control characters"]),
        (["--set", 'name="\\ud800"'], ["name", "lone surrogates"]),
        (["--set", "name=" + "x" * 300], ["name", "1 to 200 characters"]),
        (["--set", "actuator={Delay_s: 1}"], ["actuator.Delay_s: unknown key"]),
        (["--set", 'plant.gravity="off"'], ["plant.gravity", "valid boolean"]),
        (["--set", 'plant.rotor.inertia="0.5"'], ["plant.rotor.inertia", "valid number"]),
        (["--set", "seed=3.0"], ["seed", "valid integer"]),
        (["--set", "controller.torque_feedback={gain: .nan}"], ["controller.torque_feedback.gain", "finite"]),
        (["--set", "controller.pid.kp=.inf"], ["controller.pid.kp", "finite"]),
        (["--set", "controller.sensor_noise_rms=.inf"], ["controller.sensor_noise_rms", "finite"]),
        (["--set", "plant.link"], ["--set plant.link", "key.path=value"]),
        (["--set", "plant..x=1"], ["key.path=value"]),
        (["--bogus"], ["unrecognized arguments"]),
    ],
)
def test_run_refuses_bad_input_in_one_line(args, fragments, tmp_path):
    code, _, err = run_cli("run", BASE, "--out", tmp_path / "never", *args, cwd=tmp_path)
    assert_one_error_line(code, err, *fragments)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("content", "fragments"),
    [
        ("[1, 2]", ["expected a mapping at the top level, found list"]),
        (b"name: \xff\xfe\n", ["not UTF-8"]),
        ("a: " + "[" * 500 + "]" * 500, ["nested deeper"]),
        (_alias_bomb() + "name: *a9\n", ["once aliases are expanded"]),
        ("duration_s: 1\nduration_s: 2\n", ["duplicate key"]),
    ],
)
def test_hostile_scenario_files_are_refused(content, fragments, tmp_path):
    path = _write(tmp_path, "s.yaml", content)
    code, _, err = run_cli("run", path, "--out", tmp_path / "never", cwd=tmp_path)
    assert_one_error_line(code, err, *fragments)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        (["--inertia-range", "0.1", "inf"], ["--inertia-range", "finite"]),
        (["--inertia-range", "2", "1"], ["--inertia-range", "LO < HI"]),
        (["--grid-points", "0"], ["--grid-points 0", "at least 2"]),
        (["--grid-points", "1e8"], ["--grid-points 100000000", "--allow-large"]),
        (["--grid-points", "2.5"], ["--grid-points", "whole number"]),
    ],
)
def test_analyze_options_are_checked(args, fragments):
    code, _, err = run_cli("analyze", BASE, *args)
    assert_one_error_line(code, err, *fragments)


@pytest.mark.parametrize(
    ("args", "fragments"),
    [
        # an empty --out would be the working directory: refused, not taken for the default
        (["run", BASE, "--out", ""], ["--out", "an empty path"]),
        (["analyze", BASE, "--out", ""], ["--out", "an empty path"]),
        (["design", HINF, "--out", ""], ["--out", "an empty path"]),
        (["sweep", SCENARIOS / "sweep_unity_inertia.yaml", "--out", ""], ["--out", "an empty path"]),
        # figure options are checked even when no figure is written
        (["run", BASE, "--no-plots", "--dpi", "-5"], ["--dpi -5", "20 to 2400"]),
        (["sweep", SCENARIOS / "sweep_unity_inertia.yaml", "--no-plots", "--figure-format", "gif"], ["gif"]),
    ],
)
def test_output_and_figure_options_are_checked_before_any_work(args, fragments, tmp_path):
    code, _, err = run_cli(*args, cwd=tmp_path)
    assert_one_error_line(code, err, *fragments)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("override", "fragments"),
    [
        # the message names the rule of the form given, not the other union members
        ("controller.torque_feedback.hinf.w1={num: [1, 0, 0], den: [1, 1]}", ["hinf.w1", "not proper"]),
        ("controller.torque_feedback.hinf.w1={num: [.nan], den: [1, 1]}", ["hinf.w1.num.0", "finite"]),
        (
            "controller.torque_feedback.hinf.load_inertias=[1e-300]",
            ["load_inertias", "greater than or equal"],
        ),
        ("controller.torque_feedback.hinf.order=100", ["hinf.order", "--allow-large"]),
        ("controller.torque_feedback.hinf.order=1000000", ["hinf.order", "less than or equal to 1000"]),
    ],
)
def test_design_refuses_bad_specs_before_slicot(override, fragments, tmp_path):
    code, _, err = run_cli("design", HINF, "--set", override, "--out", tmp_path / "never")
    assert_one_error_line(code, err, *fragments)
    assert list(tmp_path.iterdir()) == []


def test_a_design_longer_than_its_timeout_is_ended():
    # load inertias of 1e300 once made SLICOT work without end (now beyond the documented bound
    # of 1e4 kg m^2, refused at load); a design that takes ~0.5 s under a 0.01 s bound is ended
    s = scenario.load(
        HINF,
        [
            "controller.torque_feedback.hinf={w1: load, load_inertias: [1.0e4], timeout_s: 0.01}",
            "plant.link={mass: 1.0, payload_inertia: 0.01, load_inertia: 0.05}",
        ],
    )
    from jtfsim.hinf import design

    with pytest.raises(JtfsimError, match="timeout_s"):
        design.synthesise(s)


def test_the_whole_design_runs_under_the_bound(monkeypatch):
    # weights are built in the bounded child: even if a non-finite weight reached SLICOT's
    # tf-to-ss conversion (which never returns on NaN), timeout_s would stop it
    import control
    import numpy as np

    from jtfsim.hinf import design, weights

    monkeypatch.setattr(
        weights,
        "tf_weight",
        lambda num, den: control.ss(control.tf(np.asarray(num, float), np.asarray(den, float))),
    )
    s = scenario.from_dict(
        {"controller": {"torque_feedback": {"hinf": {"w1": {"num": [1.0], "den": [1, 1]}, "timeout_s": 1}}}}
    )
    spec = s.controller.torque_feedback.hinf
    nan_spec = spec.model_copy(update={"w1": spec.w1.model_copy(update={"num": [math.nan]})})
    feedback = s.controller.torque_feedback.model_copy(update={"hinf": nan_spec})
    hostile = s.model_copy(
        update={"controller": s.controller.model_copy(update={"torque_feedback": feedback})}
    )
    with pytest.raises(JtfsimError, match="timeout_s"):
        design.synthesise(hostile)


def test_replacing_a_whole_section_is_said(tmp_path):
    code, _, err = run_cli(
        "run",
        BASE,
        "--out",
        tmp_path / "run",
        "--set",
        "duration_s=0.05",
        "--set",
        "plant={rotor: {inertia: 0.3}}",
        "--no-plots",  # the warning is the subject (figures: the mathtext test below)
    )
    assert code == 0, err
    assert "warning: --set plant: replaces the whole mapping" in err and "link" in err


def test_a_name_that_reads_as_mathtext_still_plots(tmp_path):
    # matplotlib reads $...$ in a figure title as a formula: a bad one must not fail the save
    code, _, err = run_cli(
        "run", BASE, "--out", tmp_path / "run", "--set", "duration_s=0.05", "--set", "name='$\\bad{$'"
    )
    assert code == 0, err
    assert (tmp_path / "run" / "tracking_error.png").is_file()


def test_an_internal_error_exits_1_with_a_debug_hint(monkeypatch, tmp_path):
    from jtfsim.sim import single

    def broken(setup):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(single, "run", broken)
    code, _, err = run_cli("run", BASE, "--out", tmp_path / "run", "--set", "duration_s=0.05")
    assert code == 1
    (line,) = err.splitlines()
    assert line.startswith("error: internal error (ZeroDivisionError: a bug)") and "--debug" in line
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(ZeroDivisionError):
        run_cli("--debug", "run", BASE, "--out", tmp_path / "run", "--set", "duration_s=0.05")


def test_a_full_stdout_is_one_error_line():
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "jtfsim", "schema"],
            cwd=ROOT,
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
        )
    assert_one_error_line(proc.returncode, proc.stderr, "No space left on device")
