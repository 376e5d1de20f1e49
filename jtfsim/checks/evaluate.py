"""Expectations against measurements: one `Check` per stated key, one `Outcome` per subject
(a scenario, or one joint of an arm), and the one line `jtfsim check` prints for it.

A value that could not be measured fails its expectation (nothing holds by default), and a
run that could not be built or simulated fails every expectation of its subjects.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from jtfsim.checks.measure import Measured
from jtfsim.scenario.expectations import Bound, JointExpect

STABILITY = ("stable", "unstable")


@dataclass(frozen=True)
class Check:
    """One stated expectation: its key, what was expected and measured, whether it holds."""

    key: str
    expected: str
    measured: str
    holds: bool

    def failure(self) -> str:
        return f"{self.key}: expected {self.expected}, measured {self.measured}"


@dataclass
class Outcome:
    """A subject's checks: a scenario file's, or one joint's of an arm (`subject` "joint_N")."""

    label: str  # the file as given (or the shipped name)
    name: str  # the scenario's name
    subject: str  # "" for the whole scenario, else "joint_1" / "joint_2"
    checks: list[Check] = field(default_factory=list)
    disagreement: str = ""  # the run's verdict and the linear loop disagree on stability
    error: str = ""  # the scenario could not be built or run
    seconds: float = 0.0

    @property
    def item(self) -> str:
        """The test item's name: the file, with `::joint_N` for a joint."""
        return f"{self.label}::{self.subject}" if self.subject else self.label

    @property
    def passed(self) -> bool:
        return not self.error and all(c.holds for c in self.checks)

    def reason(self) -> str:
        """Why it failed (the failing checks, or the error); what held when it passed."""
        if self.error:
            return self.error
        failed = [c.failure() for c in self.checks if not c.holds]
        shown = failed or [f"{c.key} {c.measured}" for c in self.checks]
        return "; ".join(shown) + (f"; {self.disagreement}" if self.disagreement else "")

    def line(self) -> str:
        return f"{'PASS' if self.passed else 'FAIL'} {self.item}: {self.reason()}"

    def to_json(self) -> dict[str, Any]:
        return {
            "item": self.item,
            "file": self.label,
            "scenario": self.name,
            "subject": self.subject or None,
            "passed": self.passed,
            "checks": [asdict(c) for c in self.checks],
            "disagreement": self.disagreement or None,
            "error": self.error or None,
            "seconds": self.seconds,
        }


def _number(value: float | None) -> str:
    return "n/a (not measurable)" if value is None else f"{value:.4g}"


def _stated(section: JointExpect, prefix: str = "") -> list[tuple[str, Any]]:
    """(dotted key, what is expected) for every key set in an expectation section."""
    out = []
    for name in section.given():
        value = getattr(section, name)
        key = f"{prefix}{name}"
        if isinstance(value, Bound | str):
            out.append((key, value))
        else:
            out.extend(_stated_bounds(value, f"{key}."))
    return out


def _stated_bounds(section, prefix: str) -> list[tuple[str, Bound]]:
    return [
        (f"{prefix}{name}", getattr(section, name))
        for name in type(section).model_fields
        if getattr(section, name) is not None
    ]


def checks(section: JointExpect, measured: Measured) -> list[Check]:
    """One Check per key the section states."""
    out = []
    for key, expected in _stated(section):
        value = measured.values.get(key)
        note = measured.notes.get(key)
        if isinstance(expected, str):
            shown = str(value) + (f" ({note})" if note and value != expected else "")
            out.append(Check(key, expected, shown, value == expected))
        else:
            holds = value is not None and expected.holds(value)
            shown = f"n/a ({note})" if value is None and note else _number(value)
            out.append(Check(key, expected.text(), shown, holds))
    return out


def disagreement(measured: Measured) -> str:
    """A sentence when the run's verdict and the linear loop's stability disagree, else ''."""
    run, linear = measured.values.get("verdict"), measured.values.get("linear")
    if run in STABILITY and linear in STABILITY and run != linear:
        return f"the simulation is {run} but the linear loop is {linear} ({measured.notes.get('linear', '')}): they disagree"
    return ""


def outcome(label: str, name: str, subject: str, section: JointExpect, measured: Measured) -> Outcome:
    return Outcome(label, name, subject, checks(section, measured), disagreement(measured))
