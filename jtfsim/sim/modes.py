"""The loop's slowest mode, identified from a run's own log: what a run's verdict rests on.

A stable loop's response to its inputs is a deterministic forced part (the reference, a sine
disturbance, gravity and friction on them: periodic, or a settled trend) plus the loop's
modes, driven by any random input and by the start. Both ways below remove the deterministic
part, then identify the modes from what is left, output-only (no input is used):

- **noise-driven** (`stochastic`; a noise disturbance or sensor noise): the periodic steady
  state is removed by subtracting the mean period (the excitation's common period, when it is
  a whole number of ticks and the stretch holds `MIN_PERIODS` of it; otherwise a least-squares
  fit of sines and cosines at each excitation frequency and its first `HARMONICS` harmonics),
  and a quadratic trend (a ramp's or a step's settled error). On what is left, in each band
  of `BANDS` (the full band, and low ones by a brick-wall low-pass and decimation, so that a
  slow mode is not drowned by fast ones; decimation keeps each pole's decay rate), one
  autoregressive model common to the unit-RMS channels is fitted by least squares, its order
  chosen by the Bayesian information criterion (one triangular factor gives every order's
  residual). The slowest pole over the bands is the slowest mode; its 95 % interval is the
  least-squares covariance of the AR coefficients carried to the pole's growth rate (the
  delta method, dz/dc_i = z^(p-i) / A'(z)). A response whose RMS over its last quarter is
  `GROWING` x that over its first is not stationary (a growing mode dominates the noise):
  it is identified as a free response, below. Where the law integrates the error (a PID),
  that integral, in which the integrator's nearly cancelled mode stands out, is fitted alone
  in `INTEGRAL_BANDS`, and its slowest decaying pole competes with the channels'.
- **deterministic** (`transient`; no random input): the steady state is periodic with the
  excitation's period P (constant with no excitation), so the difference x(t) - x(t - P)
  removes it exactly, forced harmonics and all, and leaves the free response, the modes
  scaled by (1 - z^-P): decaying or growing exactly as they do. Its poles come from a
  subspace (ESPRIT) fit over the span where it stands above round-off (at most
  `FREE_SPAN_S`; the last `FREE_SPAN_S` of a response that never decays); the slowest that
  still carries weight at the end of that span is the slowest mode, and its interval is the
  spread of the growth refitted on each half of the span (no noise: what is left is the
  fit's own error). Where the halves disagree so much that the interval holds zero (a
  nonlinear decay, friction's sticking), the slope of log(RMS) of the free response over the
  later half of its span decides, with the 95 % interval of that straight-line fit.

numpy and scipy only (a dedicated package such as statsmodels would bring an ARMA fit but
not the band split or a common model over channels, and costs far more per run).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy import linalg

from jtfsim.estimation.growth import MODE_MAX_ORDER, signal_subspace, subspace_poles
from jtfsim.sim.result import SlowestMode

HARMONICS = 20  # harmonics of each excitation frequency removed with it (no whole period)
MIN_PERIODS = 3  # whole excitation periods needed to remove the mean period
MAX_CYCLES = 20  # an excitation's common period holds at most this many of its cycles
BANDS = (1, 4, 20)  # decimation factors: the full band, a quarter, a twentieth of it
# the law's integral of the error is fitted in slow bands only (a twentieth and a fortieth of the
# full band): there the integrator's slow mode stands out, and its faster modes are filtered off
INTEGRAL_BANDS = (20, 40)
BAND_EDGE = 0.8  # a decimated band's poles above this share of its Nyquist frequency are the filter's
MAX_ORDER = 40  # the AR orders tried, 1 .. MAX_ORDER (fewer on short bands)
MIN_SAMPLES = 200  # per channel and band: fewer, and the band is not fitted
GROWING = 10.0  # noise-driven: a response this much larger at the end than at the start grows
Z95 = 1.96  # the normal quantile of a two-sided 95 % interval
SETTLE_S = 1.0  # noise-driven: left out after the fade-in (the start's transient), where the stretch allows
# deterministic: the free response's span ends where its 0.1 s RMS falls below this share of
# its largest, or below ROUND_OFF_MARGIN x its least (round-off, an encoder's quantum)
FREE_FLOOR = 1e-8
ROUND_OFF_MARGIN = 30.0
FREE_WINDOW_S = 0.1
CONSTANT_LAG_S = 1.0  # the lag of the difference when nothing periodic drives the loop
FREE_SPAN_S = 4.0  # at most this much of the free response is fitted
FREE_LAGS = 60  # Hankel rows of the subspace fit
FREE_WEIGHT = 1e-3  # a pole below this share of the largest amplitude at the span's end has died out
# the halves' refits and the light growing modes' fit: every singular value above this share of
# the largest (the free response is noise-free: the modes above round-off), at most FREE_MAX_ORDER
FREE_ORDER_FLOOR = 1e-8
FREE_MAX_ORDER = 16
STEADY_TOLERANCE = 1e-9  # an input's change over one period below this share of its largest is round-off


def common_period(excitation_hz: tuple[float, ...], rate_hz: float) -> int | None:
    """The excitation's common period in ticks: the least whole number of ticks that holds a
    whole number (at most `MAX_CYCLES`) of every excitation's periods (`CONSTANT_LAG_S` with
    none: a constant steady state repeats at any lag, and a long one keeps the slow modes'
    weight in the difference); None if there is none."""
    if not excitation_hz:
        return max(1, round(CONSTANT_LAG_S * rate_hz))
    period = 1
    for f in excitation_hz:
        ticks = rate_hz / f
        whole = next((k * ticks for k in range(1, MAX_CYCLES + 1) if abs(k * ticks - round(k * ticks)) <= 1e-9 * k * ticks), None)
        if whole is None or round(whole) < 1:
            return None
        period = math.lcm(period, round(whole))
    return period


def working_bytes(ticks: int, rate_hz: float, channels: int) -> float:
    """The largest arrays the slowest mode's fit of `channels` channels over `ticks` ticks makes
    (bytes; the larger of the two ways): the noise-driven AR regressors, ticks x (MAX_ORDER + 1)
    doubles per channel; the deterministic Hankel matrices, FREE_LAGS doubles per channel and
    tick of at most FREE_SPAN_S, and the amplitude fit's complex Vandermonde matrix with its copy."""
    noise_driven = channels * ticks * (MAX_ORDER + 1) * 8
    span = min(ticks, FREE_SPAN_S * rate_hz)
    deterministic = span * (channels * FREE_LAGS * 8 + 2 * MODE_MAX_ORDER * 16)
    return float(max(noise_driven, deterministic))


