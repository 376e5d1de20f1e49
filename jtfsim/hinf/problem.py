"""The generalised plant of the model-matching problem, and the checks SB10AD needs before it runs.

Q sees the measured sensor torque w = tau_s and drives the actuator, v = Q w; the performance
outputs are z1 = W1 (H v - w) = W1 chi w (eq. 5), z2 = W2 Q w (eq. 14) and, in the robust
form, z3 = W1 H Delta_H Q w (§4). P = [[-W1, W1 H], [0, W2], [0, W1 H Delta_H], [1, 0]] with
y = w; P22 = 0, so internal stability of the closed loop is stability of Q itself.
"""

from __future__ import annotations

import control
import numpy as np
from scipy import linalg

from jtfsim.errors import JtfsimError

STABILITY_MARGIN = 1e-9  # poles must satisfy Re(p) < -STABILITY_MARGIN * (1 + |p|)


def check_stable(sys, name: str, fix: str) -> None:
    """Raise JtfsimError naming `name` and the `fix` if `sys` has a pole not strictly in the left half plane."""
    poles = np.atleast_1d(sys.poles())
    bad = poles[poles.real >= -STABILITY_MARGIN * (1 + np.abs(poles))]
    if bad.size:
        shown = ", ".join(f"{p:.4g}" for p in bad[:4])
        raise JtfsimError(f"{name} must be stable (in RH-infinity) but has poles at {shown}; {fix}")


def _stack(rows: list[control.StateSpace]) -> control.StateSpace:
    """Stack systems with equal input counts vertically (block-diagonal states)."""
    a = linalg.block_diag(*[np.reshape(r.A, (r.nstates, r.nstates)) for r in rows])
    b = np.vstack([np.reshape(r.B, (r.nstates, r.ninputs)) for r in rows])
    c = linalg.block_diag(*[np.reshape(r.C, (r.noutputs, r.nstates)) for r in rows])
    d = np.vstack([np.reshape(r.D, (r.noutputs, r.ninputs)) for r in rows])
    return control.ss(a, b, c, d)


def generalized_plant(w1: list, h, w2=None, robust: list | None = None) -> control.StateSpace:
    """P from [w, v] to [z1 rows; z2; robust rows; y = w] (model matching, y = w)."""
    h = control.ss(h)
    # [-1, H] as one 1x2 system: e = H v - w
    mh = control.ss(
        h.A,
        np.hstack([np.zeros((h.nstates, 1)), np.reshape(h.B, (h.nstates, 1))]),
        h.C,
        np.hstack([[[-1.0]], np.reshape(h.D, (1, 1))]),
    )
    rows = [control.ss(w) * mh for w in w1]
    zero_in = control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[0.0, 1.0]])
    if w2 is not None:
        rows.append(control.ss(w2) * zero_in)
    for r in robust or []:
        rows.append(control.ss(r) * zero_in)
    rows.append(control.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[1.0, 0.0]]))
    p = _stack(rows)
    # drop the duplicated copies of H (one per row) and other non-minimal states
    return control.minreal(p, verbose=False) if p.nstates else p


def check_problem(p: control.StateSpace, has_second_block: bool) -> None:
    """Check SB10AD's assumptions before calling it; raise JtfsimError naming the weight to change."""
    nz = p.noutputs - 1
    d = np.reshape(p.D, (p.noutputs, p.ninputs))
    d12 = d[:nz, 1:]
    scale = max(1.0, float(np.max(np.abs(d))))
    if np.linalg.norm(d12) <= 1e-8 * scale:
        if has_second_block:
            fix = (
                "make w2 biproper (nonzero at infinite frequency), e.g. a RollOff "
                "{low_gain, high_gain, crossover_hz}"
            )
        else:
            fix = (
                "the one-block problem (eq. 5) with a strictly proper actuator has no proper "
                "optimum: add w2 (e.g. the default RollOff) to get the two-block problem (eq. 14)"
            )
        raise JtfsimError(
            f"rank condition violated: D12 = 0 (Q has no direct path to the weighted "
            f"outputs at infinite frequency); {fix}"
        )
    if p.nstates:
        check_stable(
            p, "the generalised plant (weights and actuator)", "every weight must be stable: change w1/w2"
        )
        # (A3): the v -> z subsystem must have no zeros on the imaginary axis
        sub = control.ss(
            p.A,
            np.reshape(p.B, (p.nstates, p.ninputs))[:, 1:],
            np.reshape(p.C, (p.noutputs, p.nstates))[:nz],
            d12,
        )
        zeros = np.atleast_1d(sub.zeros()) if sub.noutputs == 1 else _tall_zeros(sub)
        finite = zeros[np.isfinite(zeros)]
        axis = finite[np.abs(finite.real) <= 1e-7 * (1 + np.abs(finite))]
        if axis.size:
            shown = ", ".join(f"{z:.4g}" for z in axis[:4])
            raise JtfsimError(
                f"rank condition violated: W1*H and W2 share zeros on the imaginary axis at {shown}; "
                "give w1 or w2 a weight without zeros on the imaginary axis (e.g. no pure s factor)"
            )


def _tall_zeros(sub: control.StateSpace) -> np.ndarray:
    """Invariant zeros of a tall system (where [A - sI, B; C, D] loses column rank)."""
    try:
        return np.atleast_1d(sub.zeros())
    except Exception:  # noqa: BLE001 - non-square zeros may be unsupported; then no zeros found
        return np.zeros(0, complex)
