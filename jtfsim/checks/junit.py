"""The JUnit XML report of `jtfsim check --junit FILE`, as GitLab, Jenkins and GitHub Actions'
reporters read it: one testsuite, one testcase per scenario (and per joint of an arm), a
<failure> with the one-line reason for an expectation that does not hold, an <error> for a
scenario that could not be built or run, and each testcase's time in seconds."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

from jtfsim.checks.evaluate import Outcome

SUITE = "jtfsim check"  # the root's name: how a file this command wrote is recognised


def report(outcomes: Sequence[Outcome]) -> bytes:
    """The report as UTF-8 XML."""
    failures = sum(1 for o in outcomes if not o.passed and not o.error)
    errors = sum(1 for o in outcomes if o.error)
    total = f"{sum(o.seconds for o in outcomes):.3f}"
    counts = {"tests": str(len(outcomes)), "failures": str(failures), "errors": str(errors), "time": total}
    root = ET.Element("testsuites", {"name": SUITE, **counts})
    suite = ET.SubElement(root, "testsuite", {"name": SUITE, **counts, "skipped": "0"})
    for o in outcomes:
        case = ET.SubElement(
            suite, "testcase", {"classname": f"jtfsim.check.{o.label}", "name": o.item, "time": f"{o.seconds:.3f}"}
        )
        if o.error:
            ET.SubElement(case, "error", {"message": o.error, "type": "run"}).text = o.line()
        elif not o.passed:
            detail = "\n".join(c.failure() for c in o.checks if not c.holds)
            ET.SubElement(case, "failure", {"message": o.reason(), "type": "expectation"}).text = detail
        else:
            ET.SubElement(case, "system-out").text = o.line()
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"


def written_by_check(head: bytes) -> bool:
    """Whether a file's first bytes are those of a report this command wrote."""
    return f'<testsuites name="{SUITE}"'.encode() in head
