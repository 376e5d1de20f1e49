"""Frequency responses of state-space models, evaluated at every point of a grid at once.

G(s) = C (sI - A)^{-1} B + D by Laub's method, as SLICOT's TB05AD does it point by point: A
is reduced once to upper Hessenberg form H = Q^T A Q (orthogonal, backward stable), and
(sI - H) x = Q^T B is solved by Gaussian elimination with partial pivoting, which on a
Hessenberg matrix touches one row pair per column. Here every elimination step runs over
the whole grid at once, so a grid costs O(n^2) numpy arithmetic per point and n Python-level
steps, instead of one library call per point (python-control's own `frequency_response`
makes that call per point too). Laub's method also keeps the accuracy of TB05AD where a
response rolls off far below the size of its terms (a strictly proper weight at high
frequency), which a Schur or eigenvector basis loses to cancellation.
"""

from __future__ import annotations

import numpy as np
from scipy import linalg

CHUNK = 2048  # frequencies per block: bounds the (points x states) work arrays


def _cabs1(z: np.ndarray) -> np.ndarray:
    # |Re| + |Im|: LAPACK's pivot measure for complex elimination
    return np.abs(z.real) + np.abs(z.imag)


def frequency_response(a, b, c, d, s) -> np.ndarray:
    """G(s) of the state-space model (A, B, C, D) at every complex s, shape (outputs, inputs, len(s))."""
    s = np.asarray(s, complex).ravel()
    d = np.atleast_2d(np.asarray(d, float))
    p, m = d.shape
    a = np.atleast_2d(np.asarray(a, float)) if np.size(a) else np.zeros((0, 0))
    n = a.shape[0]
    out = np.empty((p, m, s.size), complex)
    out[...] = d[:, :, None]
    if n == 0 or s.size == 0:
        return out
    h, q = linalg.hessenberg(a, calc_q=True)
    bt = q.T @ np.asarray(b, float).reshape(n, m)
    ct = np.asarray(c, float).reshape(p, n) @ q
    for start in range(0, s.size, CHUNK):
        block = s[start : start + CHUNK]
        out[:, :, start : start + block.size] += np.einsum("pn,fnm->pmf", ct, _solve(h, bt, block))
    return out


def _solve(h: np.ndarray, bt: np.ndarray, s: np.ndarray) -> np.ndarray:
    """x with (s_f I - H) x_f = bt for every s_f, H upper Hessenberg; shape (len(s), n, m)."""
    n, m = bt.shape
    # frequencies last, so that every row operation is contiguous
    rows, rhs = [], []  # row k of U (columns k..n-1) and of the eliminated right-hand side
    current = np.empty((n, s.size), complex)
    current[:] = -h[0, :, None]
    current[0] += s
    current_rhs = np.empty((m, s.size), complex)
    current_rhs[:] = bt[0, :, None]
    for k in range(n - 1):
        # row k + 1 of sI - H, untouched so far: H has nothing below its subdiagonal
        below = np.empty((n - k, s.size), complex)
        below[:] = -h[k + 1, k:, None]
        below[1] += s
        below_rhs = np.empty((m, s.size), complex)
        below_rhs[:] = bt[k + 1, :, None]
        swap = _cabs1(below[0]) > _cabs1(current[0])
        if swap.any():
            current, below = np.where(swap, below, current), np.where(swap, current, below)
            current_rhs, below_rhs = (
                np.where(swap, below_rhs, current_rhs),
                np.where(swap, current_rhs, below_rhs),
            )
        factor = below[0] / current[0]
        rows.append(current)
        rhs.append(current_rhs)
        current = below[1:] - factor * current[1:]
        current_rhs = below_rhs - factor * current_rhs
    rows.append(current)
    rhs.append(current_rhs)
    x = np.empty((n, m, s.size), complex)
    for k in range(n - 1, -1, -1):
        row = rows[k]
        if k < n - 1:
            x[k] = (rhs[k] - np.einsum("jf,jmf->mf", row[1:], x[k + 1 :])) / row[0]
        else:
            x[k] = rhs[k] / row[0]
    return x.transpose(2, 0, 1)


def response(sys, frequency_hz) -> np.ndarray:
    """Complex response of a SISO python-control system at the given frequencies [Hz], grid's shape:
    at s = j 2 pi f, or for a sampled system at z = exp(j 2 pi f dt)."""
    f = np.asarray(frequency_hz, float)
    if not hasattr(sys, "A"):  # a transfer function: through its state-space realisation
        import control

        sys = control.ss(sys)
    s = 2j * np.pi * f.ravel()
    points = np.exp(s * sys.dt) if sys.isdtime(strict=True) else s
    g = frequency_response(sys.A, sys.B, sys.C, sys.D, points)
    return g[0, 0].reshape(f.shape)
