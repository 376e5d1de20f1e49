"""H-infinity synthesis by python-control's `hinfsyn` (SLICOT SB10AD), verified and time-bounded.

SB10AD runs in a child process so that `timeout_s` always applies (SLICOT cannot be
interrupted from Python; `bounded.run_bounded`), and its claimed gamma is checked on a frequency grid: if the
returned controller misses it, gamma is bisected with suboptimal SB10AD controllers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
from slycot import sb10ad

from jtfsim.errors import JtfsimError
from jtfsim.hinf.bounded import run_bounded
from jtfsim.hinf.frequency import frequency_response, response
from jtfsim.hinf.problem import check_problem, check_stable, generalized_plant
from jtfsim.hinf.reduction import reduce_filter
from jtfsim.hinf.weights import rss

GAMMA_RTOL = 2e-3  # a controller counts as achieving gamma if its grid norm is <= gamma (1 + GAMMA_RTOL)
# Closed-loop norms are verified on a dense grid, not by control.norm: these loops are badly
# conditioned (cond(A) about 1e12 for the shipped designs), and there control.norm gave 0.01625
# for the disturbance design's 0.015877, and of the minimal realisation 0.0882 for the load
# design's 0.084869; these 6000 points agree with a 400,000-point grid to 1e-6 on both
_VERIFY_GRID_HZ = np.geomspace(1e-4, 1e6, 6000)
HINFSYN_START = 1e100  # where control.hinfsyn starts SB10AD's gamma iteration
ENTRY_MARGIN = 2.0**20  # SB10AD entered at least this far above a bound on the optimal gamma


def _column_norm(a, b, c, d) -> float:
    """max over the verification grid of |first column| of a state-space model (its H-inf norm)."""
    a, b, c, d = (np.atleast_2d(np.asarray(x, float)) for x in (a, b, c, d))
    r = frequency_response(a, b[:, :1], c, d[:, :1], 2j * np.pi * _VERIFY_GRID_HZ)
    return float(np.max(np.linalg.norm(r[:, 0, :], axis=0)))


def _grid_norm(cl: control.StateSpace) -> float:
    """max over the verification grid of |column| of a one-input closed loop (its H-inf norm)."""
    return _column_norm(cl.A, np.reshape(cl.B, (cl.nstates, cl.ninputs)), cl.C, cl.D)


def hinfsyn_entry(a, b, c, d) -> float:
    """The gamma where SB10AD, started at HINFSYN_START, still only halves gamma (see `hinfsyn`)."""
    d11 = np.atleast_2d(d)[:-1, :1]
    if np.any(d11 != 0):  # SB10AD's lower bound is then not 0 and its steps are not halvings
        return HINFSYN_START
    # Q = 0 is admissible (P22 = 0 and P is stable), so ||P11||_inf bounds the optimal gamma
    bound = _column_norm(a, b, np.atleast_2d(c)[:-1], np.atleast_2d(d)[:-1])
    if not math.isfinite(bound) or bound <= 0:
        return HINFSYN_START
    k = math.floor(math.log2(HINFSYN_START / (ENTRY_MARGIN * bound)))
    return math.ldexp(HINFSYN_START, -k) if k > 0 else HINFSYN_START


def hinfsyn(a, b, c, d):
    """control.hinfsyn(P, 1, 1), the same result bit for bit, without its trivial iterations.

    SB10AD (job 3) bisects gamma downwards from its start, its step halving every iteration
    until it is below sqrt(eps). With D11 = 0 its lower bound is 0, and while every gamma
    tried is admissible the k-th iteration tries exactly start/2^k (halving is exact in binary
    floating point), with the state it would have if started there. Every gamma above the
    optimum is admissible (Doyle, Glover, Khargonekar & Francis, IEEE TAC 34(8), 1989), so
    entering at the first start/2^k below ENTRY_MARGIN times a bound on the optimum gives
    the path, and the controller, of the start at HINFSYN_START in far fewer iterations.
    If the entry is not admissible after all, SB10AD is run again from HINFSYN_START.
    Returns (K, closed loop, gamma, rcond) as control.hinfsyn does.
    """
    n, m, p = np.shape(a)[0], np.shape(b)[1], np.shape(c)[0]
    entry = hinfsyn_entry(a, b, c, d)
    try:
        out = sb10ad(n, m, p, 1, 1, entry, a, b, c, d)
    except Exception:  # noqa: BLE001 - not admissible at the entry: the full iteration decides
        if entry == HINFSYN_START:
            raise
        out = sb10ad(n, m, p, 1, 1, HINFSYN_START, a, b, c, d)
    k = control.ss(out[1], out[2], out[3], out[4])
    return k, control.ss(out[5], out[6], out[7], out[8]), out[0], out[9]


def _verified_synthesis(a, b, c, d):
    """`hinfsyn`, then check its claim; if the closed loop misses gamma, bisect on gamma.

    SB10AD's gamma iteration can report a gamma its own controller does not reach when the
    Riccati solutions are ill-conditioned near the optimum (weights that vanish at DC are
    prone to it). Then suboptimal controllers (SB10AD job 4) are computed for gamma between the claim
    and the norm actually reached, keeping the smallest gamma whose controller is stable and
    verified on the frequency grid. Returns (K matrices, verified gamma, claimed gamma, rcond).
    """
    plant = control.ss(a, b, c, d)
    k, cl, claimed, rcond = hinfsyn(a, b, c, d)
    norm = _grid_norm(cl)
    if not np.all(np.linalg.eigvals(np.atleast_2d(cl.A)).real < 0):
        raise RuntimeError("hinfsyn returned a closed loop that is not stable")
    best = (k, max(norm, claimed))
    if norm <= claimed * (1 + GAMMA_RTOL):
        return best[0], float(claimed), float(claimed), rcond
    lo, hi = claimed, norm
    n, m, p_ = plant.nstates, plant.ninputs, plant.noutputs
    for _ in range(30):
        if hi <= lo * (1 + GAMMA_RTOL):
            break
        gam = math.sqrt(lo * hi)
        try:
            out = sb10ad(n, m, p_, 1, 1, gam, a, b, c, d, job=4)
        except Exception:  # noqa: BLE001 - no admissible controller at this gamma
            lo = gam
            continue
        cl_g = control.ss(out[5], out[6], out[7], out[8])
        stable = np.all(np.linalg.eigvals(np.atleast_2d(out[5])).real < 0)
        norm_g = _grid_norm(cl_g)
        if stable and norm_g <= gam * (1 + GAMMA_RTOL):
            hi = gam
            best = (control.ss(out[1], out[2], out[3], out[4]), gam)
            rcond = out[9]
        else:
            lo = gam
    return best[0], float(best[1]), float(claimed), rcond


def _hinfsyn_matrices(a, b, c, d):
    """The verified synthesis as plain arrays (what crosses the process boundary)."""
    k, gam, claimed, rcond = _verified_synthesis(a, b, c, d)
    matrices = (np.asarray(k.A), np.asarray(k.B), np.asarray(k.C), np.asarray(k.D))
    return matrices, (gam, claimed), np.asarray(rcond).tolist()


def _hinfsyn_failed(text: str) -> JtfsimError:
    return JtfsimError(
        f"hinfsyn failed ({text}); the weights w1/w2 make the problem infeasible "
        "or ill-posed: lower the high-frequency gain of w1 or raise w2"
    )


def hinfsyn_bounded(p: control.StateSpace, timeout_s: float):
    """control.hinfsyn(P, 1, 1), verified, in a child process; JtfsimError on failure or timeout.

    Returns (K, gamma, gamma claimed by hinfsyn, rcond); gamma is verified on a frequency grid.
    """
    matrices = [np.asarray(m, float) for m in (p.A, p.B, p.C, p.D)]
    if not all(np.all(np.isfinite(m)) for m in matrices):
        raise JtfsimError("the generalised plant has non-finite coefficients: check the weights w1/w2")
    payload, gam, rcond = run_bounded(
        _hinfsyn_matrices,
        tuple(matrices),
        timeout_s,
        timed_out=f"hinfsyn did not finish within timeout_s = {timeout_s} s; the problem is "
        "probably infeasible or badly scaled: relax w1 or w2, or raise timeout_s",
        failed=_hinfsyn_failed,
    )
    return control.ss(*payload), gam[0], gam[1], rcond


@dataclass(eq=False)
class Synthesis:
    """Result of one model-matching synthesis (continuous)."""

    q: control.StateSpace  # reduced Q
    q_full: control.StateSpace  # as returned by hinfsyn
    gamma: float  # verified: the full-order Q reaches it on the frequency grid
    gamma_claimed: float  # as reported by hinfsyn
    rcond: list[float]
    plant: control.StateSpace


def closed_loop_norm_grid(w1, h, w2, robust, q, frequency_hz) -> float:
    """max over the grid of the stacked objective with the rational H (for checks and reduction)."""
    return objective_on_grid(w1, h, w2, robust, frequency_hz)(q)


def objective_on_grid(w1, h, w2, robust, frequency_hz):
    """q -> `closed_loop_norm_grid` of q, with the weights' and H's responses evaluated once."""
    f = np.asarray(frequency_hz, float)
    hr = response(h, f)
    w1r = [response(w, f) for w in w1]
    w2r = None if w2 is None else response(w2, f)
    robustr = [response(r, f) for r in robust or []]

    def norm(q) -> float:
        qr = response(q, f)
        rows = [w * (hr * qr - 1) for w in w1r]
        if w2r is not None:
            rows.append(w2r * qr)
        rows += [r * qr for r in robustr]
        return float(np.max(rss(rows)))

    return norm


def model_matching(
    w1,
    h,
    w2=None,
    robust=None,
    order: int | None = None,
    timeout_s: float = 30.0,
    frequency_hz=None,
    fastest_rad_s: float | None = None,
) -> Synthesis:
    """min over stable Q of ||[W1 (1 - H Q); W2 Q; robust Q]||_inf (eq. 5 / 14) with hinfsyn.

    `w1` is one system or a list of rows. Q is reduced by balanced residualisation (DC gain kept)
    to `order`, or to the smallest order whose grid norm is within REDUCTION_TOLERANCE of the
    full-order one.
    """
    w1 = list(w1) if isinstance(w1, list | tuple) else [w1]
    w1 = [control.ss(w) for w in w1]
    for i, w in enumerate(w1):
        check_stable(w, "w1" if len(w1) == 1 else f"w1 row {i}", "change w1 to a stable weight")
    check_stable(control.ss(h), "the actuator H", "the actuator model must be stable")
    p = generalized_plant(w1, h, w2, robust)
    check_problem(p, w2 is not None or bool(robust))
    k, gam, claimed, rcond = hinfsyn_bounded(p, timeout_s)
    f = np.geomspace(1e-3, 1e5, 4000) if frequency_hz is None else np.asarray(frequency_hz, float)
    q = reduce_filter(k, objective_on_grid(w1, h, w2, robust, f), order, fastest_rad_s)
    return Synthesis(q, k, gam, claimed, rcond, p)
