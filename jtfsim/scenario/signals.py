"""Reference trajectories and link disturbances, evaluated at the control ticks (numpy/scipy only)."""

from __future__ import annotations

import numpy as np

from jtfsim.scenario import sections as sc
from jtfsim.scenario.multisine import multisine


def reference(ref: sc.Reference, t: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
    """Reference rotor angle [rad] at the control ticks t (noise terms draw from `rng`)."""
    if isinstance(ref, sc.SineRef):
        envelope = 1.0
        if ref.fade_in_s > 0:
            envelope = 0.5 - 0.5 * np.cos(np.pi * np.clip(t / ref.fade_in_s, 0.0, 1.0))
        return ref.offset + ref.amplitude * envelope * np.sin(
            2 * np.pi * ref.frequency_hz * t + ref.phase_rad
        )
    if isinstance(ref, sc.RampRef):
        return ref.rate * np.maximum(t - ref.start_s, 0.0)
    if isinstance(ref, sc.StepRef):
        return np.where(t >= ref.time_s, ref.amplitude, 0.0)
    if isinstance(ref, sc.NoiseRef):
        rate_hz = 1.0 / (t[1] - t[0]) if t.size > 1 else 1.0
        rng = np.random.default_rng(0) if rng is None else rng
        return band_limited_noise(t.size, ref.rms, ref.bandwidth_hz, rate_hz, rng) if t.size > 1 else t * 0
    if isinstance(ref, sc.MultisineRef):
        return multisine(t, ref.rms, ref.f_min_hz, ref.f_max_hz, ref.period_s)
    return sum((reference(term, t, rng) for term in ref.terms), np.zeros_like(t))


def reference_rate(ref: sc.Reference, t: float) -> float:
    """Reference rate [rad/s] at time t (central difference of `reference`)."""
    if isinstance(ref, sc.NoiseRef | sc.SumRef) and _has_noise(ref):
        ref = _without_noise(ref)  # the noise has no meaningful rate; start on the smooth part
    h = 1e-6
    ends = reference(ref, np.array([max(t - h, 0.0), t + h]))
    return float(ends[1] - ends[0]) / (t + h - max(t - h, 0.0))


def _has_noise(ref: sc.Reference) -> bool:
    terms = ref.terms if isinstance(ref, sc.SumRef) else [ref]
    return any(isinstance(term, sc.NoiseRef) for term in terms)


def _without_noise(ref: sc.Reference) -> sc.Reference:
    terms = ref.terms if isinstance(ref, sc.SumRef) else [ref]
    smooth = [term for term in terms if not isinstance(term, sc.NoiseRef)]
    return sc.SumRef(type="sum", terms=smooth) if smooth else sc.StepRef(type="step", amplitude=0.0)


def disturbance(dist: sc.Disturbance, t: np.ndarray, rate_hz: float, rng: np.random.Generator) -> np.ndarray:
    """External torque on the link [N m] at times t, held over each control period."""
    if isinstance(dist, sc.NoDisturbance):
        return np.zeros_like(t)
    if isinstance(dist, sc.SineDisturbance):
        return dist.amplitude * np.sin(2 * np.pi * dist.frequency_hz * t)
    if isinstance(dist, sc.StepDisturbance):
        return np.where(t >= dist.time_s, dist.amplitude, 0.0)
    return band_limited_noise(t.size, dist.rms, dist.bandwidth_hz, rate_hz, rng) * (t >= dist.start_s)


def band_limited_noise(n: int, rms: float, bandwidth_hz: float, rate_hz: float, rng) -> np.ndarray:
    """Seeded Gaussian noise, 4th-order Butterworth low-passed, scaled to exactly `rms`."""
    from scipy import signal  # about a second to import: only for runs with noise

    white = rng.standard_normal(n)
    sos = signal.butter(4, bandwidth_hz, fs=rate_hz, output="sos")
    noise = signal.sosfilt(sos, white)
    level = np.sqrt(np.mean(noise**2))
    return noise * (rms / level) if level > 0 else noise
