"""`expect:` sections, `jtfsim check` and its JUnit report: the rules, the verdict lines, the exit
status, and that adding the section leaves the physics' digest and the design cache keys alone."""

import json
import xml.etree.ElementTree as ET

import pytest
import yaml
from cli_helpers import run_cli
from conftest import ROOT, SCENARIOS

from jtfsim import scenario
from jtfsim.checks import evaluate, runner
from jtfsim.checks.measure import Measured
from jtfsim.checks.targets import Target
from jtfsim.errors import JtfsimError
from jtfsim.hinf.cache import design_key
from jtfsim.scenario.expectations import Bound

# a short stable run (0.5 s of the shipped 0.7 kg m^2 unity case): about 0.2 s to simulate
SHORT = {
    "name": "short-unity",
    "duration_s": 0.5,
    "controller": {"torque_feedback": "unity"},
    "reference": {"type": "sine", "amplitude": 0.3, "frequency_hz": 0.5, "fade_in_s": 0.2},
}


def write(path, data):
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_a_scenario_without_expectations_keeps_its_file_and_digest():
    # the digest of the defaults before `expect` existed (measured on the commit before it)
    assert scenario.from_dict({}).digest() == "d5e7528db3778454"
    assert "expect" not in scenario.from_dict({}).to_dict()


def test_expectations_are_not_physics_they_change_no_digest_and_no_design_key():
    plain = scenario.load(SCENARIOS / "dynamic_load_0.7_hinf.yaml", ["expect=null"])
    stated = scenario.load(SCENARIOS / "dynamic_load_0.7_hinf.yaml")
    assert stated.expect is not None and plain.expect is None
    assert stated.digest() == plain.digest() and design_key(stated) == design_key(plain)
    # the resolved file keeps what was given, and re-reads to the same scenario
    again = scenario.from_dict(stated.to_dict())
    assert again == stated and stated.to_dict()["expect"]["rms_error_rad"] == {"min": 3.12e-4, "max": 3.83e-4}


@pytest.mark.parametrize(
    ("expect", "message"),
    [
        ({}, "error: short.yaml: expect: states no expectation"),
        ({"verdict": "fine"}, "error: short.yaml: expect.verdict: 'fine' is not an accepted form"),
        ({"rms_error_rad": {"min": 2e-3, "max": 1e-3}}, "expect.rms_error_rad: min = 0.002 must not exceed max = 0.001"),
        ({"rms_error_rad": {}}, "expect.rms_error_rad: give min, max or both"),
        ({"rms_error": {"max": 1}}, "expect.rms_error: unknown key; did you mean rms_error_rad?"),
        ({"gain_margin_db": {"min": "six"}}, "expect.gain_margin_db.min: Input should be a valid number"),
        ({"joint_1": {"verdict": "stable"}}, "expect.joint_1: only an arm scenario has joints"),
        ({"design": {"gamma": {"max": 1}}}, "expect.design.gamma: the torque feedback is not an H-infinity design"),
    ],
)
def test_a_bad_expectation_is_one_line_exit_2_and_nothing_written(expect, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "short.yaml", {**SHORT, "expect": expect})
    code, out, err = run_cli("check", "short.yaml", "--junit", "report.xml")
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and err.startswith("error: ")
    assert message in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["short.yaml"]


def test_an_arm_takes_margins_and_designs_per_joint():
    arm = {"arm": {"plane": "horizontal"}, "controller": {"torque_feedback": {"hinf": {"w1": "load"}}}}
    with pytest.raises(JtfsimError, match=r"^expect.design: an arm has one per joint"):
        scenario.from_dict({**arm, "expect": {"design": {"gamma": {"max": 1}}}})
    with pytest.raises(JtfsimError, match=r"^expect.stability_boundary: the load-inertia boundary"):
        scenario.from_dict({**arm, "expect": {"stability_boundary": {"load_inertia": {"min": 1}}}})
    stated = scenario.from_dict({**arm, "expect": {"joint_2": {"design": {"gamma": {"max": 1}}}}})
    assert [name for name, _ in stated.expect.subjects()] == ["joint_2"]


def test_bounds_are_closed_intervals():
    b = Bound(min=1.0, max=2.0)
    assert b.holds(1.0) and b.holds(2.0) and not b.holds(0.999) and not b.holds(2.001)
    assert Bound(max=2.0).holds(-1e9) and not Bound(min=1.0).holds(0.5)