def remove_deterministic(
    t: np.ndarray, y: np.ndarray, excitation_hz: tuple[float, ...], rate_hz: float
) -> np.ndarray:
    """`y` less its periodic steady state (the mean period, or fitted harmonics) and a quadratic trend."""
    y = np.asarray(y, float)
    period = common_period(excitation_hz, rate_hz) if excitation_hz else None
    columns = []
    if period is not None and y.size >= MIN_PERIODS * period:
        whole = y.size // period * period
        start = y.size - whole  # whole periods ending at the stretch's end
        mean = y[start:].reshape(-1, period).mean(axis=0)
        y = y - mean[(np.arange(y.size) - start) % period]
    else:
        for f in excitation_hz:
            for k in range(1, HARMONICS + 1):
                if k * f < 0.45 * rate_hz:
                    phase = 2 * math.pi * k * f * t
                    columns += [np.sin(phase), np.cos(phase)]
    x = (t - t.mean()) / (float(t[-1] - t[0]) or 1.0)
    basis = np.column_stack([np.ones_like(t), x, x * x, *columns])
    try:  # normal equations: the columns are near-orthogonal, and this is many times cheaper than an SVD
        fit = linalg.solve(basis.T @ basis, basis.T @ y, assume_a="pos", check_finite=False)
    except linalg.LinAlgError:  # a stretch too short to tell the columns apart
        fit = np.linalg.lstsq(basis, y, rcond=None)[0]
    return y - basis @ fit


