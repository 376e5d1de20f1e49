"""The pytest plugin: scenario files with expect: as items named by file and joint, with
jtfsim check's messages, under -k, -x, --junitxml and pytest-xdist."""

import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
import yaml

import jtfsim.checks.runner  # noqa: F401 - imported here, kept by pytester across its inner runs
import jtfsim.checks.targets  # noqa: F401

pytest_plugins = ["pytester"]

SHORT = {
    "duration_s": 0.5,
    "controller": {"torque_feedback": "unity"},
    "reference": {"type": "sine", "amplitude": 0.3, "frequency_hz": 0.5, "fade_in_s": 0.2},
}


@pytest.fixture
def project(pytester):
    """mine/ with a passing and a failing check, a file without expect: and a non-YAML file."""
    folder = pytester.mkdir("mine")
    (folder / "good.yaml").write_text(yaml.safe_dump({**SHORT, "name": "good", "expect": {"verdict": "stable"}}))
    (folder / "flipped.yaml").write_text(yaml.safe_dump({**SHORT, "name": "flipped", "expect": {"verdict": "unstable"}}))
    (folder / "plain.yaml").write_text(yaml.safe_dump(SHORT))
    (folder / "notes.txt").write_text("not a scenario")
    return folder


def test_one_item_per_scenario_with_expectations_and_the_checks_message(pytester, project):
    result = pytester.runpytest_inprocess("--jtfsim-scenarios", "mine", "-q", "-p", "no:cacheprovider", "--assert=plain", "--junitxml=report.xml")
    result.assert_outcomes(passed=1, failed=1)
    result.stdout.fnmatch_lines(["FAIL mine/flipped.yaml: verdict: expected unstable, measured stable (*"])
    cases = list(ET.parse(pytester.path / "report.xml").getroot().iter("testcase"))
    failed = [c for c in cases if c.find("failure") is not None]
    assert len(cases) == 2 and len(failed) == 1
    assert "flipped" in failed[0].get("classname") and "verdict: expected unstable" in failed[0].find("failure").get("message")


@pytest.mark.slow  # two more inner runs (about 3 s of CPU); the default run has the collection and messages
def test_k_and_x_select_and_stop_as_for_any_test(pytester, project):
    result = pytester.runpytest_inprocess("--jtfsim-scenarios", "mine", "-q", "-p", "no:cacheprovider", "--assert=plain", "-k", "good")
    result.assert_outcomes(passed=1, deselected=1)
    result = pytester.runpytest_inprocess("--jtfsim-scenarios", "mine", "-q", "-p", "no:cacheprovider", "--assert=plain", "-x")
    assert result.ret == 1
    outcomes = result.parseoutcomes()
    assert outcomes.get("failed") == 1 and outcomes.get("passed", 0) + outcomes["failed"] == 1  # flipped sorts first


@pytest.mark.slow  # two inner collections (about 2.5 s of CPU)
def test_an_arm_gets_an_item_per_joint_and_a_bad_file_a_one_line_collection_error(pytester, project):
    arm = {"duration_s": 0.5, "arm": {}, "expect": {"linear": "stable", "joint_1": {"verdict": "stable"}, "joint_2": {"verdict": "stable"}}}
    (project / "arm.yaml").write_text(yaml.safe_dump(arm))
    result = pytester.runpytest_inprocess("--jtfsim-scenarios", "mine", "--collect-only", "-q", "-p", "no:cacheprovider", "--assert=plain")
    result.stdout.fnmatch_lines(["mine/arm.yaml::run", "mine/arm.yaml::joint_1", "mine/arm.yaml::joint_2"])
    (project / "bad.yaml").write_text(yaml.safe_dump({**SHORT, "expect": {"verdict": "fine"}}))
    result = pytester.runpytest_inprocess("--jtfsim-scenarios", "mine", "--collect-only", "-q", "-p", "no:cacheprovider", "--assert=plain")
    result.stdout.fnmatch_lines(["*mine/bad.yaml: expect.verdict: 'fine' is not an accepted form*"])
    assert "Traceback" not in result.stdout.str()


def test_without_the_option_nothing_is_collected_from_scenario_files(pytester, project):
    result = pytester.runpytest_inprocess("mine", "-q", "-p", "no:cacheprovider", "--assert=plain")
    assert result.ret == pytest.ExitCode.NO_TESTS_COLLECTED


@pytest.mark.slow
def test_xdist_gives_the_same_results(pytester, project):
    def run(*extra):
        proc = subprocess.run(
            [sys.executable, "-m", "pytest", "--jtfsim-scenarios", "mine", "-q", "-p", "no:cacheprovider", "--assert=plain", "-rA", *extra],
            cwd=pytester.path,
            capture_output=True,
            text=True,
        )
        return proc.returncode, sorted(line for line in proc.stdout.splitlines() if line.startswith(("PASSED", "FAILED")))

    alone, spread = run(), run("-n", "2")
    assert alone == spread and alone[0] == 1 and len(alone[1]) == 2
