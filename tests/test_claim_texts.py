"""What the effect, inner-loop and arm reports say the paper says: only the paper's own sentences,
quoted at their section; every other row labelled as the testbed's proposition with its basis; and
no tracker words anywhere a user reads."""

import re
from pathlib import Path

from test_inner_loops import _summary as inner_loop_summary

from jtfsim.experiments import report, report_front
from jtfsim.experiments.friction import friction_claims
from jtfsim.experiments.inner_loop_claims import inner_loop_claims
from jtfsim.experiments.ripple import ripple_claims

ROOT = Path(__file__).resolve().parents[1]

# The paper's sentences these reports may quote, copied verbatim from it, under their section
PAPER = {
    "abstract": (
        "Positive joint torque feedback can compensate the detrimental effects of load torques on position "
        "tracking performance.",
        "However, with (real world) non-ideal torque sources, simple unity gain positive torque feedback can "
        "actually deteriorate the performance, or even result in instability.",
    ),
    "§3": ("Our strategy then is to minimize the reflection of load dynamics on the nominal rotor dynamics.",),
}
TRACKER = re.compile(r"\bissues?\b|\bacceptance\b|(?<!: )(?<!\w)#\d{1,3}\b|\btracker\b|not in this package yet", re.IGNORECASE)


def ripple_summary():
    def row(effect, f):
        db = {"unity": -3.0, "hinf": -4.0}
        return {"effect": effect, "frequency_hz": f, "attenuation_db": db, "predicted_attenuation_db": db,
                "paper_ratio_db": {"unity": 10.0, "hinf": 20.0}}
    return {"ripple": {"harmonics": [row("cogging", 5.0), row("ripple", 12.0)]}}


def friction_summary():
    case = {"finite": True, "verdict": "undetermined", "peak_growth_ratio": 1.0}
    return {"friction": {"cases": {"sine/none": case, "sine/unity": case, "sine/hinf": case},
                         "window_s": [0.05, 0.3],
                         "reversal_error_reduction_db": {"unity": 2.0, "hinf": 3.0},
                         "reversal_error_reduction_db_by_window_end": {"0.2": {"unity": 1.5, "hinf": 2.5},
                                                                       "0.4": {"unity": -0.4, "hinf": 2.2}}}}


def assert_honest(claim: dict):
    """A paper row quotes a sentence of the paper at the section its `where` names; any other row is
    the testbed's proposition, says so in the report and names its basis; none uses tracker words."""
    assert not TRACKER.search(claim["where"] + claim["paper"]), claim
    if claim["source"] == "paper":
        section = next((s for s in PAPER if claim["where"].startswith(s)), None)
        assert section is not None, claim
        assert any(claim["paper"] in sentence for sentence in PAPER[section]), claim
        assert report_front.claim_text(claim) == f"“{claim['paper']}”"
    else:
        assert claim["source"] == "testbed", claim
        assert "basis" in claim["where"] or "self-consistency check" in claim["where"], claim
        assert report_front.claim_text(claim).startswith("testbed's proposition: ")


def test_effect_and_inner_loop_claims_quote_only_the_paper_or_say_they_are_the_testbeds():
    claims = [*ripple_claims(ripple_summary()), *friction_claims(friction_summary()),
              *inner_loop_claims(inner_loop_summary())]
    assert {c.id for c in claims} == {"r1", "r2", "r3", "r4", "f1", "f2", "f3", "i1", "i2", "i3", "i4", "i5"}
    for c in claims:
        assert_honest(c.to_json())
    # none of these is in the paper (its joint had a ripple-free commutation law and no observer law)
    assert {c.source for c in claims} == {"testbed"}


def test_the_report_table_labels_the_testbeds_propositions():
    claims = [c.to_json() for c in ripple_claims(ripple_summary())]
    text = report.markdown({"claims": claims, "quick": True}, [], experiments=())
    assert "the paper says" not in text
    assert text.count("testbed's proposition: ") == len(claims)


def test_no_tracker_words_where_a_user_reads():
    found = []
    for base in ("jtfsim", "docs", "scenarios", "examples", "README.md"):
        path = ROOT / base
        for p in [path] if path.is_file() else sorted(path.rglob("*")):
            if p.is_file() and p.suffix in (".py", ".md", ".yaml", ".yml", ".txt", ".toml"):
                for n, line in enumerate(p.read_text(errors="ignore").splitlines(), 1):
                    if TRACKER.search(line):
                        found.append(f"{p.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not found, "\n".join(found)


def test_friction_states_its_window_and_holds_only_if_the_window_moved_by_a_tenth_of_a_second_agrees():
    held = {c.id: c for c in friction_claims(friction_summary())}
    # unity's reduction turns negative with the window ending 0.4 s after each reversal
    assert not held["f2"].holds and held["f3"].holds
    text = held["f2"].quantity
    assert "window 0.05 s before to 0.3 s after" in text
    assert "ending 0.2 s after: +1.5 dB" in text and "ending 0.4 s after: -0.4 dB" in text
    # a summary without the moved windows cannot show the claim is not the window's
    bare = friction_summary()
    del bare["friction"]["reversal_error_reduction_db_by_window_end"]
    assert not any(c.holds for c in friction_claims(bare) if c.id in ("f2", "f3"))
