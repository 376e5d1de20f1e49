"""The run policy both engines follow: when a run ends, what it logs, and what verdict it earns.

A run ends early, cleanly, when the tracking error leaves `stability.max_error_rad`, when
the state or the command stops being finite (that tick is not logged), or when the command
sits on the torque limit in every `SATURATION_BLOCK_S` block for `stability.max_saturated_s`
(the limit cycle a saturating amplifier turns an unstable loop into). The engines run the
per-tick tests inline, on their own arithmetic (scalar or lanes), and hand every ending to the
`Monitor`, which owns the rules, the time-series layout and the metrics. A run in which
MuJoCo counted a warning (a numerical failure: jtfsim.plant.mjwarnings), or whose state or
command stopped being finite, gets the verdict `non_finite`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from jtfsim.estimation import blas
from jtfsim.estimation.growth import DominantMode, measure, unsaturated_stretch
from jtfsim.plant import mjwarnings
from jtfsim.scenario import Scenario
from jtfsim.sim import limit_cycle, modes
from jtfsim.sim.channels import CHANNELS
from jtfsim.sim.result import VERDICT_OF, RunMetrics, SlowestMode

SATURATION_BLOCK_S = 0.1  # the limit-cycle test looks at the command in blocks of this length
NON_FINITE = "non-finite state"
NON_FINITE_COMMAND = "non-finite command (the controller overflowed)"


@dataclass(frozen=True)
class Ending:
    """How a run ended: why (empty: it ran its full duration), how many ticks it logged, and
    whether the numbers failed (a non-finite state or command, or a MuJoCo warning)."""

    reason: str
    ticks: int
    non_finite: bool = False


# more blocks than any run can hold: a limit-cycle rule longer than this never fires
_NEVER = 2**62


def _blocks(duration_s: float) -> int:
    """Whole saturation blocks in `duration_s` (any finite duration; huge ones never end a run)."""
    ratio = duration_s / SATURATION_BLOCK_S
    return math.ceil(ratio) if ratio < _NEVER else _NEVER


@dataclass(frozen=True)
class Monitor:
    """The divergence rules and verdict thresholds of one scenario."""

    max_error_rad: float
    max_saturated_s: float
    growth_threshold_per_s: float
    torque_limit: float
    rate_hz: float
    block_ticks: int  # ticks per saturation block
    blocks_to_limit_cycle: int  # consecutive saturated blocks that make a limit cycle
    excitation_hz: tuple[float, ...] = ()  # the reference's and disturbance's sine frequencies
    noise_driven: bool = False  # a random input drives the loop (noise disturbance, sensor noise)
    settle_s: float = 0.0  # the references' fade-in: the log before it is not the steady response
    integrates_error: bool = False  # the law sums the tracking error (a PID with ki > 0): its integral is known
    unknown_forcing: bool = False  # an input drives the loop that is no periodic forcing of `excitation_hz`

    @classmethod
    def for_scenario(cls, scenario: Scenario) -> Monitor:
        rate = scenario.controller.rate_hz
        rules = scenario.stability
        return cls(
            max_error_rad=rules.max_error_rad,
            max_saturated_s=rules.max_saturated_s,
            growth_threshold_per_s=rules.growth_threshold_per_s,
            torque_limit=scenario.joint_torque_limit,
            rate_hz=rate,
            block_ticks=max(1, round(SATURATION_BLOCK_S * rate)),
            blocks_to_limit_cycle=_blocks(rules.max_saturated_s),
            excitation_hz=excitation_frequencies(scenario),
            noise_driven=noise_driven(scenario),
            unknown_forcing=unknown_forcing(scenario),
            settle_s=max(getattr(scenario.joint(i).reference, "fade_in_s", 0.0) for i in range(1, scenario.n_joints + 1)),
        )

    def error_exit(self, k: int, theta: float, u: float) -> Ending:
        """Tick k failed the error test (|r - theta| not within the bound, NaN included)."""
        if math.isfinite(theta) and math.isfinite(u):
            return Ending(
                f"tracking error beyond stability.max_error_rad = {self.max_error_rad:g} rad", k + 1
            )
        # a non-finite tick is not logged
        return Ending(NON_FINITE if not math.isfinite(theta) else NON_FINITE_COMMAND, k, True)

    def numerical(self, ending: Ending, warning_counts) -> Ending:
        """`ending`, or a non_finite one carrying MuJoCo's text if the run counted warnings."""
        text = mjwarnings.describe(warning_counts)
        if not text:
            return ending
        return Ending(text if not ending.non_finite else f"{ending.reason}; {text}", ending.ticks, True)

    def limit_cycle_exit(self, k: int) -> Ending:
        """The block ending at tick k completed a torque limit cycle."""
        return Ending(f"torque limit cycle for stability.max_saturated_s = {self.max_saturated_s:g} s", k + 1)

    def timeseries(self, ticks: int, **channels: np.ndarray) -> dict[str, np.ndarray]:
        """The logged channels of a run, in CHANNELS order, as fresh float arrays of `ticks` samples."""
        columns = {"t": np.arange(ticks) / self.rate_hz, **channels}
        return {name: np.array(columns[name][:ticks], dtype=float) for name in CHANNELS}

    def metrics(self, ts: dict[str, np.ndarray], ending: Ending) -> RunMetrics:
        """Verdict and error metrics of a run's time series.

        A run that ended early is unstable. Otherwise the slowest mode identified from the log
        (`modes`) decides by its growth's 95 % interval; where it cannot be identified, the older
        dominant-mode and envelope estimates; where nothing can tell, the verdict is
        undetermined (`stable` None), never stable by default. The worst estimate decides: in a
        run no noise drives, if the dominant mode (or, where it grows, the envelope) grows
        beyond the tolerance by more than its uncertainty, the run is unstable whatever the
        slowest mode says.
        """
        spoilt = [name for name in CHANNELS if name in ts and not np.all(np.isfinite(ts[name]))]
        if spoilt:  # a channel the tests do not watch (a measured torque, a command) overflowed
            reason = ending.reason or f"non-finite values logged in {', '.join(spoilt)}"
            ending = Ending(reason, ending.ticks, True)
        with np.errstate(all="ignore"):  # huge values make inf, never a numpy warning
            return self._metrics(
                ts, ending, measurable=not {"reference", "theta", "tau_s", "u"} & set(spoilt)
            )

    def _metrics(self, ts: dict[str, np.ndarray], ending: Ending, measurable: bool) -> RunMetrics:
        error = ts["reference"] - ts["theta"]
        u = ts["u"]
        if measurable:
            with blas.one_thread():
                growth, spread, found = measure(
                    ts["t"], error, ts["tau_s"], u, self.torque_limit, self.rate_hz, self.excitation_hz
                )
        else:
            growth, spread, found = None, None, "none"
        mode = found if isinstance(found, DominantMode) else None
        slowest: SlowestMode | str = "the run ended early"  # unstable by rule: `divergence` says why
        span: slice | str = slowest
        if not ending.reason:
            inputs = tuple(ts[name] for name in ("reference", "disturbance") if name in ts)
            span = self._span(u, inputs) if measurable else "the log is not finite"
            slowest = self._slowest(ts["t"], error, ts["tau_s"], span)
        if isinstance(slowest, SlowestMode):
            stable, note = self._interval_verdict(slowest)
        else:
            stable, note = self._verdict(ending, found, growth, spread)
            if not ending.reason:  # say that the older estimates decided, and why
                note = "; ".join(part for part in (f"slowest mode not identified ({slowest})", note) if part)
        # their uncertainties are the fits' own error: an interval only where no noise drives the log
        envelope = (growth, spread) if self._envelope_spans_periods(u) else (None, None)
        growing = self._growing(found, *envelope) if stable is not False and not self.noise_driven else ""
        if growing:  # the worst estimate decides: a response that another estimate sees grow is not stable
            stable, note = False, growing + (f"; {note}" if note else "")
        cycle = None
        if stable is not False and not (self.noise_driven or self.unknown_forcing or isinstance(span, str)):
            cycle = limit_cycle.sustained(ts["t"][span], error[span], self.rate_hz, self.growth_threshold_per_s, self.excitation_hz)
        if cycle is not None:  # an oscillation that holds its amplitude: a grown mode capped, not a decayed one
            stable, note = (False if cycle.shown else None), cycle.describe() + (f"; {note}" if note else "")
        n = error.size
        return RunMetrics(
            stable=stable,
            diverged=bool(ending.reason),
            verdict="non_finite" if ending.non_finite else VERDICT_OF[stable],
            divergence=ending.reason,
            rms_error_rad=float(np.sqrt(np.mean(error**2))) if n else 0.0,
            max_abs_error_rad=float(np.max(np.abs(error))) if n else 0.0,
            growth_rate_per_s=growth,
            dominant_mode=mode,
            stability_note=note,
            final_time_s=float(ts["t"][-1] + 1 / self.rate_hz) if n else 0.0,
            saturated_fraction=float(np.mean(np.abs(ts["u"]) >= self.torque_limit)) if n else 0.0,
            rms_motor_torque=float(np.sqrt(np.mean(ts["tau_d"] ** 2))) if n else 0.0,
            slowest_mode=slowest if isinstance(slowest, SlowestMode) else None,
        )

    def _span(self, u: np.ndarray, inputs: tuple[np.ndarray, ...] = ()) -> slice | str:
        """The stretch the slowest mode is identified on: the longest unsaturated one after the
        fade-in (and, noise-driven, `modes.SETTLE_S` more where the stretch allows; deterministic,
        after the last change of the `inputs`, the reference and disturbance, that is not
        periodic), or why there is none."""
        stretch = unsaturated_stretch(u, self.torque_limit)
        settle = self.settle_s + (modes.SETTLE_S if self.noise_driven else 0.0)
        start = max(stretch.start, round(settle * self.rate_hz))
        if stretch.stop - start < round(modes.SETTLE_S * self.rate_hz):
            start = max(stretch.start, round(self.settle_s * self.rate_hz))
        span = slice(start, stretch.stop)
        if span.stop - span.start < 3:
            return "too little of the log is off the torque limit"
        if not self.noise_driven:  # the free response begins once the inputs are periodic (or constant)
            period = modes.common_period(self.excitation_hz, self.rate_hz)
            if period is not None:
                span = slice(span.start + modes.steady_from([x[span] for x in inputs], period), span.stop)
        return span

    def _slowest(self, t: np.ndarray, error: np.ndarray, tau_s: np.ndarray, span: slice | str) -> SlowestMode | str:
        """The loop's slowest mode on `span` (`_span`), or why there is none."""
        if isinstance(span, str):
            return span
        channels = [error[span], tau_s[span]]
        with blas.one_thread():  # products of a few dozen columns (jtfsim.estimation.blas)
            if self.noise_driven:
                # the law's integrator state, up to its start value (a constant the trend fit removes)
                integral = (np.cumsum(error) / self.rate_hz)[span] if self.integrates_error else None
                return modes.stochastic(t[span], channels, self.rate_hz, self.excitation_hz, integral)
            return modes.transient(channels, self.rate_hz, self.excitation_hz)

    def _envelope_spans_periods(self, u: np.ndarray) -> bool:
        """Whether the envelope's fitted span, the later half of the unsaturated stretch, holds two
        common periods of a periodic forcing: over less, the peaks it fits trace the forced
        waveform within a period (its harmonics beat), not growth from one period to the next."""
        period = modes.common_period(self.excitation_hz, self.rate_hz) if self.excitation_hz else None
        if period is None:
            return True
        stretch = unsaturated_stretch(u, self.torque_limit)
        return (stretch.stop - stretch.start) / 2 >= 2 * period

    def _growing(self, found: DominantMode | str, growth: float | None, spread: float | None) -> str:
        """What the other estimates of the same log say grows, beyond the tolerance by more than
        their uncertainty (the dominant free mode, which may be one the slowest-mode fit does not
        resolve, and, where that mode grows too, the envelope, which sees growth that a
        nonlinearity later caps); "" if none."""
        said = []
        if not isinstance(found, DominantMode):
            return ""
        if found.growth_uncertainty_per_s is not None:
            sigma, u = found.growth_rate_per_s, found.growth_uncertainty_per_s
            if self._beyond_tolerance(sigma, u):
                said.append(f"the dominant mode ({found.frequency_hz:.2f} Hz) grows at {sigma:+.3g} ± {u:.2g} /s")
        # the envelope mixes every mode (two decaying ones beat): it counts where the dominant mode grows too
        growing_mode = found.growth_rate_per_s > self.growth_threshold_per_s
        if growing_mode and growth is not None and spread is not None and self._beyond_tolerance(growth, spread):
            said.append(f"the error envelope grows at {growth:+.3g} ± {spread:.2g} /s")
        if not said:
            return ""
        return " and ".join(said) + f", beyond the tolerance {self.growth_threshold_per_s:g} /s"

    @staticmethod
    def _interval_verdict(slowest: SlowestMode) -> tuple[bool | None, str]:
        """The slowest mode's 95 % interval decides: stable if it lies below zero (the mode
        decays), unstable if above (it grows), undetermined if it holds zero."""
        if slowest.high_per_s < 0:
            return True, ""
        if slowest.low_per_s > 0:
            return False, ""
        return None, (
            f"the slowest mode ({slowest.frequency_hz:.2f} Hz) grows at {slowest.growth_rate_per_s:+.3g} /s, "
            f"95 % interval [{slowest.low_per_s:+.3g}, {slowest.high_per_s:+.3g}] /s: it holds zero, so the "
            "log cannot tell decay from growth (a longer run narrows it)"
        )

    def _verdict(
        self, ending: Ending, found: DominantMode | str, growth: float | None, spread: float | None
    ) -> tuple[bool | None, str]:
        """Ended early: unstable. Else the best growth estimate with its uncertainty u decides by
        its interval against zero (`_decide_by_sign`): stable if growth + u < 0, unstable if
        growth - u > 0. The dominant free mode first; if it cannot tell (or there is none), the
        envelope; with no free mode left above the forcing, stable; otherwise undetermined."""
        if ending.reason:
            return False, ""
        estimates = []
        if isinstance(found, DominantMode):
            u = found.growth_uncertainty_per_s
            estimates.append((f"the dominant mode ({found.frequency_hz:.2f} Hz)", found.growth_rate_per_s, u))
        if growth is not None and spread is not None:
            estimates.append(("the error envelope", growth, spread))
        notes = []
        for what, sigma, u in estimates:
            u = math.inf if u is None else u
            decided = self._decide_by_sign(sigma, u)
            if decided is not None:  # say what decided, however slow its growth or decay
                notes.append(f"{what} {'decays' if decided else 'grows'} at {sigma:+.3g} ± {u:.2g} /s")
                return decided, "; ".join(notes)
            notes.append(f"{what} grows at {sigma:+.3g} ± {u:.2g} /s, not decided")
        if found == "decayed":
            return True, "no free mode left above the forcing: every mode of the loop decayed"
        if notes:
            return None, "; ".join(notes) + ": the interval holds zero (a longer run narrows it)"
        return None, "growth not measurable: too little of the log is off the torque limit, or nothing oscillates"

    @staticmethod
    def _decide_by_sign(sigma: float, u: float) -> bool | None:
        """Stable if sigma + u < 0 (it decays), unstable if sigma - u > 0 (it grows, however
        slowly), else None: the tolerance never makes a measured growth stable."""
        if sigma - u > 0:
            return False
        if sigma + u < 0:
            return True
        return None

    def _beyond_tolerance(self, sigma: float, u: float) -> bool:
        """sigma - u exceeds the tolerance: another estimate's growth that overrules the slowest mode."""
        return sigma - u > self.growth_threshold_per_s


