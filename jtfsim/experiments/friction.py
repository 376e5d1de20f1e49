"""Experiment `friction`: Stribeck bearing friction through velocity reversals, none / unity / H-inf.

Two references per law (scenarios ``friction_{none,unity,hinf}``): the shipped slow sine,
whose reversals cross the friction's jump (its error there is the quadrant glitch of motion
control), and a slow ramp inside the Stribeck region's falling friction, where a soft loop
sticks and slips. Near each reversal of the reference (``REVERSAL_WINDOW_S``) the RMS and
peak tracking error and the time the rotor sticks (``|omega| < omega_r``, the friction's
regularisation band) are measured after the start-up (``SETTLE_S``). The window matters: the
error peaks after the reversal, once the PID has built up the breakaway torque.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from jtfsim.errors import JtfsimError
from jtfsim.experiments.cases import load_case, run_case
from jtfsim.experiments.section import Claim, Context, Section
from jtfsim.registry import EXPERIMENTS
from jtfsim.scenario import Friction
from jtfsim.sim import limit_cycle

LAWS = ("none", "unity", "hinf")
DURATION_S = 6.0
SETTLE_S = 1.0
# from before to after each reversal of the reference: the error peaks about 0.15 s after
# one, once the PID has built up the torque to break the rotor away
REVERSAL_WINDOW_S = (0.05, 0.3)
# claims (f2), (f3) depend on the window: they are computed again with its end moved by this
WINDOW_END_SHIFT_S = 0.1
SLOW_RAMP_RAD_S = 0.01  # a fifth of the Stribeck velocity
PEAK_GROWTH_TOLERANCE = 0.01  # the last reversal's error peak against the first: no growth
REFERENCES = {"sine": {}, "slow_ramp": {"reference": {"type": "ramp", "rate": SLOW_RAMP_RAD_S}}}


def _band(scen) -> float:
    return next(e.regularisation_velocity for e in scen.plant.effects if isinstance(e, Friction))


def reversal_measures(ts: dict, band: float, window: tuple[float, float] = REVERSAL_WINDOW_S) -> dict[str, Any]:
    """RMS and peak error near the reference's reversals (`window`: seconds before and after each),
    stick time, over the record after SETTLE_S."""
    t, ref, theta = ts["t"], ts["reference"], ts["theta"]
    dt = float(t[1] - t[0])
    error = ref - theta
    rate = np.gradient(theta, dt)
    ref_rate = np.gradient(ref, dt)
    after = t >= SETTLE_S
    # a reversal: the reference's rate changes sign between its non-zero samples (a sample of
    # exactly zero at the turn must not count it twice)
    moving = np.flatnonzero(ref_rate != 0)
    flips = moving[1:][np.sign(ref_rate[moving[1:]]) != np.sign(ref_rate[moving[:-1]])]
    turns = t[flips][t[flips] >= SETTLE_S]
    near = np.zeros(t.size, bool)
    for turn in turns:
        near |= (t >= turn - window[0]) & (t <= turn + window[1])
    near &= after
    stuck = (np.abs(rate) < band) & after
    measured = {
        "finite": bool(np.all(np.isfinite(error))),
        "rms_error_rad": float(np.sqrt(np.mean(error[after] ** 2))),
        "peak_error_rad": float(np.max(np.abs(error[after]))),
        "reversals": int(turns.size),
        "stick_time_s": float(stuck.sum() * dt),
        "peak_friction_nm": float(np.max(np.abs(ts["friction_torque"][after]))),
    }
    # no growth: the error's peak in the last reversal window against the first (1: a periodic steady state)
    if turns.size >= 2:
        peaks = [np.max(np.abs(error[(t >= turn - window[0]) & (t <= turn + window[1])])) for turn in turns]
        measured["peak_growth_ratio"] = float(peaks[-1] / peaks[0])
    if turns.size:
        measured |= {
            "rms_error_near_reversals_rad": float(np.sqrt(np.mean(error[near] ** 2))),
            "peak_error_near_reversals_rad": float(np.max(np.abs(error[near]))),
            "stick_time_per_reversal_s": float((stuck & near).sum() * dt / turns.size),
        }
    return measured


@EXPERIMENTS.add("friction")
class FrictionExperiment:
    """Friction through reversals and on a slow ramp: errors near reversals and stick time per law."""

    name = "friction"
    steps = ("friction runs",)
    scenario_files = ("friction_",)

    def check(self, overrides: dict) -> None:
        """Every run needs the friction it measures: refuse overrides that remove it, before any run."""
        for law in LAWS:
            scen = load_case(f"friction_{law}", DURATION_S, overrides)
            if not any(isinstance(e, Friction) for e in scen.plant.effects):
                raise JtfsimError(
                    f"--set plant.effects: the {self.name} experiment measures a friction effect, and "
                    f"friction_{law} has none after the overrides; keep one in plant.effects"
                )

    def run(self, context: Context) -> Section:
        cases = {
            (ref, law): run_case(
                load_case(f"friction_{law}", DURATION_S, context.overrides, **{**values, "name": f"friction-{law}-{ref}"})
            )
            for ref, values in REFERENCES.items()
            for law in LAWS
        }
        context.done(self.steps[0])
        measured = {
            f"{ref}/{law}": {
                "verdict": c.result.metrics.verdict,
                "diverged": c.result.metrics.diverged,
                # bounded but not decaying: an oscillation that holds its amplitude to the end
                "limit_cycle": limit_cycle.named_in(c.result.metrics.stability_note),
                **reversal_measures(c.result.timeseries, _band(c.scenario)),
            }
            for (ref, law), c in cases.items()
        }
        sine = {law: measured[f"sine/{law}"] for law in LAWS}
        reduction = _reduction_db(sine)
        shifted = {}
        for shift in (-WINDOW_END_SHIFT_S, WINDOW_END_SHIFT_S):
            window = (REVERSAL_WINDOW_S[0], REVERSAL_WINDOW_S[1] + shift)
            runs = {law: cases[("sine", law)] for law in LAWS}
            near = {law: reversal_measures(c.result.timeseries, _band(c.scenario), window) for law, c in runs.items()}
            shifted[f"{window[1]:g}"] = _reduction_db(near)
        summary = {
            "friction": {
                "window_s": list(REVERSAL_WINDOW_S),
                "settle_s": SETTLE_S,
                "slow_ramp_rad_s": SLOW_RAMP_RAD_S,
                "cases": measured,
                "reversal_error_reduction_db": reduction,
                # the same with the window's end moved by -+WINDOW_END_SHIFT_S (key: the end, in s)
                "reversal_error_reduction_db_by_window_end": shifted,
            }
        }
        return Section(self.name, cases, summary, friction_claims(summary))

    def report_lines(self, summary: dict[str, Any]) -> list[str]:
        fr = summary["friction"]
        lines = [
            "## Bearing friction through velocity reversals",
            "",
            f"Errors after {fr['settle_s']:g} s; *near reversals*: from {fr['window_s'][0]:g} s before to {fr['window_s'][1]:g} s after "
            f"each reversal of the reference; *stick*: the rotor slower than the friction's regularisation band. Slow ramp: "
            f"{fr['slow_ramp_rad_s']:g} rad/s, in the Stribeck region's falling friction.",
            "",
            "| reference / Q | verdict | RMS error | peak error | RMS near reversals | peak near reversals | "
            "stick per reversal | stick time |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for key, c in fr["cases"].items():
            near = (
                f"{1e3 * c['rms_error_near_reversals_rad']:.3g} mrad | {1e3 * c['peak_error_near_reversals_rad']:.3g} mrad"
                f" | {1e3 * c['stick_time_per_reversal_s']:.3g} ms"
                if "rms_error_near_reversals_rad" in c
                else "– | – | –"
            )
            lines.append(
                f"| {key} | {c['verdict']}{' (limit cycle)' if c.get('limit_cycle') else ''} | {1e3 * c['rms_error_rad']:.3g} mrad | {1e3 * c['peak_error_rad']:.3g} mrad | "
                f"{near} | {c['stick_time_s']:.3g} s |"
            )
        red = fr["reversal_error_reduction_db"]
        lines += [
            "",
            f"RMS error near reversals against no JTF: unity {red['unity']:+.1f} dB, H∞ {red['hinf']:+.1f} dB "
            "(positive: smaller). Friction acts on the rotor, before the torque sensor, so Q does not measure it.",
        ]
        undetermined = [key for key, c in fr["cases"].items() if key.startswith("sine") and c["verdict"] == "undetermined"]
        if undetermined:
            lines.append(
                f"Undetermined verdicts ({', '.join(undetermined)}): friction drives a periodic response that the growth "
                "estimate cannot separate from a free mode; claim (f1) decides boundedness from the error's peaks "
                "at successive reversals instead."
            )
        cycles = [key for key, c in fr["cases"].items() if c.get("limit_cycle")]
        if cycles:
            lines.append(
                f"Ending in a limit cycle ({', '.join(cycles)}): the error oscillates with a constant amplitude to the "
                "end of the run, which no forcing explains (the run's stability note gives its frequency and amplitude). "
                "The loop is not stable there, but the run is bounded, and claim (f1) counts it as bounded."
            )
        return lines

    def figures(self, section: Section, sections: dict[str, Section]) -> dict:
        from jtfsim.plots import effects as plots

        runs = {law: section.cases[("sine", law)].result.timeseries for law in LAWS}
        velocities = {law: np.gradient(ts["theta"], float(ts["t"][1] - ts["t"][0])) for law, ts in runs.items()}
        return {
            "friction_time": plots.friction_time(runs),
            "friction_velocity": plots.friction_velocity(runs, velocities),
        }


def _reduction_db(sine: dict[str, dict]) -> dict[str, float]:
    """RMS error near reversals against no JTF's, in dB (positive: smaller), per torque-feedback law."""
    none = sine["none"]["rms_error_near_reversals_rad"]
    return {law: float(20 * np.log10(none / sine[law]["rms_error_near_reversals_rad"])) for law in LAWS[1:]}


