"""`jtfsim experiment`: named experiments through the same section machinery as `reproduce`."""

import json

from cli_helpers import run_cli


def test_list_names_every_experiment_and_its_sections():
    code, out, err = run_cli("experiment", "--list")
    assert code == 0, err
    assert out.splitlines() == [
        "paper: ramp, dynamic_load, lambda_identification",
        "ramp: ramp",
        "dynamic-load: dynamic_load",
        "inner-loops: inner_loops",
        "ripple: ripple",
        "friction: friction",
        "arm2: arm2",
    ]


def test_unknown_or_missing_name_is_one_line_exit_2(tmp_path):
    for argv in (("experiment", "nope", "--out", tmp_path / "x"), ("experiment",)):
        code, out, err = run_cli(*argv, cwd=tmp_path)
        assert code == 2
        assert err.count("\n") == 1 and "choose one of paper, ramp, dynamic-load" in err
    assert list(tmp_path.iterdir()) == []


def test_an_experiment_writes_its_section_and_only_its_claims(tmp_path):
    out = tmp_path / "dyn"
    code, printed, err = run_cli("experiment", "dynamic-load", "--quick", "--out", out, "--json")
    assert code == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert json.loads(printed)["summary"] == summary
    # the dynamic-load section's keys and claims, none of the ramp's or Lambda's
    assert set(summary) == {"quick", "design_from_identified_actuator", "dynamic_load", "overrides", "claims"}
    assert [c["id"] for c in summary["claims"]] == ["d", "e", "f", "h"]
    text = (out / "report.md").read_text()
    assert text.startswith("# jtfsim experiment: dynamic_load") and "## Dynamic load (Fig. 8)" in text
    from test_report_html import check_page

    page = check_page(out, summary)  # report.html beside it, the same section
    assert ["load / Q", "verdict", "RMS error", "growth rate", "dominant mode", "ran for"] in [r[1] for r in page.rows]
    assert sorted(p.name for p in (out / "scenarios").iterdir()) == [
        f"dynamic-load-{load}-{q}.yaml" for load in ("0.7", "1.9") for q in ("hinf", "none", "unity")
    ]