def noise_driven(scenario: Scenario) -> bool:
    """A random input drives the loop: a noise disturbance or sensor noise on any joint."""
    joints = [scenario.joint(i) for i in range(1, scenario.n_joints + 1)]
    return any(getattr(j.disturbance, "type", None) == "noise" or j.controller.sensor_noise_rms > 0 for j in joints)


def unknown_forcing(scenario: Scenario) -> bool:
    """An input drives the loop whose forced response is no periodic one of the excitation: a
    noise reference, or a position-periodic torque (cogging, ripple) on a joint whose reference
    moves on (a ramp), at a frequency that follows the motion. A sustained oscillation there may
    be forced, so it is not called a limit cycle."""
    for i in range(1, scenario.n_joints + 1):
        joint = scenario.joint(i)
        ref = joint.reference
        terms = [getattr(t, "type", None) for t in (ref.terms if getattr(ref, "type", None) == "sum" else [ref])]
        periodic_in_position = any(e.type in ("cogging", "ripple") for e in joint.plant.effects)
        if "noise" in terms or (periodic_in_position and "ramp" in terms):
            return True
    return False


def excitation_frequencies(scenario: Scenario) -> tuple[float, ...]:
    """The sine frequencies the scenario drives the loop with (references, the elbow's too, and
    disturbance) [Hz]; a multisine's fundamental, 1 / its period (every line is a harmonic of it)."""
    refs = [scenario.joint(i).reference for i in range(1, scenario.n_joints + 1)]
    terms = [t for ref in refs for t in (ref.terms if getattr(ref, "type", None) == "sum" else [ref])]
    # a sine of no amplitude is a constant (an arm's held joint), not a forcing
    found = [t.frequency_hz for t in terms if getattr(t, "type", None) == "sine" and t.amplitude != 0]
    found += [1.0 / t.period_s for t in terms if getattr(t, "type", None) == "multisine" and t.rms != 0]
    if getattr(scenario.disturbance, "type", None) == "sine":
        found.append(scenario.disturbance.frequency_hz)
    return tuple(found)