def _grows(y: np.ndarray) -> bool:
    """The response's RMS over its last quarter is `GROWING` x that over its first or more."""
    quarter = y.size // 4
    return bool(np.sqrt(np.mean(y[-quarter:] ** 2)) >= GROWING * np.sqrt(np.mean(y[:quarter] ** 2))) if quarter else False


def _band(y: np.ndarray, decimation: int) -> np.ndarray:
    """`y` low-passed (brick-wall) to the decimated rate's Nyquist frequency, then decimated."""
    if decimation == 1:
        return y
    spectrum = np.fft.rfft(y)
    spectrum[np.arange(spectrum.size) / y.size > 0.5 / decimation] = 0.0
    return np.fft.irfft(spectrum, y.size)[::decimation]


def _regressors(rows: list[np.ndarray], max_order: int) -> np.ndarray:
    """[y_(k-1) .. y_(k-max_order), y_k] of every row, stacked: filled in place, so that the fit's
    working memory is this one array (`working_bytes`), not the rows' blocks and their copy."""
    length = rows[0].size - max_order
    stacked = np.empty((len(rows) * length, max_order + 1))
    for j, y in enumerate(rows):
        block = stacked[j * length : (j + 1) * length]
        for i in range(1, max_order + 1):
            block[:, i - 1] = y[max_order - i : y.size - i]
        block[:, max_order] = y[max_order:]
    return stacked


def _ar_fit(rows: list[np.ndarray], max_order: int) -> tuple[np.ndarray, np.ndarray] | None:
    """(coefficients c, their covariance) of y_k = sum_i c_i y_(k-i) + e_k common to `rows`,
    at the order the Bayesian information criterion picks; None if the regressors are singular."""
    stacked = _regressors(rows, max_order)
    try:  # the triangular factor of the stacked regressors, from their Gram matrix (a QR's R up to signs)
        r = linalg.cholesky(stacked.T @ stacked, lower=False, check_finite=False)
    except linalg.LinAlgError:
        return None
    n = stacked.shape[0]
    tail = r[:, -1] ** 2
    rss = np.maximum([tail[p:].sum() for p in range(1, max_order + 1)], np.finfo(float).tiny)
    orders = np.arange(1, max_order + 1)
    p = int(orders[np.argmin(n * np.log(rss / n) + orders * math.log(n))])
    rp = r[:p, :p]
    coefficients = linalg.solve_triangular(rp, r[:p, -1])
    inverse = linalg.solve_triangular(rp, np.eye(p))
    # the channels share one realisation of the modes: count the equations of one channel
    variance = rss[p - 1] / (n - p) * len(rows)
    return coefficients, variance * inverse @ inverse.T


def _slowest_pole(coefficients: np.ndarray, covariance: np.ndarray, rate_hz: float, top_hz: float):
    """(frequency [Hz], growth rate [1/s], its standard error) of the AR model's slowest pole below `top_hz`."""
    polynomial = np.concatenate([[1.0], -coefficients])
    poles = np.roots(polynomial)
    poles = poles[(np.abs(poles) > 0) & (np.abs(np.angle(poles)) * rate_hz / (2 * math.pi) <= top_hz)]
    if poles.size == 0:
        return None
    z = poles[int(np.argmax(np.abs(poles)))]
    p = coefficients.size
    dz = z ** (p - np.arange(1, p + 1)) / np.polyval(np.polyder(polynomial), z)
    gradient = rate_hz * np.real(dz / z)  # d(rate ln|z|)/dc = rate Re(dz/z)
    error = math.sqrt(max(float(gradient @ covariance @ gradient), 0.0))
    return float(abs(np.angle(z)) * rate_hz / (2 * math.pi)), float(math.log(abs(z)) * rate_hz), error


def _unit_residuals(t: np.ndarray, channels: list[np.ndarray], rate_hz: float, excitation_hz: tuple[float, ...]) -> list[np.ndarray]:
    """Each channel less its deterministic part, scaled to unit RMS (channels with nothing left dropped)."""
    rows = []
    for y in channels:
        residual = remove_deterministic(t, y, excitation_hz, rate_hz)
        rms = float(np.sqrt(np.mean(residual**2)))
        if math.isfinite(rms) and rms > 0:
            rows.append(residual / rms)
    return rows