def test_a_value_that_cannot_be_measured_fails_and_a_disagreement_is_reported():
    section = scenario.from_dict({"expect": {"verdict": "stable", "growth_rate_per_s": {"max": 0.0}}}).expect
    measured = Measured({"verdict": "stable", "linear": "unstable", "growth_rate_per_s": None}, {"linear": "grows"})
    found = evaluate.outcome("f.yaml", "f", "", section, measured)
    assert not found.passed
    assert found.line() == (
        "FAIL f.yaml: growth_rate_per_s: expected <= 0, measured n/a (not measurable); "
        "the simulation is stable but the linear loop is unstable (grows): they disagree"
    )
    agreeing = Measured({"verdict": "stable", "linear": "stable", "growth_rate_per_s": -1.0})
    held = evaluate.outcome("f.yaml", "f", "", section, agreeing)
    assert held.passed and held.line() == "PASS f.yaml: verdict stable; growth_rate_per_s -1"
    # an undetermined run neither agrees nor disagrees with the linear loop
    assert evaluate.disagreement(Measured({"verdict": "undetermined", "linear": "unstable"})) == ""


def test_check_passes_fails_on_a_flipped_expectation_and_writes_junit(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ci").mkdir()
    write(tmp_path / "ci" / "short.yaml", {**SHORT, "expect": {"verdict": "stable", "linear": "stable"}})
    write(tmp_path / "ci" / "no_expectations.yaml", SHORT)  # in a directory: not a check, skipped
    code, out, _ = run_cli("check", "ci", "--junit", "report.xml")
    assert code == 0
    assert out.splitlines() == ["PASS ci/short.yaml: verdict stable; linear stable", "1 passed, 0 failed (1 scenario files) -> report.xml"]
    suite = ET.parse("report.xml").getroot()
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("1", "0", "0")

    write(tmp_path / "ci" / "short.yaml", {**SHORT, "expect": {"verdict": "unstable", "linear": "stable"}})
    code, out, err = run_cli("check", "ci", "--junit", "report.xml")
    assert code == 2 and "pass --overwrite to replace it" in err  # a report it wrote, replaced only when asked
    code, out, _ = run_cli("check", "ci", "--junit", "report.xml", "--overwrite")
    assert code == 1
    assert out.splitlines()[0].startswith("FAIL ci/short.yaml: verdict: expected unstable, measured stable")
    root = ET.parse("report.xml").getroot()
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == ("1", "1", "0")
    (case,) = root.iter("testcase")
    (failure,) = case.findall("failure")
    assert case.get("name") == "ci/short.yaml" and "verdict: expected unstable, measured stable" in failure.get("message")
    assert float(case.get("time")) > 0

    code, out, _ = run_cli("check", "ci/short.yaml", "--json")
    report = json.loads(out)
    assert code == 1 and (report["passed"], report["failed"]) == (0, 1)
    check = report["results"][0]["checks"][0]
    assert (check["key"], check["expected"], check["holds"]) == ("verdict", "unstable", False)
    # a failed expectation shows the run's own note: this 0.5 s run's verdict comes from its dominant mode
    assert check["measured"].startswith("stable (slowest mode not identified") and "dominant mode" in check["measured"]


def test_the_linear_loop_is_the_scenarios_own_not_its_runs(tmp_path, monkeypatch):
    # unity at 1.9 kg m^2 is linearly unstable (the paper's Fig. 8); a 0.3 s run cannot show it yet
    heavy = {**SHORT, "duration_s": 0.3, "plant": {"link": {"load_inertia": 1.9}}}
    write(tmp_path / "heavy.yaml", {**heavy, "expect": {"linear": "unstable"}})
    code, out, _ = run_cli("check", "heavy.yaml", cwd=tmp_path)
    assert code == 0 and out.startswith("PASS heavy.yaml: linear unstable")


def test_check_refuses_what_it_cannot_check_and_files_it_did_not_write(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "plain.yaml", SHORT)
    (tmp_path / "empty").mkdir()
    (tmp_path / "notes.xml").write_text("mine")
    write(tmp_path / "short.yaml", {**SHORT, "expect": {"verdict": "stable"}})
    for args, message in [
        (["plain.yaml"], "error: plain.yaml: no expect: section"),
        (["empty"], "error: empty: no scenario file with an expect: section"),
        (["missing.yaml"], "error: missing.yaml: no such file, directory or shipped scenario"),
        (["short.yaml", "--junit", "notes.xml", "--overwrite"], "was not written by jtfsim check; not replaced"),
        (["short.yaml", "--workers", "0"], "error: --workers 0: need at least 1"),
    ]:
        code, out, err = run_cli("check", *args)
        assert code == 2 and out == "" and message in err and len(err.splitlines()) == 1, (args, err)
    assert (tmp_path / "notes.xml").read_text() == "mine"


def test_a_scenario_that_cannot_be_built_fails_its_check_and_the_others_still_run(monkeypatch):
    good = scenario.from_dict({**SHORT, "expect": {"verdict": "stable"}})
    broken = good.with_values({"name": "broken"})
    built = runner.assembly.assemble

    def assemble_or_refuse(scen, **kwargs):  # as a design without a stable Q refuses
        if scen.name == "broken":
            raise JtfsimError("controller.torque_feedback.hinf: the designed Q is unstable; change w1/w2")
        return built(scen, **kwargs)

    monkeypatch.setattr(runner.assembly, "assemble", assemble_or_refuse)
    outcomes = runner.check_all([Target("good.yaml", good), Target("broken.yaml", broken)])
    assert [o.passed for o in outcomes] == [True, False]
    assert outcomes[1].line() == (
        "FAIL broken.yaml: cannot be built: controller.torque_feedback.hinf: the designed Q is unstable; change w1/w2"
    )


def test_a_run_mujoco_failed_on_fails_its_check(monkeypatch):
    from jtfsim.sim.result import CaseFailure

    good = scenario.from_dict({**SHORT, "expect": {"verdict": "stable"}})
    monkeypatch.setattr(runner.lockstep, "run_batch", lambda setups, **_: [CaseFailure(s.scenario, "mj_step: bad") for s in setups])
    (found,) = runner.check_all([Target("a.yaml", good)])
    assert found.line() == "FAIL a.yaml: the run failed: mj_step: bad" and found.error


def test_workers_share_out_whole_lockstep_groups():
    joint = scenario.from_dict({**SHORT, "expect": {"verdict": "stable"}})
    observer = joint.with_values({"controller.law": "pid_dob"})
    arm = scenario.from_dict({"duration_s": 0.5, "arm": {}, "expect": {"linear": "stable"}})
    targets = [Target(str(i), s) for i, s in enumerate([joint, arm, joint, observer])]
    shares = runner._shares(targets, 2)
    assert sorted(sum(shares, [])) == [0, 1, 2, 3] and len(shares) == 2
    assert any({0, 2} <= set(share) for share in shares)  # the two pid_jtf joints step together
    assert len(runner._shares(targets, 1)) == 1


def test_two_worker_processes_give_the_outcomes_of_one(tmp_path):
    joint = scenario.from_dict({**SHORT, "expect": {"verdict": "stable", "rms_error_rad": {"max": 1.0}}})
    observer = joint.with_values({"controller.law": "pid_dob", "name": "short-dob"})
    targets = [Target("a.yaml", joint), Target("b.yaml", observer)]
    here = [o.to_json() | {"seconds": 0} for o in runner.check_all(targets)]
    apart = [o.to_json() | {"seconds": 0} for o in runner.check_all(targets, workers=2)]
    assert here == apart and all(o["passed"] for o in here)


def test_the_shipped_expectations_are_the_papers():
    # what the paper shows (section 5.2, Fig. 8), stated in the shipped files
    def expect(stem):
        return scenario.load(SCENARIOS / f"{stem}.yaml").expect

    assert (expect("dynamic_load_1.9_unity").verdict, expect("dynamic_load_1.9_unity").linear) == ("unstable", "unstable")
    for stem in ("dynamic_load_0.7_hinf", "dynamic_load_1.9_hinf"):
        assert (expect(stem).verdict, expect(stem).linear) == ("stable", "stable")
    boundary = expect("dynamic_load_1.9_unity").stability_boundary.load_inertia
    assert (boundary.min, boundary.max) == (0.7, 1.9)  # stable at the paper's lighter load, not at its heavier
    assert len(sorted(ROOT.glob("scenarios/*.yaml"))) > 12


def test_the_docs_ci_jobs_parse_and_keep_the_junit_file_check_writes():
    import re

    text = (ROOT / "docs" / "checking.md").read_text(encoding="utf-8")
    github, gitlab = (yaml.safe_load(block) for block in re.findall(r"```yaml\n(name: controller checks.*?|jtfsim-check:.*?)```", text, re.S))
    steps = github["jobs"]["jtfsim-check"]["steps"]
    commands = [s.get("run", "") for s in steps]
    assert "jtfsim check scenarios/ --junit jtfsim-report.xml" in commands
    assert any(s.get("with", {}).get("path") == "jtfsim-report.xml" and s.get("if") == "always()" for s in steps)
    job = gitlab["jtfsim-check"]
    assert "jtfsim check scenarios/ --junit jtfsim-report.xml" in job["script"]
    assert job["artifacts"]["reports"]["junit"] == "jtfsim-report.xml" and job["artifacts"]["when"] == "always"
    # the exit codes the page states are the ones the command returns (tests above)
    assert "0 when every expectation holds; 1 when any does not" in text.replace("\n", " ")
