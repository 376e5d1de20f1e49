"""Where one sensitivity estimate lies below another: bands, crossings and coherent means.

Every comparison uses only the bins where both estimates are coherent (coherence at least
`COHERENCE_MIN` in each): a bin the data does not resolve says nothing either way.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from jtfsim.experiments.cases import COHERENCE_MIN, finite


def coherent(*estimates) -> np.ndarray:
    """Bins where every estimate's coherence is at least COHERENCE_MIN (and the responses are finite)."""
    mask = np.ones(estimates[0].frequency_hz.shape, bool)
    for est in estimates:
        mask &= (est.coherence >= COHERENCE_MIN) & np.isfinite(est.response) & (np.abs(est.response) > 0)
    return mask


def band_mean_db(better, worse, band: tuple[float, float]) -> dict[str, Any]:
    """Mean of |worse|/|better| in dB over the coherent bins of `band`, and how many bins that is."""
    f = better.frequency_hz
    mask = coherent(better, worse) & (f >= band[0]) & (f <= band[1])
    diff = worse.magnitude_db[mask] - better.magnitude_db[mask]
    return {"mean_db": finite(float(np.mean(diff))) if diff.size else None, "bins": int(mask.sum())}


def below(lower, upper) -> dict[str, Any]:
    """Where `lower` lies below `upper` over every coherent bin: the bands, the crossings, the worst excess.

    A crossing is interpolated linearly in log frequency between two adjacent coherent bins whose
    difference changes sign; bins without coherence between them break a band.
    """
    f = lower.frequency_hz
    mask = coherent(lower, upper)
    if not mask.any():
        return {"resolved_hz": None, "bands_hz": [], "crossings_hz": [], "fraction_below": None, "worst_excess_db": None}
    index = np.flatnonzero(mask)
    diff = upper.magnitude_db[index] - lower.magnitude_db[index]  # > 0: lower is below
    bands, crossings, start = [], [], None
    for j, i in enumerate(index):
        is_below = diff[j] > 0
        adjacent = j > 0 and index[j - 1] == i - 1
        if j > 0 and adjacent and (diff[j - 1] > 0) != is_below:
            a, b = np.log(f[index[j - 1]]), np.log(f[i])
            crossings.append(float(np.exp(a + (b - a) * diff[j - 1] / (diff[j - 1] - diff[j]))))
        if is_below and (start is None or not adjacent):
            if start is not None:
                bands.append([float(f[start]), float(f[index[j - 1]])])
            start = i
        elif not is_below and start is not None:
            bands.append([float(f[start]), float(f[index[j - 1]])])
            start = None
    if start is not None:
        bands.append([float(f[start]), float(f[index[-1]])])
    return {
        "resolved_hz": [float(f[index[0]]), float(f[index[-1]])],
        "bands_hz": bands,
        "crossings_hz": crossings,
        "fraction_below": float(np.mean(diff > 0)),
        "worst_excess_db": float(max(0.0, -diff.min())),
    }
