"""The paper's experiments (§5) in simulation: experiments registered by name, each one report section.

Each experiment registers itself at its class (``@EXPERIMENTS.add(name, paper=i)``,
jtfsim.registry); `paper()` is the reproduction, the experiments with a place in it, in that
order (jtfsim.experiments.section: each returns its cases, its part of the summary and its
claims), and `named()` what `jtfsim experiment NAME` runs. `reproduce` assembles
``summary.json`` from their sections. A new experiment is one module in this package.

Every number in the summary is computed from the simulation; the paper's claims sit beside
them for comparison only.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from jtfsim.experiments.cases import COHERENCE_MIN, FULL, QUICK, Case, Durations, check_limits, load_case
from jtfsim.experiments.ramp import CASES, true_actuator_response
from jtfsim.experiments.section import Context, Experiment, Section
from jtfsim.limits import DEFAULT, Limits
from jtfsim.registry import EXPERIMENTS

__all__ = [
    "CASES",
    "COHERENCE_MIN",
    "FULL",
    "QUICK",
    "Case",
    "Durations",
    "Reproduction",
    "load_case",
    "named",
    "paper",
    "reproduce",
    "run_experiments",
    "steps",
    "true_actuator_response",
]


def paper() -> tuple[Experiment, ...]:
    """The reproduction, in order (`paper=i`): a later experiment may read an earlier one's section."""
    placed = sorted((e for e in EXPERIMENTS.entries() if "paper" in e.info), key=lambda e: e.info["paper"])
    return tuple(e.value() for e in placed)


def steps(experiments: tuple[Experiment, ...] | None = None) -> tuple[str, ...]:
    """What a run of `experiments` (default: the reproduction) reports to its `progress` callback, in order."""
    return tuple(step for experiment in (paper() if experiments is None else experiments) for step in experiment.steps)


def named() -> dict[str, tuple[Experiment, ...]]:
    """`jtfsim experiment NAME`: "paper" the reproduction, then each experiment that runs alone
    (not ``alone=False``: one that reads an earlier one's section), the paper's in its order, the rest by name."""
    alone = [e for e in EXPERIMENTS.entries() if e.info.get("alone", True)]
    alone.sort(key=lambda e: (e.info.get("paper", float("inf")), e.name))
    return {"paper": paper(), **{e.name: (e.value(),) for e in alone}}


@dataclass
class Reproduction:
    """Every experiment's section, and the summary assembled from them."""

    sections: dict[str, Section]
    summary: dict[str, Any]
    experiments: tuple[Experiment, ...] = field(default_factory=paper)

    @property
    def ramp(self) -> dict[str, Case]:
        """The ramp cases that ran (none, unity, hinf; not one whose design was refused)."""
        cases = self.sections["ramp"].cases
        return {case: cases[case] for case in CASES if case in cases}

    @property
    def dynamic(self) -> dict[tuple[float, str], Case]:
        return self.sections["dynamic_load"].cases

    @property
    def identification(self) -> dict[float, Case]:
        return self.sections["lambda_identification"].cases

    @property
    def actuator_fit(self):
        return self.sections["ramp"].extra["actuator_fit"]

    def cases(self):
        """Every case of every experiment, in order."""
        for section in self.sections.values():
            yield from section.cases.values()


def reproduce(
    quick: bool = False,
    design_from_identified: bool = False,
    overrides: dict | None = None,
    progress: Callable[[str], None] | None = None,
    extra: tuple[Experiment, ...] = (),
    limits: Limits = DEFAULT,
) -> Reproduction:
    """Run the reproduction and assemble the summary and the claims; `progress(step)` after each of `steps()`.

    `overrides`: dotted-key values set in every scenario of the reproduction (for example
    ``{"controller.pid.setpoint_weight.d": 0.0}``), recorded in the summary. `extra`:
    experiments run after the paper's, into the same report (the robustness study). `limits`:
    every scenario is checked against them before the first run.
    """
    return run_experiments(paper() + tuple(extra), quick, design_from_identified, overrides, progress, limits)


def run_experiments(
    experiments: tuple[Experiment, ...],
    quick: bool = False,
    design_from_identified: bool = False,
    overrides: dict | None = None,
    progress: Callable[[str], None] | None = None,
    limits: Limits = DEFAULT,
) -> Reproduction:
    """Run `experiments` in order into one summary: their sections' keys, the overrides, every claim.

    Every scenario file the experiments build from is checked, with the overrides, against
    `limits` before the first run."""
    context = Context(
        QUICK if quick else FULL,
        dict(overrides or {}),
        design_from_identified,
        progress or (lambda step: None),
        limits=limits,
    )
    for experiment in experiments:  # what each needs of the overrides, before the first run
        check = getattr(experiment, "check", None)
        if check is not None:
            check(context.overrides)
    check_limits({f for e in experiments for f in e.scenario_files}, context.durations, context.overrides, limits)
    for experiment in experiments:
        context.sections[experiment.name] = experiment.run(context)
    summary: dict[str, Any] = {"quick": quick, "design_from_identified_actuator": design_from_identified}
    for section in context.sections.values():
        summary.update(section.summary)
    summary["overrides"] = dict(overrides or {})
    claims = sorted((c for s in context.sections.values() for c in s.claims), key=lambda c: c.id)
    summary["claims"] = [c.to_json() for c in claims]
    return Reproduction(context.sections, summary, tuple(experiments))