def friction_claims(summary: dict[str, Any]) -> list[Claim]:
    """Stable and finite with friction on; does torque feedback lower the error near reversals?"""
    fr = summary["friction"]
    cases = fr["cases"]
    # bounded, not growing: finite, never diverged, and through the reversals a repeating error
    # (the verdict's growth estimate cannot decide a friction-driven periodic response: it
    # says undetermined, so the periodicity of the error's peaks decides here)
    # a limit cycle is unstable as a loop but bounded: it counts as bounded, and is named
    def sound(c: dict) -> bool:
        repeats = abs(c.get("peak_growth_ratio", 1.0) - 1.0) <= PEAK_GROWTH_TOLERANCE
        bounded = c["verdict"] != "unstable" or (c.get("limit_cycle", False) and not c.get("diverged", True))
        return c["finite"] and c["verdict"] != "non_finite" and bounded and repeats

    good = [key for key, c in cases.items() if sound(c)]
    cycles = [key for key, c in cases.items() if c.get("limit_cycle")]
    held = f"; {len(cycles)} of them end in a limit cycle ({', '.join(cycles)}): bounded, not decaying" if cycles else ""
    claims = [
        Claim(
            "f1",
            "friction experiment; basis: the simulated runs' verdicts and error peaks",
            "every run with Stribeck friction on stays bounded and finite at the default physics step",
            f"{len(good)} of {len(cases)} runs finite, not diverged, their error peaks at the last reversal "
            f"within {100 * PEAK_GROWTH_TOLERANCE:g} % of the first{held}",
            "all",
            len(good) == len(cases),
            {"sound": good, "runs": len(cases), "peak_growth_tolerance": PEAK_GROWTH_TOLERANCE, "limit_cycles": cycles},
            source="testbed",
        )
    ]
    before, end = fr["window_s"]
    by_end = fr.get("reversal_error_reduction_db_by_window_end", {})
    for i, law in enumerate(LAWS[1:]):
        label = "unity" if law == "unity" else "H∞"
        red = fr["reversal_error_reduction_db"][law]
        others = {edge: row[law] for edge, row in by_end.items()}
        claims.append(
            Claim(
                f"f{i + 2}",
                "friction experiment; basis: the simulated RMS error near reversals",
                f"{label} JTF lowers the tracking error near velocity reversals against no JTF",
                f"RMS error near reversals {red:+.1f} dB against no JTF (sine; window {before:g} s before to {end:g} s "
                "after each reversal"
                + "".join(f"; ending {edge} s after: {v:+.1f} dB" for edge, v in others.items())
                + ")",
                "> 0 dB" + (" at every window shown" if others else ""),
                bool(others) and red > 0 and all(v > 0 for v in others.values()),
                {"reduction_db": red, "window_s": [before, end], "by_window_end_db": others},
                source="testbed",
            )
        )
    return claims