def stochastic(
    t: np.ndarray,
    channels: list[np.ndarray],
    rate_hz: float,
    excitation_hz: tuple[float, ...] = (),
    integral: np.ndarray | None = None,
) -> SlowestMode | str:
    """The slowest mode of a noise-driven stretch's channels (equal lengths), or why there is none.

    `integral`, if given, is the law's own integral of the error over the stretch (a PID's
    integrator state, known to whoever runs the controller): the integrator's mode, nearly
    cancelled in the error and the sensor torque, is 1/|s| stronger there than the faster
    modes. It is fitted alone in `INTEGRAL_BANDS`, and its slowest pole, where its interval
    lies below zero, competes with the channels'."""
    if t.size < MIN_SAMPLES:
        return "the stretch is too short to fit a model"
    rows = _unit_residuals(t, channels, rate_hz, excitation_hz)
    if not rows:
        return "nothing is left once the deterministic part is removed"
    if _grows(np.asarray(channels[0], float) - np.mean(channels[0])):
        # not stationary: a growing mode dominates the noise, and the mean period would carry it
        return transient(channels, rate_hz, excitation_hz)
    best = _slowest_over_bands(rows, BANDS, rate_hz)
    if integral is not None:
        integrated = _unit_residuals(t, [integral], rate_hz, excitation_hz)
        slow = _slowest_over_bands(integrated, INTEGRAL_BANDS, rate_hz) if integrated else None
        # a decay only: an integral also sums what is no mode (a start transient's share in the
        # mean period, an encoder's quantum), which reads as a pole near zero; growth shows in the error
        decays = slow is not None and slow.high_per_s < 0
        if decays and (best is None or slow.growth_rate_per_s > best.growth_rate_per_s):
            best = replace(slow, method="stochastic integral")
    return best if best is not None else "the stretch is too short to fit a model"


