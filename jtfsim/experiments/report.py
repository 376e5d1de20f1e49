"""Write a reproduction to disk: figures, report.md, summary.json, S_t CSVs, resolved scenarios.

The report is assembled from the experiments' sections (jtfsim.experiments.section): the
claims of all of them in one table, then each experiment's own lines and figures.
"""

from __future__ import annotations

from pathlib import Path

from jtfsim import plots, results
from jtfsim.experiments.cases import yes
from jtfsim.experiments.reproduce import EXPERIMENTS, Reproduction


def write(
    rep: Reproduction, directory: Path, figures: plots.FigureOptions | None = None, video: str | None = None
) -> None:
    """All files of a reproduction inside `directory` (`video`: a video file there to link)."""
    options = figures or plots.FigureOptions()
    made = {}
    for experiment in rep.experiments:
        made.update(experiment.figures(rep.sections[experiment.name], rep.sections))
    made = dict(sorted(made.items()))  # figures in the paper's order
    plots.save_all(made, directory, options)
    for experiment in rep.experiments:
        write_files = getattr(experiment, "write_files", None)
        if write_files is not None:
            write_files(rep.sections[experiment.name], directory)
    scenarios = directory / "scenarios"
    scenarios.mkdir()
    for c in rep.cases():
        results.write_yaml(scenarios / f"{c.scenario.name}.yaml", c.scenario.to_dict())
    results.write_json(directory / "summary.json", rep.summary)
    (directory / "report.md").write_text(
        markdown(rep.summary, [f"{n}.{options.preferred}" for n in made], video, rep.experiments)
    )


def failed_claims(summary: dict) -> list[dict]:
    """The claims of a reproduction that do not hold."""
    return [c for c in summary["claims"] if not c["holds"]]


def claim_text(claim: dict) -> str:
    """A claim as the report states it: the paper's words in quotes, or the testbed's proposition labelled."""
    if claim.get("source", "paper") == "testbed":
        return f"*testbed's proposition:* {claim['paper']}"
    return f"“{claim['paper']}”"


def markdown(summary: dict, figures: list[str], video: str | None = None, experiments=EXPERIMENTS) -> str:
    """The report text: every number from `summary`, each claim of the paper checked against it,
    then each of `experiments`' own lines (the paper's reproduction by default)."""
    claims = summary["claims"]
    held = sum(c["holds"] for c in claims)
    overrides = summary.get("overrides") or {}
    paper = tuple(experiments)[: len(EXPERIMENTS)] == EXPERIMENTS
    title = (
        "jtfsim reproduction of Aghili, Buehler & Hollerbach (H∞ positive joint torque feedback)"
        if paper
        else "jtfsim experiment: " + ", ".join(e.name for e in experiments)
    )
    heading = "The paper's claims" if paper else "Claims"
    lines = [
        f"# {title}",
        "",
        f"Mode: {'quick' if summary['quick'] else 'full'}"
        + (
            "; H∞ disturbance filter designed from the "
            + ("identified" if summary["design_from_identified_actuator"] else "true")
            + " actuator"
            if paper
            else ""
        )
        + (f"; overrides in every scenario: `{overrides}`" if overrides else "")
        + ". Every number below was computed by this run; a claim holds only if its criterion,"
        " evaluated on those numbers, is met.",
        "",
        f"## {heading}: {held} of {len(claims)} hold as stated",
        "",
        "Each row quotes the paper (with its section) or states one of the testbed's own propositions "
        "(labelled so, with its basis), computes its criterion over the band shown from estimates whose "
        "coherence is at least the threshold shown, and says whether it follows from the loop's "
        "structure or holds because the assumed parameters (docs/model.md §2) were chosen for it. "
        f"{sum(c.get('basis') == 'calibrated' for c in claims)} of the {len(claims)} are calibrated: "
        "they confirm the testbed's assumed joint, not the paper's hardware.",
        "",
        "| | claim: the paper's words, or the testbed's own | where | band, coherence | this run | criterion | basis | holds |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for c in claims:
        band = c.get("band_hz")
        shown = "—" if band is None else f"{band[0]:g}–{band[1]:g} Hz"
        if c.get("coherence_min") is not None:
            shown += f", γ² ≥ {c['coherence_min']:g}"
        lines.append(
            f"| ({c['id']}) | {claim_text(c)} | {c['where']} | {shown} | {c['quantity']} | {c['criterion']} | "
            f"{c.get('basis', 'calibrated')} | {yes(c['holds'])} |"
        )
    for experiment in experiments:
        lines += ["", *experiment.report_lines(summary)]
    lines += [
        "",
        "## Figures",
        "",
    ]
    lines += [f"![{name.rsplit('.', 1)[0]}]({name})" for name in figures]
    if video:
        caption = next(
            (e.video_caption for e in experiments if getattr(e, "video_name", None) == video),
            "the 1.9 kg m² dynamic-load runs side by side (none | unity | H∞), slowed down, tracking errors "
            "drawn magnified about the reference (both factors on the overlay).",
        )
        lines += ["", f"Video: [{video}]({video}), {caption}"]
    files = [line for e in experiments for line in getattr(e, "files_note", ())]
    lines += ["", "; ".join([*files, "the resolved scenario of every run: `scenarios/`."]), ""]
    return "\n".join(lines)
