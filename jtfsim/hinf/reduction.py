"""Order reduction of a synthesised Q: spurious states out, then balanced residualisation."""

from __future__ import annotations

import control
import numpy as np
from scipy import linalg

from jtfsim.errors import JtfsimError
from jtfsim.hinf.problem import check_stable

REDUCTION_TOLERANCE = 0.01  # automatic order: smallest order within 1 % of the full-order norm


def residualise_fast_poles(k: control.StateSpace, fastest_rad_s: float) -> control.StateSpace:
    """Replace the modes with |pole| > fastest_rad_s by their static gain (singular perturbation).

    Near-optimal hinfsyn controllers carry numerically spurious poles far beyond any frequency
    of interest; Tustin would map them onto z = -1.
    """
    a = np.atleast_2d(k.A)
    if a.size == 0 or np.max(np.abs(np.linalg.eigvals(a))) <= fastest_rad_s:
        return k
    t, u, n_slow = linalg.schur(a, output="real", sort=lambda re, im: abs(complex(re, im)) <= fastest_rad_s)
    b = u.T @ np.reshape(k.B, (k.nstates, k.ninputs))
    c = np.reshape(k.C, (k.noutputs, k.nstates)) @ u
    t11, t12, t22 = t[:n_slow, :n_slow], t[:n_slow, n_slow:], t[n_slow:, n_slow:]
    # block-diagonalise: x1 = x1' + X x2 with T11 X - X T22 = -T12
    x = linalg.solve_sylvester(t11, -t22, -t12)
    b1 = b[:n_slow] - x @ b[n_slow:]
    b2 = b[n_slow:]
    c1 = c[:, :n_slow]
    c2 = c[:, n_slow:] + c1 @ x
    d = np.reshape(k.D, (k.noutputs, k.ninputs)) - c2 @ np.linalg.solve(t22, b2)
    if n_slow == 0:
        return control.ss(np.zeros((0, 0)), np.zeros((0, k.ninputs)), np.zeros((k.noutputs, 0)), d)
    return control.ss(t11, b1, c1, d)


def reduce_filter(
    k: control.StateSpace, norm_of, order: int | None, fastest_rad_s: float | None = None
) -> control.StateSpace:
    """Drop spurious states (cancellations, very fast poles), then balanced residualisation."""
    k = control.minreal(k, verbose=False) if k.nstates else k
    if k.nstates == 0:
        return k
    check_stable(k, "Q from hinfsyn", "the synthesis returned an unstable Q; check the weights")
    if fastest_rad_s is not None:
        k = residualise_fast_poles(k, fastest_rad_s)
        if k.nstates == 0:
            return k
    full = norm_of(k)
    candidates = [order] if order is not None else range(1, k.nstates)
    for n in candidates:
        if n >= k.nstates:
            return k
        try:
            red = control.balred(k, n, method="matchdc")
        except Exception:  # noqa: BLE001 - ill-conditioned orders are skipped
            continue
        poles = np.atleast_1d(red.poles())
        if np.any(poles.real >= 0):
            continue
        if order is not None or norm_of(red) <= full * (1 + REDUCTION_TOLERANCE):
            return red
    if order is not None:
        raise JtfsimError(f"order = {order}: balanced reduction of Q to this order failed; raise order")
    return k
