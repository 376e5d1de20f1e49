"""How fast a logged run's oscillation grows: the measured side of a stability verdict.

Two estimates from the same stretch of the log, the longest one where the command stays
off the torque limit (saturation caps growth, so it hides the loop's own dynamics):

- the envelope growth rate: the slope of log(envelope) of the high-passed tracking error;
- the dominant mode: the signal poles of the high-passed error and sensor torque by a
  subspace (matrix-pencil / ESPRIT) fit, and the one that dominates the end of the stretch;
  it also gives the mode's frequency, and works on stretches too short for an envelope.

`measure` gives both from one pass over the log (the run's verdict uses it);
`envelope_growth_rate` gives the first alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from jtfsim.estimation import blas

# the oscillatory modes of interest sit above this; every reference used here is slower
_HIGHPASS_HZ = 3.0
_WINDOW_S = 0.1  # envelope windows: >= one period of the slowest mode of interest
_SKIP_S = 0.2  # transient left out of the fit where the stretch allows
MIN_ENVELOPE_WINDOWS = 3  # fewer windows: no envelope fit (growth None)

# dominant-mode fit: the last MODE_SPAN_S of the stretch, MODE_LAGS rows of the Hankel matrix
MODE_SPAN_S = 1.0
MODE_LAGS = 60
MODE_MAX_ORDER = 16
MODE_RANK_TOLERANCE = 1e-6  # singular values below this fraction of the largest are round-off
# a pole within max(EXCITATION_TOLERANCE_HZ, EXCITATION_TOLERANCE x f) of an excitation
# frequency f or one of its first EXCITATION_HARMONICS harmonics (gravity's sin makes odd
# ones), growing or decaying slower than EXCITATION_GROWTH_PER_S, is the forcing, not the loop
EXCITATION_TOLERANCE_HZ = 0.05
EXCITATION_TOLERANCE = 0.01
EXCITATION_HARMONICS = 20
EXCITATION_GROWTH_PER_S = 0.1
FREE_MODE_FLOOR = 1e-3  # a free mode below this fraction of the forcing at the end has decayed


@dataclass(frozen=True)
class DominantMode:
    """The free mode that dominates a logged run, as a continuous-time pole (the known
    excitation, a reference or disturbance sine, removed before it is picked)."""

    frequency_hz: float
    growth_rate_per_s: float  # > 0 grows, < 0 decays
    # half the spread of the growth rate refitted on each half of the fitted span (inf: a half
    # could not be fitted): the estimate's own uncertainty, which the verdict weighs
    growth_uncertainty_per_s: float = math.inf


def highpass(cutoff_hz: float, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of the second-order Butterworth high-pass, bilinear with the cutoff prewarped.

    The closed form of scipy.signal.butter(2, cutoff_hz, "highpass", fs=rate_hz): with
    K = tan(pi cutoff/rate) and g = 1 + sqrt(2) K + K^2, b = [1, -2, 1]/g and
    a = [1, 2 (K^2 - 1)/g, (1 - sqrt(2) K + K^2)/g].
    """
    k = math.tan(math.pi * cutoff_hz / rate_hz)
    g = 1 + math.sqrt(2) * k + k * k
    return np.array([1.0, -2.0, 1.0]) / g, np.array(
        [1.0, 2 * (k * k - 1) / g, (1 - math.sqrt(2) * k + k * k) / g]
    )


