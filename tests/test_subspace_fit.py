"""The subspace fit's shortcuts (jtfsim.estimation.growth) against the long way round: the
decomposition against an SVD of the Hankel matrices built one by one, the running-product
Vandermonde against exp(k log z), and the poles-only refit against the amplitude fit it skips."""

import math

import numpy as np
import pytest
from scipy import linalg

from jtfsim.estimation import growth

RATE = 1000.0


def _free_response(n: int) -> np.ndarray:
    """Two unit-RMS channels of known modes: a real decay, a decaying and a growing resonance."""
    k = np.arange(n)
    modes = [(0.0, -30.0), (11.0, -2.0), (37.0, 0.5)]  # (frequency Hz, growth 1/s)
    rows = []
    for phase in (0.0, 1.3):
        y = sum(np.exp(g * k / RATE) * np.cos(2 * math.pi * f * k / RATE + phase * (i + 1)) for i, (f, g) in enumerate(modes))
        rows.append(y / np.sqrt(np.mean(y**2)))
    return np.vstack(rows)


def test_the_decomposition_is_the_hankel_matrices_svd():
    data, lags = _free_response(600), 60
    singular, vectors = growth.signal_subspace(data, lags)
    # each channel's Hankel matrix from scipy, side by side, and its SVD (another algorithm)
    stacked = np.hstack([linalg.hankel(y[:lags], y[lags - 1 :]) for y in data])
    left, expected, _ = np.linalg.svd(stacked, full_matrices=False)
    # the signal's five (a real mode and two pairs); below them the Gram matrix's round-off,
    # sqrt(eps) of the largest, where the SVD's is eps of it
    assert singular[:5] == pytest.approx(expected[:5], rel=1e-12)  # measured 1e-15
    assert np.all(singular[5:] < 1e-7 * singular[0])  # measured 1.5e-8
    # the leading subspace (5 modes: a real one and two pairs) spans the same columns
    top = vectors[:, ::-1][:, :5]
    assert np.linalg.norm(top - left[:, :5] @ (left[:, :5].T @ top)) < 1e-11  # measured 2e-14


def test_the_running_products_are_the_powers():
    poles = np.array([0.999 * np.exp(0.07j), 0.5, 1.001 * np.exp(-0.3j), 1e-3])
    got = growth._powers(poles, 3000)
    expected = np.exp(np.arange(3000)[:, None] * np.log(poles.astype(complex))[None, :])
    # a relative error of about k ulp (measured 1e-13 at most; 3000 ulp is 7e-13)
    nonzero = np.abs(expected) > 1e-280
    assert np.allclose(got[nonzero], expected[nonzero], rtol=2e-12, atol=0)
    assert not np.all(np.isfinite(growth._powers(np.array([2.0 + 0j]), 3000)))  # 2^2999 overflows


def test_the_poles_alone_are_the_poles_the_amplitude_fit_weighs():
    data = _free_response(500)
    for floor in (None, 1e-8):
        weighed = growth.subspace_poles(data, 60, floor)
        alone = growth.subspace_poles(data, 60, floor, weigh=False)
        assert weighed is not None and alone is not None
        np.testing.assert_array_equal(alone[0], weighed[0])  # the same fit up to the amplitudes
        np.testing.assert_array_equal(alone[1] > 0, weighed[1] > 0)
    # the known modes are among them: the real decay included (the refits look the nearest up)
    poles = alone[0][alone[1] > 0]
    found = [(abs(np.angle(z)) * RATE / (2 * math.pi), math.log(abs(z)) * RATE) for z in poles]
    for frequency, rate in [(0.0, -30.0), (11.0, -2.0), (37.0, 0.5)]:
        assert min(abs(f - frequency) + abs(g - rate) for f, g in found) < 1e-9  # measured 1.3e-12


def test_a_mode_that_died_out_is_not_the_slowest():
    """The free response's slowest mode is the slowest that still carries `FREE_WEIGHT` of the
    largest amplitude at the span's end: a slower mode fitted far below it is left out."""
    from jtfsim.sim import modes

    k = np.arange(600) / RATE
    # the modes, known by construction: the light one slower, 2e-4 of the heavy one at the end
    channels = [
        np.exp(-2.0 * k) * np.cos(2 * math.pi * 11.0 * k + phase) + 1e-4 * np.exp(-1.0 * k) * np.cos(2 * math.pi * 30.0 * k)
        for phase in (0.0, 1.0)
    ]
    rows = [y / np.sqrt(np.mean(y**2)) for y in channels]
    fitted = modes._free_modes(np.vstack(rows), RATE, weight=0.0)
    assert fitted is not None and np.min(np.abs(fitted[0] - 30.0)) < 0.01  # the light mode is fitted (measured 1e-8)
    frequency, growth = modes._free_poles(np.vstack(rows), RATE)
    assert frequency == pytest.approx(11.0, abs=1e-3) and growth == pytest.approx(-2.0, abs=1e-3)  # measured 1e-12