def _slowest_over_bands(rows: list[np.ndarray], bands: tuple[int, ...], rate_hz: float) -> SlowestMode | None:
    """The slowest pole of one AR model common to `rows` fitted in each band of `bands`, over the bands."""
    best = None
    for decimation in bands:
        band = [_band(y, decimation) for y in rows]
        max_order = min(MAX_ORDER, band[0].size // 10)
        if band[0].size < MIN_SAMPLES or max_order < 2:
            continue
        band_rate = rate_hz / decimation
        fit = _ar_fit(band, max_order)
        top = band_rate / 2 * (1.0 if decimation == 1 else BAND_EDGE)
        pole = None if fit is None else _slowest_pole(*fit, band_rate, top)
        if pole is None or not all(math.isfinite(v) for v in pole):
            continue
        frequency, growth, error = pole
        if best is None or growth > best.growth_rate_per_s:
            best = SlowestMode(frequency, growth, growth - Z95 * error, growth + Z95 * error, "stochastic")
    return best


def _window_rms(free: np.ndarray, rate_hz: float) -> np.ndarray:
    """The RMS of `free` in consecutive windows of `FREE_WINDOW_S`."""
    window = max(1, round(FREE_WINDOW_S * rate_hz))
    n = free.size // window
    return np.sqrt(np.mean(free[: n * window].reshape(n, window) ** 2, axis=1))


def _free_span(free: np.ndarray, rate_hz: float) -> slice:
    """The part of the free response to fit: from the start to where it reaches round-off, or,
    if it never decays there (it grows or persists), its last `FREE_SPAN_S`."""
    rms = _window_rms(free, rate_hz)
    if rms.size < 2:
        return slice(0, 0)
    if rms[-1] >= FREE_WEIGHT * rms.max():
        return slice(max(0, free.size - round(FREE_SPAN_S * rate_hz)), free.size)
    floor = float(rms.min())  # round-off, or an encoder's quantum, where the response has decayed
    alive = np.flatnonzero(rms > max(rms.max() * FREE_FLOOR, ROUND_OFF_MARGIN * floor))
    end = int(alive[-1] + 1) * max(1, round(FREE_WINDOW_S * rate_hz)) if alive.size else 0
    return slice(0, min(end, round(FREE_SPAN_S * rate_hz)))


def _envelope(free: np.ndarray, rate_hz: float) -> tuple[float, float] | None:
    """(growth rate [1/s], half its 95 % interval) of log(window RMS) of a free response, fitted
    by a straight line over the later half of the windows (where the slowest mode dominates)."""
    rms = _window_rms(free, rate_hz)
    rms = rms[rms.size // 2 :]
    if rms.size < 4 or not np.all(rms > 0):
        return None
    centres = (np.arange(rms.size) + 0.5) * FREE_WINDOW_S
    slope, intercept = np.polyfit(centres, np.log(rms), 1)
    residual = np.log(rms) - (slope * centres + intercept)
    error = math.sqrt(float(np.sum(residual**2)) / (rms.size - 2) / float(np.sum((centres - centres.mean()) ** 2)))
    return float(slope), Z95 * error


def _free_lags(data: np.ndarray) -> int:
    """The Hankel rows of the subspace fit of `data` (fewer on a short span; below 8, no fit)."""
    return min(FREE_LAGS, data.shape[1] // 3)


def _free_modes(
    data: np.ndarray,
    rate_hz: float,
    floor: float | None = None,
    weight: float = FREE_WEIGHT,
    subspace: tuple[np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray] | None:
    """(frequencies [Hz], growth rates [1/s]) of the poles of unit-RMS rows that still carry
    `weight` (a share of the largest amplitude at the end), the fit's order where the singular
    values drop most, or (a `floor`) all of them above it; `subspace`: the rows' decomposition
    (`signal_subspace`), if already computed."""
    lags = _free_lags(data)
    # with no weight asked for, the poles alone (every one the fit would weigh above 0)
    fitted = subspace_poles(data, lags, floor, FREE_MAX_ORDER, subspace, weigh=weight > 0) if lags >= 8 else None
    if fitted is None:
        return None
    poles, final = fitted
    weighty = (final >= weight * final.max()) & (final > 0)
    poles = poles[weighty]
    return np.abs(np.angle(poles)) * rate_hz / (2 * math.pi), np.log(np.abs(poles)) * rate_hz


def _free_poles(
    data: np.ndarray, rate_hz: float, floor: float | None = None, subspace: tuple[np.ndarray, np.ndarray] | None = None
) -> tuple[float, float] | None:
    """(frequency [Hz], growth rate [1/s]) of the slowest pole of unit-RMS rows that still carries weight."""
    found = _free_modes(data, rate_hz, floor, subspace=subspace)
    if found is None:
        return None
    i = int(np.argmax(found[1]))
    return float(found[0][i]), float(found[1][i])


def _halves_modes(data: np.ndarray, rate_hz: float) -> list[tuple[np.ndarray, np.ndarray] | None]:
    """Every mode above round-off of each half of the span (None: no fit), all kept (a half may
    not show the whole's mode among its largest: a growing one is lighter in the first half):
    fitted once, whichever of the whole's modes is then looked up in them."""
    span = data.shape[1]
    return [_free_modes(part, rate_hz, FREE_ORDER_FLOOR, weight=0.0) for part in (data[:, : span // 2], data[:, span // 2 :])]


def _halves_spread(halves: list[tuple[np.ndarray, np.ndarray] | None], frequency_hz: float, growth: float) -> float:
    """How far the same mode's growth (the pole nearest `frequency_hz`) refitted on each half of
    the span (`_halves_modes`) lies from `growth` (inf if a half cannot be fitted): the fit's own error."""
    spread = []
    for found in halves:
        if found is None:
            spread.append(math.inf)
            continue
        refitted = float(found[1][int(np.argmin(np.abs(found[0] - frequency_hz)))])
        spread.append(abs(refitted - growth))
    return max(spread)


def _light_growing(
    data: np.ndarray, rate_hz: float, subspace: tuple[np.ndarray, np.ndarray], above: float
) -> tuple[float, float] | None:
    """The slowest weighty pole of the fit of every mode above round-off (`_free_poles` with
    `FREE_ORDER_FLOOR`), or None where no pole of that fit, weighty or not, grows faster than
    `above`: the weighty ones are among them, so the amplitude fit could not find one."""
    every = _free_modes(data, rate_hz, FREE_ORDER_FLOOR, weight=0.0, subspace=subspace)
    if every is not None and not np.any(every[1] > above):
        return None
    return _free_poles(data, rate_hz, FREE_ORDER_FLOOR, subspace)


def steady_from(inputs: list[np.ndarray], period: int) -> int:
    """The first tick of a stretch from which the difference over one `period` is a free
    response: after the last change of any input (the reference, a disturbance) that is not
    periodic with `period` (a step, a ramp that stops); 0 if every input is periodic, and 0
    too if one never becomes so (a ramp that never stops: nothing to gain by waiting)."""
    last, n = -1, min((np.size(x) for x in inputs), default=0)
    for x in inputs:
        x = np.asarray(x[:n], float)
        if n <= period:
            continue
        change = np.abs(x[period:] - x[:-period])
        moving = np.flatnonzero(change > STEADY_TOLERANCE * max(float(np.max(np.abs(x))), np.finfo(float).tiny))
        if moving.size:
            last = max(last, int(moving[-1]))  # the difference's index; x's is period later
    if last < 0 or last + 1 >= n - period:
        return 0
    return last + 1


def transient(channels: list[np.ndarray], rate_hz: float, excitation_hz: tuple[float, ...] = ()) -> SlowestMode | str:
    """The slowest mode of a deterministic stretch's free response, or why there is none."""
    period = common_period(excitation_hz, rate_hz)
    if period is None:
        return "the excitation's period is not a whole number of ticks: its steady state cannot be removed"
    n = channels[0].size
    if n - period < 3 * FREE_LAGS:
        return "the stretch after the fade-in is not much longer than one period of the excitation"
    free = [np.asarray(y[period:], float) - np.asarray(y[:-period], float) for y in channels]
    span = _free_span(free[0], rate_hz)
    if span.stop - span.start < 3 * FREE_LAGS:
        return "the free response is at round-off from the start: nothing left to measure"
    rows = []
    for y in free:
        rms = float(np.sqrt(np.mean(y[span] ** 2)))
        if math.isfinite(rms) and rms > 0:
            rows.append(y[span] / rms)
    if not rows:  # every channel still in the span (a run that never moves)
        return "the free response is zero: nothing to measure"
    data = np.vstack(rows)
    span = data.shape[1]
    subspace = signal_subspace(data, _free_lags(data))  # the span is >= 3 FREE_LAGS long: one for both fits
    whole = _free_poles(data, rate_hz, subspace=subspace)
    if whole is None:
        return "no mode could be fitted to the free response"
    frequency, growth = whole
    halves = _halves_modes(data, rate_hz)
    spread = _halves_spread(halves, frequency, growth)
    # a growing mode too light to be among the largest (its singular values below the largest
    # drop) is still above round-off: fitted with every mode, it decides if its halves agree it grows
    light = _light_growing(data, rate_hz, subspace, max(growth, 0.0))
    if light is not None and light[1] > max(growth, 0.0):
        light_spread = _halves_spread(halves, *light)
        if light[1] - light_spread > 0:
            (frequency, growth), spread = light, light_spread
    if growth - spread <= 0 <= growth + spread:
        # the modes do not fit the halves alike (a nonlinear decay: friction's sticking, say):
        # the free response's envelope, which decays at the slowest rate whatever its shape
        envelope = _envelope(data[0], rate_hz)
        if envelope is not None:
            growth, spread = envelope
            return SlowestMode(frequency, growth, growth - spread, growth + spread, "transient envelope")
    return SlowestMode(frequency, growth, growth - spread, growth + spread, "transient")