def filter_biquad(b: np.ndarray, a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """y from rest of a0 y_k + a1 y_{k-1} + a2 y_{k-2} = b0 x_k + b1 x_{k-1} + b2 x_{k-2} (a0 = 1).

    The recursion z_k = M z_{k-1} + e1 w_k on z_k = (y_k, y_{k-1}) is summed by recursive
    doubling: after the round with step d each z_k holds its last 2d terms, so log2(n)
    vectorised rounds replace a Python loop over the samples. Rounds stop once M^d has
    decayed below any weight that could show in the output.
    """
    x = np.asarray(x, float)
    w = b[0] * x
    w[1:] += b[1] * x[:-1]
    w[2:] += b[2] * x[:-2]
    z = np.zeros((x.size, 2))
    z[:, 0] = w
    power = np.array([[-a[1], -a[2]], [1.0, 0.0]])
    step = 1
    while step < x.size and np.max(np.abs(power)) > 1e-250:
        z[step:] += z[:-step] @ power.T  # the product is a temporary: no overlap with the sum
        power = power @ power
        step *= 2
    return z[:, 0]


def unsaturated_stretch(u: np.ndarray, torque_limit: float) -> slice:
    """The longest run of ticks whose command is off the torque limit (the earliest of equals)."""
    free = np.abs(u) < torque_limit * (1 - 1e-9)
    if free.size == 0:
        return slice(0, 0)
    edges = np.flatnonzero(np.diff(np.concatenate([[False], free, [False]]).astype(np.int8)))
    starts, ends = edges[0::2], edges[1::2]
    if starts.size == 0:
        return slice(0, 0)
    best = int(np.argmax(ends - starts))
    return slice(int(starts[best]), int(ends[best]))


def _oscillation(x: np.ndarray, rate_hz: float) -> np.ndarray:
    """`x` high-passed from its first sample (the reference-tracking part stripped)."""
    return filter_biquad(*highpass(_HIGHPASS_HZ, rate_hz), x - x[0])


def measure(
    t: np.ndarray,
    error: np.ndarray,
    tau_s: np.ndarray,
    u: np.ndarray,
    torque_limit: float,
    rate_hz: float,
    excitation_hz: tuple[float, ...] = (),
) -> tuple[float | None, float | None, DominantMode | str]:
    """(envelope growth rate, its uncertainty, dominant free mode) of a run, on its longest
    unsaturated stretch; in place of the mode, "decayed" (only the known forcing is left in the
    fitted second) or "none"."""
    stretch = unsaturated_stretch(u, torque_limit)
    if stretch.stop - stretch.start < 3:
        return None, None, "none"
    error_oscillation = _oscillation(error[stretch], rate_hz)  # filtered once, used by both
    growth, uncertainty = _envelope_fit(t[stretch], error_oscillation, rate_hz)
    # the fit's matrices have tens of rows: one BLAS thread (measured: a 300 x 300 eigh 2.0 s on
    # two busy threads, 0.03 s on one; the same numbers), shared with the caller's limit
    with blas.one_thread():
        mode = _mode([error_oscillation, _oscillation(tau_s[stretch], rate_hz)], rate_hz, excitation_hz)
    return growth, uncertainty, mode


def envelope_growth_rate(
    t: np.ndarray, error: np.ndarray, u: np.ndarray, torque_limit: float, rate_hz: float
) -> float | None:
    """Exponential growth rate [1/s] of the oscillatory error envelope on the longest unsaturated stretch."""
    stretch = unsaturated_stretch(u, torque_limit)
    if stretch.stop - stretch.start < 3:
        return None
    return _envelope_slope(t[stretch], _oscillation(error[stretch], rate_hz), rate_hz)


def _envelope_slope(t: np.ndarray, oscillation: np.ndarray, rate_hz: float) -> float | None:
    """The growth rate of a stretch's high-passed error (`_envelope_fit` without its uncertainty)."""
    return _envelope_fit(t, oscillation, rate_hz)[0]


def _envelope_fit(t: np.ndarray, oscillation: np.ndarray, rate_hz: float) -> tuple[float | None, float | None]:
    """The growth rate of a stretch's high-passed error, and two standard errors of it.

    The signal is split into windows of 0.1 s, and log(max |e|) per window over the later half
    is fitted by a straight line; the uncertainty is twice the slope's standard error from the
    fit's residuals (None with fewer than four windows fitted). (None, None) when the stretch
    holds fewer than three windows, or the signal is not finite or identically zero: there is
    nothing to fit.
    """
    per_window = max(1, round(_WINDOW_S * rate_hz))
    n = oscillation.size
    if n < MIN_ENVELOPE_WINDOWS * per_window:
        return None, None
    skip = round(_SKIP_S * rate_hz)
    if n - skip < MIN_ENVELOPE_WINDOWS * per_window:
        skip = 0
    n_windows = (n - skip) // per_window
    span = slice(skip, skip + n_windows * per_window)
    peak = np.abs(oscillation[span]).reshape(n_windows, per_window).max(axis=1)
    if not np.all(np.isfinite(peak)) or not peak.max() > 0:
        return None, None
    floor = peak.max() * 1e-12  # keeps log finite for a signal that decays to round-off
    centres = t[span].reshape(n_windows, per_window).mean(axis=1)
    # the later half: faster modes excited at the start of the stretch have died out by then
    half = slice(n_windows // 2 if n_windows >= 6 else 0, None)
    x, y = centres[half], np.log(np.maximum(peak[half], floor))
    slope, intercept = np.polyfit(x, y, 1)
    if x.size < 4:
        return float(slope), None
    residual = y - (slope * x + intercept)
    standard_error = math.sqrt(float(np.sum(residual**2)) / (x.size - 2) / float(np.sum((x - x.mean()) ** 2)))
    return float(slope), 2.0 * standard_error


def _signal_order(singular: np.ndarray) -> int:
    """The signal subspace's dimension: where the singular values drop most, among those above noise."""
    above = singular > singular[0] * MODE_RANK_TOLERANCE
    n = int(np.count_nonzero(above))
    if n <= 1:
        return n
    drops = np.log(singular[: n - 1] / singular[1:n])
    # a drop into the noise floor, if there is one, counts too
    if n < singular.size:
        drops = np.append(drops, np.log(singular[n - 1] / max(singular[n], singular[0] * 1e-300)))
    return int(np.argmax(drops)) + 1


def signal_subspace(data: np.ndarray, lags: int) -> tuple[np.ndarray, np.ndarray]:
    """(singular values, descending; eigenvectors, ascending) of the channels' stacked Hankel
    matrices (rows of `data`; lags x (channels * windows)): the decomposition `subspace_poles`
    chooses its order and basis from, computed once where several fits share the same data."""
    channels, span = data.shape
    windows = span - lags + 1
    # filled in one copy: row i holds every channel's samples i .. i + windows - 1, side by side
    hankel = np.empty((lags, channels, windows))
    hankel[...] = sliding_window_view(data, windows, axis=1).transpose(1, 0, 2)
    hankel = hankel.reshape(lags, channels * windows)
    power, vectors = np.linalg.eigh(hankel @ hankel.T)  # ascending: squared singular values
    return np.sqrt(np.maximum(power[::-1], 0.0)), vectors


def subspace_poles(
    data: np.ndarray,
    lags: int,
    floor: float | None = None,
    max_order: int = MODE_MAX_ORDER,
    subspace: tuple[np.ndarray, np.ndarray] | None = None,
    weigh: bool = True,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The signal poles of unit-RMS channels (rows of `data`) and each one's amplitude at the end.

    The left singular vectors of the channels' stacked Hankel matrices span the signal's
    modes, whose poles the shift invariance of that subspace gives (ESPRIT); the subspace's
    dimension is where the singular values drop most, or, given a `floor`, the number of them
    above `floor` x the largest (a noise-free response: every mode above round-off), at most
    `max_order`. Each pole's amplitude comes from a
    least-squares fit of the channels, then is carried to the end of the span. None when
    nothing can be fitted. `subspace`, if given, is `signal_subspace(data, lags)` already computed.
    `weigh` False skips the amplitude fit, for a caller that needs the poles and not their
    weights (a refit on half the span): each pole's "amplitude" is then 1 where its powers stay
    finite and above zero to the span's end, else 0 (the poles the fit would weigh above 0).
    """
    span = data.shape[1]
    singular, vectors = signal_subspace(data, lags) if subspace is None else subspace
    if floor is None:
        order = _signal_order(singular[: max_order + 1])
    else:
        order = min(max_order, int(np.count_nonzero(singular > singular[0] * floor)))
    if order < 1:
        return None
    basis = vectors[:, -order:]
    shift = np.linalg.lstsq(basis[:-1], basis[1:], rcond=None)[0]
    poles = np.linalg.eigvals(shift)
    poles = poles[np.abs(poles) > 0]
    if not weigh:
        with np.errstate(over="ignore"):
            end = np.exp((span - 1) * np.log(np.abs(poles)))  # |z|^(span - 1), as the amplitude fit's last row
        if not np.all(np.isfinite(end)):
            return None  # as below: powers that overflow
        counts = np.where((end > 0) & (poles.imag >= 0), 1.0, 0.0)
        return (poles, counts) if np.any(counts > 0) else None
    vandermonde = _powers(poles, span)
    if not np.all(np.isfinite(vandermonde)):
        return None  # a pole so far outside the unit circle that its powers overflow: no fit
    try:
        amplitude = np.linalg.lstsq(vandermonde, data.T.astype(complex), rcond=None)[0]
    except np.linalg.LinAlgError:  # the SVD did not converge
        return None
    final = np.sqrt(np.sum(np.abs(amplitude) ** 2, axis=1)) * np.abs(vandermonde[-1])
    final[poles.imag < 0] = 0.0  # one of each conjugate pair
    if not np.any(final > 0) or not np.all(np.isfinite(final)):
        return None
    return poles, final


def _powers(poles: np.ndarray, span: int) -> np.ndarray:
    """The Vandermonde matrix z^k, k = 0 .. span - 1 (rows), of `poles` (columns), by running
    products: a relative error of about k ulp, far below the amplitude fit's own, at a sixth
    of the cost of exp(k log z); a pole so large that its powers overflow gives inf."""
    vandermonde = np.empty((span, poles.size), complex)
    vandermonde[0] = 1.0
    with np.errstate(over="ignore", invalid="ignore"):
        np.cumprod(np.broadcast_to(poles.astype(complex), (span - 1, poles.size)), axis=0, out=vandermonde[1:])
    return vandermonde


def _continuous(pole: complex, rate_hz: float) -> tuple[float, float]:
    """(frequency [Hz], growth rate [1/s]) of a z-plane pole at `rate_hz`."""
    return float(abs(np.angle(pole)) * rate_hz / (2 * math.pi)), float(math.log(abs(pole)) * rate_hz)


def _is_excitation(frequency_hz: float, growth_per_s: float, excitation_hz: tuple[float, ...]) -> bool:
    """A pole that is the known forcing: at an excitation frequency or a harmonic of it, and
    neither growing nor decaying (a persistent sine)."""
    if abs(growth_per_s) > EXCITATION_GROWTH_PER_S:
        return False
    return any(
        abs(frequency_hz - k * f) <= max(EXCITATION_TOLERANCE_HZ, EXCITATION_TOLERANCE * k * f)
        for f in excitation_hz
        for k in range(1, EXCITATION_HARMONICS + 1)
    )


def _free_pole(data: np.ndarray, lags: int, rate_hz: float, excitation_hz) -> complex | str:
    """The dominant free pole of `data` (excitation removed); else why not: "decayed" (only the
    forcing is left) or "none" (nothing could be fitted)."""
    fitted = subspace_poles(data, lags)
    if fitted is None:
        return "none"
    poles, final = fitted
    free = np.array([not _is_excitation(*_continuous(p, rate_hz), excitation_hz) for p in poles])
    candidates = np.where(free, final, 0.0)
    best = int(np.argmax(candidates))
    # a free mode far below the forcing at the end of the span has died out: none dominates
    if not candidates[best] > FREE_MODE_FLOOR * final.max():
        return "decayed"
    return poles[best]


def _mode(
    oscillations: list[np.ndarray], rate_hz: float, excitation_hz: tuple[float, ...] = ()
) -> DominantMode | str:
    """The dominant free mode of a stretch's high-passed channels, with its growth's uncertainty.

    On the last `MODE_SPAN_S` of the stretch, each channel is scaled to unit RMS and its
    poles fitted (`subspace_poles`). Poles at the known excitation frequencies (a sine reference or
    disturbance, which the high-pass does not remove) are the forcing, not the loop, and are
    set aside; of the others, the one with the largest amplitude at the end of the span
    dominates (in an unstable run the growing mode). A free mode whose end amplitude is below
    `FREE_MODE_FLOOR` of the forcing's has decayed: "decayed"; "none" when the stretch is too
    short or the signal is empty. The uncertainty is half the spread of the growth rates refitted on
    each half of the span (the pole nearest in frequency), inf if a half cannot be fitted.
    """
    n = oscillations[0].size
    lags = min(MODE_LAGS, n // 3)
    if lags < 8:
        return "none"
    skip = round(_SKIP_S * rate_hz) if n - round(_SKIP_S * rate_hz) >= 3 * MODE_LAGS else 0
    span = min(n - skip, round(MODE_SPAN_S * rate_hz))
    rows = []
    for oscillation in oscillations:
        y = oscillation[n - span :]
        rms = float(np.sqrt(np.mean(y**2))) if y.size else 0.0
        if math.isfinite(rms) and rms > 0:
            rows.append(y / rms)
    if not rows:
        return "none"
    data = np.vstack(rows)
    pole = _free_pole(data, lags, rate_hz, excitation_hz)
    if isinstance(pole, str):
        return pole
    frequency, growth = _continuous(pole, rate_hz)
    half = span // 2
    spread = []
    for part in (data[:, :half], data[:, half:]):
        part_lags = min(lags, part.shape[1] // 3)
        fitted = subspace_poles(part, part_lags, weigh=False) if part_lags >= 8 else None  # the poles alone
        if fitted is None:
            spread.append(math.inf)
            continue
        poles = fitted[0][fitted[0].imag >= 0] if np.any(fitted[0].imag >= 0) else fitted[0]
        nearest = poles[np.argmin(np.abs(np.abs(np.angle(poles)) * rate_hz / (2 * math.pi) - frequency))]
        spread.append(abs(_continuous(nearest, rate_hz)[1] - growth))
    return DominantMode(frequency, growth, float(max(spread)))
