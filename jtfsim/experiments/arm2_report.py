"""The arm2 experiment's part of report.md, rendered from its summary alone."""

from __future__ import annotations

from typing import Any

LABEL = {"none": "no JTF", "unity": "unity", "hinf": "H∞"}


def _mrad(x: float | None) -> str:
    return "–" if x is None else f"{1e3 * x:.3g} mrad"


def report_lines(summary: dict[str, Any]) -> list[str]:
    arm = summary["arm2"]
    co = arm["coupling"]
    swing = co["cases"]["none"]["swing"]
    lines = [
        "## The two-link arm",
        "",
        f"### Coupling: joint 2 swings {swing['amplitude_rad']:g} rad at {swing['frequency_hz']:g} Hz about "
        f"{swing['offset_rad']:g} rad, joint 1 holds",
        "",
        f"Joint 1's RMS error after {co['settle_s']:g} s; *linear*: |θ₁/r₂| of the arm's sampled loop at the swing's "
        "mean configuration times the swing's RMS (the coupling's nonlinear terms left out).",
        "",
        "| Q on each joint | verdict from the log (joints) | linear loop over the swing | joint 1 RMS error | linear | "
        "no JTF / this, simulated | linear |",
        "|---|---|---|---|---|---|---|",
    ]
    for law, c in co["cases"].items():
        ratio = (
            f"{c['reduction']:.2f} | {c['predicted_reduction']:.2f}" if "reduction" in c else "– | –"
        )
        growth = max(c["linear_growth_per_s"])
        frozen = f"{'stable' if c['linear_stable'] else '**unstable**'} (slowest {growth:+.3g} /s)"
        lines.append(
            f"| {LABEL[law]} | {c['verdict']} ({', '.join(c['joint_verdicts'])}) | {frozen} | {_mrad(c['rms_error_1_rad'])} | "
            f"{_mrad(c['predicted_rms_error_1_rad'])} | {ratio} |"
        )
    disagree = [
        LABEL[law] for law, c in co["cases"].items() if (c["verdict"] == "unstable") == c["linear_stable"]
    ]
    if disagree:
        lines += [
            "",
            f"The log's verdict and the linear loop disagree for {', '.join(disagree)}: the linear loop is frozen at the "
            "swing's ends and centre, the log's growth estimate fits a forced response whose coupling is nonlinear; "
            "neither settles the other.",
        ]
    inv = arm["invariance"]
    lines += [
        "",
        f"### Configuration invariance: joint 1 at q2 = {', '.join(f'{e:g}' for e in inv['elbows_deg'])} deg "
        f"({inv['payload_kg']:g} kg payload, linear)",
        "",
        "| Q | q2 [deg] | stable | growth [1/s] | bandwidth (−3 dB of θ₁/r₁) | peak sensitivity |",
        "|---|---|---|---|---|---|",
    ]
    for law, entry in inv["laws"].items():
        for row in entry["rows"]:
            width = "–" if row["bandwidth_hz"] is None else f"{row['bandwidth_hz']:.3g} Hz"
            lines.append(
                f"| {LABEL[law]} | {row['elbow_deg']:g} | {'yes' if row['stable'] else '**no**'} | "
                f"{row['growth_rate_per_s']:+.3g} | {width} | {row['peak_sensitivity_db']:.1f} dB |"
            )
    for law, entry in inv["laws"].items():
        spread = entry["bandwidth_spread"]
        lines.append(
            f"- {LABEL[law]}: bandwidth largest / least "
            + ("not defined (unstable somewhere)" if spread is None else f"{spread:.3f}, peak sensitivity spread {entry['peak_sensitivity_spread_db']:.2f} dB")
        )
    b = arm["boundaries"]
    lines += ["", "### Where unity gain loses stability (both joints unity, elbow held)", ""]
    for key, unit in (("elbow", "rad"), ("payload", "kg")):
        e = b[key]
        where = f"at {b['payload_for_elbow_kg']:g} kg payload, along the elbow angle" if key == "elbow" else "at q2 = 0, along the payload"
        if e.get("linear") is None:
            lines.append(f"- {where}: the linear loop changes stability nowhere on the grid")
            continue
        sim = "not bracketed" if e.get("simulated") is None else f"{e['simulated']:.4g} {unit} ({100 * e['relative_difference']:.2f} % apart)"
        lines.append(f"- {where}: linear {e['linear']:.4g} {unit} (becomes {e['becomes']}), simulation (bisection) {sim}")
    step = b["step"]
    lines.append(
        f"- simulation probes: {b['probe_s']:g} s each, a {1e3 * step['amplitude']:g} mrad step on joint 1 at "
        f"{step['time_s']:g} s; Fig. arm_stability_map draws the linear map"
    )
    for key, what in (("hinf_map", "load-decoupling design (w1: load)"), ("hinf_disturbance_map", "disturbance design (w1: disturbance)")):
        hm = b[key]
        unstable = [
            f"{e:.2f} rad at {p:g} kg"
            for p, row in zip(hm["payload_kg"], hm["linear_growth_per_s"], strict=True)
            for e, g in zip(hm["elbow_rad"], row, strict=True)
            if g >= 0
        ]
        lines.append(
            f"- per-joint H∞, {what}, linear map over elbow {hm['elbow_rad'][0]:g}..{hm['elbow_rad'][-1]:g} rad and "
            f"payload {hm['payload_kg'][0]:g}..{hm['payload_kg'][-1]:g} kg: stable at {100 * hm['stable_fraction']:.0f} % of the points"
            + (f"; unstable at {', '.join(unstable)}" if unstable else "")
        )
    pu = arm["pick_up"]
    lines += [
        "",
        f"### Pick-up: {pu['mass_kg']:g} kg at the tip at {pu['time_s']:g} s, elbow at {pu['elbow_rad']:g} rad, joint 1 tracking "
        f"{pu['reference']['amplitude']:g} rad at {pu['reference']['frequency_hz']:g} Hz",
        "",
        "| Q | verdict | RMS before | RMS from 0.5 s after | after / before |",
        "|---|---|---|---|---|",
    ]
    for law, c in pu["cases"].items():
        change = "– (the run ended)" if c["change"] is None else f"{c['change']:.3f}"
        after = c["rms_after_rad"] if c["change"] is not None else None
        lines.append(f"| {LABEL[law]} | {c['verdict']} | {_mrad(c['rms_before_rad'])} | {_mrad(after)} | {change} |")
    gr = arm["gravity"]
    lines += [
        "",
        "### Gravity in the vertical plane, no gravity model (from rest, integrators empty)",
        "",
        "| Q | verdict | joint 1 peak sag | joint 1 RMS error after 2 s | peak sensor torque |",
        "|---|---|---|---|---|",
    ]
    for law, c in gr["cases"].items():
        lines.append(
            f"| {LABEL[law]} | {c['verdict']} | {_mrad(c['peak_sag_1_rad'])} | {_mrad(c['final_error_1_rad'])} | "
            f"{c['peak_gravity_torque_1_nm']:.3g} N m |"
        )
    lines += [
        "",
        "The arm's link masses, lengths and the elbow motor's mass are assumed (docs/model.md §10); every number "
        "above depends on them and on the joint's assumed rotor, sensor and actuator values.",
    ]
    return lines
