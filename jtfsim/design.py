"""H-infinity synthesis of the positive joint torque feedback filter Q (paper §2-4, issue 3).

The design problem is model matching with Q in RH-infinity: Q sees the measured sensor
torque w = tau_s and drives the actuator, v = Q w, and the performance outputs are

    z1 = W1 (H v - w) = W1 chi w          (eq. 5; chi = H Q - 1, eq. 4)
    z2 = W2 v = W2 Q w                    (eq. 14, roll-off of Q)
    z3 = W1 H Delta_H v                   (§4, robust form W2 = W1 H Delta_H)

Generalised plant P = [[-W1, W1 H], [0, W2], [0, W1 H Delta_H], [1, 0]] (y = w), solved with
python-control's `hinfsyn` (slycot SB10AD). P22 = 0, so internal stability of the closed loop
is stability of Q itself.

Choices (documented in `design_summary` and the report):

- H for synthesis is the actuator with the control loop's sample-and-hold folded in as half a
  control period of extra delay, H = e^{-s(T + dt/2)}/(tau_a s + 1), the delay by a Padé
  approximant of `pade_order`; every check uses the exact delay.
- w1 = "disturbance": W1 = S_d/||S_d||_inf with S_d = -M/(1 + C H M) from the continuous PID
  (C(z) is its Tustin image) and the same Padé H: rational, stable, no fit needed (§2.3).
- w1 = "load": the worst case over `load_inertias` of Lambda = tau_s/tau_n (Theorem 1) as a
  stacked column W1 = [Lambda_1; ...; Lambda_n]/lambda: since chi is scalar,
  ||[W_a chi; W_b chi]|| = || sqrt(|W_a|^2 + |W_b|^2) chi ||, an exact rational envelope of
  max_i |Lambda_i| (within sqrt(n)). Two adjustments make it a usable envelope: the link
  resonance (damping ratio ~0.007 with the default sensor) is widened to
  LOAD_ENVELOPE_DAMPING, so the envelope also covers inertias between the listed ones and Q
  has no needle-sharp features that Tustin's frequency warping would misplace (a 2 Hz shift at
  85 Hz destabilised the loop); and, with gravity, the free-rotor pole at s = 0 is moved to
  -LOW_FREQUENCY_FLOOR_RAD_S so that W1 is in RH-infinity.
- Both weights are flat below LOW_FREQUENCY_FLOOR_RAD_S (`floor_dc`): S_d vanishes at DC (PID
  integrator), which leaves Q(0) free and hinfsyn then parks a pole of Q near the origin.
- gamma is verified: the closed loop of the full-order Q is evaluated on a frequency grid and,
  if it misses hinfsyn's claim, gamma is bisected with suboptimal SB10AD controllers.
- W2: {num, den} or a biproper RollOff; the robust term is added as its own output rows.
"""

from __future__ import annotations

import hashlib
import json
import math
import multiprocessing
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import control
import numpy as np
from scipy import linalg, signal

from jtfsim import linear
from jtfsim.errors import JtfsimError
from jtfsim.filters import DiscreteFilter
from jtfsim.scenario import Hinf, HinfSpec, RollOff, Scenario, TransferFunction, Uncertainty

ALGORITHM_VERSION = "1"  # part of the cache key: bump when the design procedure changes
LOW_FREQUENCY_FLOOR_RAD_S = 2 * math.pi * 1.0  # weights are made flat below ~1 Hz (floor_dc)
LOAD_ENVELOPE_DAMPING = 0.2  # envelope damping ratio of the link resonance in W1 = load
MISMATCH_FRACTION_OF_NYQUIST = 0.2  # discrete-vs-continuous Q compared below this fraction
REDUCTION_TOLERANCE = 0.01  # automatic order: smallest order within 1 % of the full-order norm
FAST_POLE_FACTOR = 10.0  # Q's poles beyond 10 x the control rate [rad/s = 2 pi 10 rate_hz] are residualised
STABILITY_MARGIN = 1e-9  # poles must satisfy Re(p) < -STABILITY_MARGIN * (1 + |p|)


# --- weights ---------------------------------------------------------------------------------------


@dataclass(eq=False)
class Weights:
    """Weights and actuator model of one design problem (continuous python-control systems)."""

    w1: list[control.StateSpace]  # rows of W1 (one row unless stacked over load inertias)
    w2: control.StateSpace | None
    robust: list[control.StateSpace]  # rows W1_i H Delta_H of the robust term (may be empty)
    h: control.StateSpace  # actuator with Padé delay used for synthesis
    delay_s: float  # total delay in h (actuator delay + half a control period)
    time_constant_s: float
    w1_kind: str
    labels: list[str] = field(default_factory=list)

    def h_exact(self, frequency_hz) -> np.ndarray:
        """The synthesis actuator with the exact delay."""
        s = 2j * np.pi * np.asarray(frequency_hz, float)
        return np.exp(-s * self.delay_s) / (self.time_constant_s * s + 1)

    def w1_magnitude(self, frequency_hz) -> np.ndarray:
        """|W1| (root-sum-square over stacked rows)."""
        return _rss([_response(w, frequency_hz) for w in self.w1])

    def w2_magnitude(self, frequency_hz) -> np.ndarray:
        """|W2| of the second block including the robust term (root-sum-square)."""
        f = np.asarray(frequency_hz, float)
        rows = [] if self.w2 is None else [_response(self.w2, f)]
        rows += [_response(w, f) for w in self.robust]
        return _rss(rows) if rows else np.zeros_like(f)

    def objective(self, q_response: np.ndarray, frequency_hz, exact: bool = True) -> np.ndarray:
        """Pointwise |[W1 (1 - H Q); W2 Q; W1 H Delta Q]| for a given Q(jw)."""
        f = np.asarray(frequency_hz, float)
        h = self.h_exact(f) if exact else _response(self.h, f)
        rows = [_response(w, f) * (h * q_response - 1) for w in self.w1]
        if self.w2 is not None:
            rows.append(_response(self.w2, f) * q_response)
        # the robust rows carry the Padé H inside; swap in the exact one
        pade = _response(self.h, f)
        rows += [_response(w, f) / pade * h * q_response for w in self.robust]
        return _rss(rows)


def _response(sys, frequency_hz) -> np.ndarray:
    s = 2j * np.pi * np.asarray(frequency_hz, float)
    return np.asarray(sys(s)).reshape(np.shape(s))


def _rss(rows) -> np.ndarray:
    return np.sqrt(sum(np.abs(r) ** 2 for r in rows))


def _tf(num, den) -> control.StateSpace:
    return control.ss(control.tf(np.asarray(num, float), np.asarray(den, float)))


def rolloff_weight(spec: RollOff) -> control.StateSpace:
    """Biproper W2 = low (s/w_c + 1)/(s/(w_c high/low) + 1): |W2| rises from low to high above w_c."""
    wc = 2 * math.pi * spec.crossover_hz
    return _tf([spec.low_gain / wc, spec.low_gain], [spec.low_gain / (wc * spec.high_gain), 1.0])


def uncertainty_weight(spec: Uncertainty) -> control.StateSpace:
    """First-order multiplicative bound Delta_H = (s/w + low)/(s/(w high) + 1).

    |Delta_H| is `low` at low frequency, `high` at high frequency and about 1 near w
    (Skogestad & Postlethwaite, Multivariable Feedback Control, eq. 7.38 form).
    """
    w = 2 * math.pi * spec.crossover_hz
    return _tf([1.0 / w, spec.low], [1.0 / (w * spec.high), 1.0])


def _check_stable(sys, name: str, fix: str) -> None:
    poles = np.atleast_1d(sys.poles())
    bad = poles[poles.real >= -STABILITY_MARGIN * (1 + np.abs(poles))]
    if bad.size:
        shown = ", ".join(f"{p:.4g}" for p in bad[:4])
        raise JtfsimError(f"{name} must be stable (in RH-infinity) but has poles at {shown}; {fix}")


def _hinf_norm_grid(sys, f_hi: float = 1e5) -> float:
    f = np.geomspace(1e-4, f_hi, 6000)
    return float(np.max(np.abs(_response(sys, f))))


def load_weight_rows(scenario: Scenario, inertias) -> list[control.StateSpace]:
    """Rows Lambda_i/lambda of the load-decoupling weight (Theorem 1), lambda = max_i ||Lambda_i||."""
    rows = []
    sensor = scenario.plant.sensor
    for j in inertias:
        # widen the lightly damped link resonance to the envelope damping ratio (see module doc)
        damping = max(sensor.damping, 2 * LOAD_ENVELOPE_DAMPING * math.sqrt(sensor.stiffness * j))
        # gravity only shapes Lambda below ~1 Hz (a notch at sqrt(m g r/J_l), a pole at s = 0);
        # an envelope has no notch, so the weight uses the gravity-free Lambda, floored at DC
        widened = scenario.model_copy(
            update={
                "plant": scenario.plant.model_copy(
                    update={"sensor": sensor.model_copy(update={"damping": damping}), "gravity": False}
                )
            }
        )
        rows.append(control.ss(floor_dc(linear.load_tf(widened, j), LOW_FREQUENCY_FLOOR_RAD_S)))
    lam_max = max(_hinf_norm_grid(r) for r in rows)
    return [r * (1.0 / lam_max) for r in rows]


def floor_dc(sys, floor_rad_s: float) -> control.TransferFunction:
    """Move poles and zeros at s = 0 to s = -floor_rad_s, keeping the gain above floor_rad_s.

    A weight that vanishes at DC leaves Q(0) free and hinfsyn parks a pole of Q next to the
    origin (a closed-loop mode decaying at ~0.05 /s); one that is infinite at DC is not in
    RH-infinity. Either way the weight is made flat below floor_rad_s.
    """
    tf = control.tf(sys)
    num, den = np.ravel(tf.num[0][0]).astype(float), np.ravel(tf.den[0][0]).astype(float)

    def fix(poly):
        roots = np.roots(poly) if poly.size > 1 else np.zeros(0)
        tiny = np.abs(roots) < 1e-9 * max(1.0, float(np.max(np.abs(roots), initial=1.0)))
        lead = poly[0]
        # keep the high-frequency gain: replace factors s by (s + floor)
        return lead * np.real(np.poly(np.where(tiny, -floor_rad_s, roots))) if roots.size else poly

    return control.tf(fix(np.trim_zeros(num, "f")), fix(np.trim_zeros(den, "f")))


def build_weights(scenario: Scenario, spec: HinfSpec) -> Weights:
    """The weights and synthesis actuator of the scenario's H-infinity spec."""
    dt = scenario.control_period_s
    extra = dt / 2  # sample-and-hold as half a period of delay
    h = control.ss(linear.actuator_tf(scenario, spec.pade_order, extra))
    if isinstance(spec.w1, TransferFunction):
        w1 = [_tf(spec.w1.num, spec.w1.den)]
        kind = "user"
        _check_stable(w1[0], "w1", "give w1 {num, den} a denominator with roots in the left half plane")
    elif spec.w1 == "disturbance":
        s_d = control.ss(
            floor_dc(linear.sensitivity_tf(scenario, spec.pade_order, extra), LOW_FREQUENCY_FLOOR_RAD_S)
        )
        _check_stable(
            s_d,
            "w1 = disturbance (S_d of the continuous PID loop)",
            "the PID does not stabilise the rotor; retune controller.pid or give w1 {num, den}",
        )
        w1 = [s_d * (1.0 / _hinf_norm_grid(s_d))]
        kind = "disturbance"
    else:
        w1 = load_weight_rows(scenario, spec.load_inertias)
        kind = "load"
    if isinstance(spec.w2, TransferFunction):
        w2 = _tf(spec.w2.num, spec.w2.den)
        _check_stable(w2, "w2", "give w2 {num, den} a denominator with roots in the left half plane")
    elif isinstance(spec.w2, RollOff):
        w2 = rolloff_weight(spec.w2)
    else:
        w2 = None
    robust = []
    if spec.robust is not None:
        delta = uncertainty_weight(spec.robust)
        robust = [w * h * delta for w in w1]
    labels = [f"load {j} kg m^2" for j in spec.load_inertias] if kind == "load" else [kind]
    return Weights(
        w1, w2, robust, h, scenario.actuator.delay_s + extra, scenario.actuator.time_constant_s, kind, labels
    )


# --- generalised plant and checks ---------------------------------------------------------------------


def _stack(rows: list[control.StateSpace]) -> control.StateSpace:
    """Stack systems with equal input counts vertically (block-diagonal states)."""
    a = _blockdiag([np.atleast_2d(r.A) for r in rows])
    b = np.vstack([np.reshape(r.B, (r.nstates, r.ninputs)) for r in rows])
    c = _blockdiag([np.reshape(r.C, (r.noutputs, r.nstates)) for r in rows])
    d = np.vstack([np.reshape(r.D, (r.noutputs, r.ninputs)) for r in rows])
    return control.ss(a, b, c, d)


def _blockdiag(blocks):
    rows = sum(b.shape[0] for b in blocks)
    cols = sum(b.shape[1] for b in blocks)
    out = np.zeros((rows, cols))
    i = j = 0
    for blk in blocks:
        out[i : i + blk.shape[0], j : j + blk.shape[1]] = blk
        i, j = i + blk.shape[0], j + blk.shape[1]
    return out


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
        _check_stable(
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


# --- hinfsyn under a time bound ---------------------------------------------------------------------


GAMMA_RTOL = 2e-3  # a controller counts as achieving gamma if its grid norm is <= gamma (1 + GAMMA_RTOL)
_VERIFY_GRID_HZ = np.geomspace(1e-4, 1e6, 6000)


def _grid_norm(cl: control.StateSpace) -> float:
    """max over the verification grid of |column| of a one-input closed loop (its H-inf norm)."""
    s = 2j * np.pi * _VERIFY_GRID_HZ
    r = np.asarray(cl(s)).reshape(cl.noutputs, cl.ninputs, -1)
    return float(np.max(np.linalg.norm(r[:, 0, :], axis=0)))


def _verified_synthesis(a, b, c, d):
    """control.hinfsyn, then check its claim; if the closed loop misses gamma, bisect on gamma.

    SB10AD's gamma iteration can report a gamma its own controller does not reach when the
    Riccati solutions are ill-conditioned near the optimum (seen with weights that vanish at
    DC). Then suboptimal controllers (SB10AD job 4) are computed for gamma between the claim
    and the norm actually reached, keeping the smallest gamma whose controller is stable and
    verified on the frequency grid. Returns (K matrices, verified gamma, claimed gamma, rcond).
    """
    from slycot import sb10ad

    plant = control.ss(a, b, c, d)
    k, cl, claimed, rcond = control.hinfsyn(plant, 1, 1)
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


def _hinfsyn_worker(conn, a, b, c, d):
    try:
        k, gam, claimed, rcond = _verified_synthesis(a, b, c, d)
        conn.send(
            (
                "ok",
                (np.asarray(k.A), np.asarray(k.B), np.asarray(k.C), np.asarray(k.D)),
                (gam, claimed),
                np.asarray(rcond).tolist(),
            )
        )
    except Exception as err:  # noqa: BLE001 - reported to the parent as text
        conn.send(("error", f"{type(err).__name__}: {err}", traceback.format_exc(limit=1), None))
    finally:
        conn.close()


def hinfsyn_bounded(p: control.StateSpace, timeout_s: float):
    """control.hinfsyn(P, 1, 1), verified, in a child process; JtfsimError on failure or timeout.

    Returns (K, gamma, gamma claimed by hinfsyn, rcond); gamma is verified on a frequency grid.
    """
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    ctx = multiprocessing.get_context(method)
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(
        target=_hinfsyn_worker,
        args=(child, np.asarray(p.A), np.asarray(p.B), np.asarray(p.C), np.asarray(p.D)),
        daemon=True,
    )
    proc.start()
    child.close()
    try:
        if not parent.poll(timeout_s):
            raise JtfsimError(
                f"hinfsyn did not finish within timeout_s = {timeout_s} s; the problem is "
                "probably infeasible or badly scaled: relax w1 or w2, or raise timeout_s"
            )
        try:
            status, payload, gam, rcond = parent.recv()
        except EOFError:
            raise JtfsimError(
                "hinfsyn crashed (child process exited without a result); check the weights w1/w2"
            ) from None
    finally:
        if proc.is_alive():
            proc.terminate()
        proc.join(1.0)
        parent.close()
    if status != "ok":
        raise JtfsimError(
            f"hinfsyn failed ({payload}); the weights w1/w2 make the problem infeasible "
            "or ill-posed: lower the high-frequency gain of w1 or raise w2"
        )
    return control.ss(*payload), gam[0], gam[1], rcond


# --- synthesis and post-processing ---------------------------------------------------------------------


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
    f = np.asarray(frequency_hz, float)
    qr, hr = _response(q, f), _response(h, f)
    rows = [_response(w, f) * (hr * qr - 1) for w in w1]
    if w2 is not None:
        rows.append(_response(w2, f) * qr)
    rows += [_response(r, f) * qr for r in robust or []]
    return float(np.max(_rss(rows)))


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
        _check_stable(w, "w1" if len(w1) == 1 else f"w1 row {i}", "change w1 to a stable weight")
    _check_stable(control.ss(h), "the actuator H", "the actuator model must be stable")
    p = generalized_plant(w1, h, w2, robust)
    check_problem(p, w2 is not None or bool(robust))
    k, gam, claimed, rcond = hinfsyn_bounded(p, timeout_s)
    f = np.geomspace(1e-3, 1e5, 4000) if frequency_hz is None else np.asarray(frequency_hz, float)
    q = reduce_filter(k, lambda cand: closed_loop_norm_grid(w1, h, w2, robust, cand, f), order, fastest_rad_s)
    return Synthesis(q, k, gam, claimed, rcond, p)


def residualise_fast_poles(k: control.StateSpace, fastest_rad_s: float) -> control.StateSpace:
    """Replace the modes with |pole| > fastest_rad_s by their static gain (singular perturbation).

    Near-optimal hinfsyn controllers carry numerically spurious poles far beyond any frequency
    of interest (|p| ~ 1e9 rad/s here); Tustin would map them onto z = -1.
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
    _check_stable(k, "Q from hinfsyn", "the synthesis returned an unstable Q; check the weights")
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


# --- the public design ------------------------------------------------------------------------------------


@dataclass(eq=False)
class TorqueFilterDesign:
    """An H-infinity torque feedback filter and its checks."""

    q_num: tuple[float, ...]  # continuous Q(s), highest power first
    q_den: tuple[float, ...]
    q_discrete: DiscreteFilter  # Tustin at the control rate
    gamma: float  # from hinfsyn (Padé H)
    achieved_norm: float  # of the reduced continuous Q with the exact delay, dense grid
    achieved_norm_pade: float  # same Q, Padé H (what gamma bounds)
    stable: bool
    mismatch: float  # max relative |Q_d - Q_c|/|Q_c| below MISMATCH_FRACTION_OF_NYQUIST
    mismatch_below_hz: float
    order: int
    full_order: int
    weights: Weights | None = None
    spec: dict = field(default_factory=dict)

    @property
    def q_continuous(self) -> dict:
        """{num, den} of the continuous filter."""
        return {"num": list(self.q_num), "den": list(self.q_den)}


_MEMORY_CACHE: dict[str, TorqueFilterDesign] = {}


def design_key(scenario: Scenario) -> str:
    """Hash of everything the design depends on (spec, plant, actuator, PID, rate)."""
    spec = _hinf_spec(scenario)
    data = {
        "version": ALGORITHM_VERSION,
        "spec": spec.model_dump(mode="json"),
        "plant": scenario.plant.model_dump(mode="json"),
        "actuator": scenario.actuator.model_dump(mode="json"),
        "rate_hz": scenario.controller.rate_hz,
        "pid": scenario.controller.pid.model_dump(mode="json"),
    }
    if spec.w1 != "load":
        data["plant"].pop("link")  # only the load-decoupling weight depends on the link
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:20]


def _hinf_spec(scenario: Scenario) -> HinfSpec:
    feedback = scenario.controller.torque_feedback
    if not isinstance(feedback, Hinf):
        raise JtfsimError(f"controller.torque_feedback: expected {{hinf: {{...}}}}, found {feedback!r}")
    return feedback.hinf


def design_torque_filter(scenario: Scenario, cache_dir: str | Path | None = None) -> TorqueFilterDesign:
    """Design (or fetch from the cache) the H-infinity Q of the scenario's torque_feedback: {hinf: ...}."""
    key = design_key(scenario)
    if key in _MEMORY_CACHE:
        return _MEMORY_CACHE[key]
    spec = _hinf_spec(scenario)
    design = _read_disk_cache(cache_dir, key, scenario, spec) if cache_dir else None
    if design is None:
        design = _design(scenario, spec)
        if cache_dir:
            _write_disk_cache(cache_dir, key, design)
    _MEMORY_CACHE[key] = design
    return design


def _design(scenario: Scenario, spec: HinfSpec) -> TorqueFilterDesign:
    weights = build_weights(scenario, spec)
    # modes beyond FAST_POLE_FACTOR x the control rate play no part below Nyquist
    fastest = 2 * math.pi * FAST_POLE_FACTOR * scenario.controller.rate_hz
    syn = model_matching(
        weights.w1, weights.h, weights.w2, weights.robust, spec.order, spec.timeout_s, fastest_rad_s=fastest
    )
    tf = control.tf(syn.q)
    num = np.ravel(tf.num[0][0]).astype(float)
    den = np.ravel(tf.den[0][0]).astype(float)
    return _finish(scenario, spec, weights, num / den[0], den / den[0], syn.gamma, syn.q_full.nstates)


def _finish(scenario, spec, weights, num, den, gamma, full_order) -> TorqueFilterDesign:
    num, den = np.asarray(num, float), np.asarray(den, float)
    dt = scenario.control_period_s
    qd = tustin(num, den, dt)
    f = np.geomspace(1e-3, 1e5, 8000)
    qc = np.polyval(num, 2j * np.pi * f) / np.polyval(den, 2j * np.pi * f)
    achieved = float(np.max(weights.objective(qc, f, exact=True)))
    achieved_pade = float(np.max(weights.objective(qc, f, exact=False)))
    nyq = 0.5 / dt
    fm = np.geomspace(1e-2, MISMATCH_FRACTION_OF_NYQUIST * nyq, 2000)
    qcm = np.polyval(num, 2j * np.pi * fm) / np.polyval(den, 2j * np.pi * fm)
    mismatch = float(np.max(np.abs(qd.frequency_response(fm) - qcm) / np.maximum(np.abs(qcm), 1e-300)))
    poles = np.roots(den) if den.size > 1 else np.zeros(0)
    stable = bool(np.all(poles.real < 0)) and qd.is_stable()
    return TorqueFilterDesign(
        q_num=tuple(num.tolist()),
        q_den=tuple(den.tolist()),
        q_discrete=qd,
        gamma=float(gamma),
        achieved_norm=achieved,
        achieved_norm_pade=achieved_pade,
        stable=stable,
        mismatch=mismatch,
        mismatch_below_hz=MISMATCH_FRACTION_OF_NYQUIST * nyq,
        order=len(den) - 1,
        full_order=int(full_order),
        weights=weights,
        spec=spec.model_dump(mode="json"),
    )


def tustin(num, den, dt: float) -> DiscreteFilter:
    """Tustin (bilinear) map of num(s)/den(s) through poles and zeros (better conditioned than
    the state-space route for order ~8 filters with coefficients spanning 20 decades)."""
    num = np.trim_zeros(np.asarray(num, float), "f")
    den = np.trim_zeros(np.asarray(den, float), "f")
    if den.size == 1:
        return DiscreteFilter.gain(float(num[0] / den[0]) if num.size == 1 else 0.0, dt)
    zeros = np.roots(num) if num.size > 1 else np.zeros(0)
    poles = np.roots(den)
    gain = num[0] / den[0]
    zd, pd, kd = signal.bilinear_zpk(zeros, poles, gain, 1.0 / dt)
    return DiscreteFilter.from_coefficients(np.real(kd * np.poly(zd)), np.real(np.poly(pd)), dt)


def _read_disk_cache(cache_dir, key, scenario, spec) -> TorqueFilterDesign | None:
    path = Path(cache_dir) / f"hinf-{key}.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    weights = build_weights(scenario, spec)
    q = data["q_continuous"]
    return _finish(scenario, spec, weights, q["num"], q["den"], data["gamma"], data["full_order"])


def _write_disk_cache(cache_dir, key, design: TorqueFilterDesign) -> None:
    path = Path(cache_dir)
    path.mkdir(parents=True, exist_ok=True)
    tmp = path / f".hinf-{key}.json.tmp"
    tmp.write_text(
        json.dumps(
            {"q_continuous": design.q_continuous, "gamma": design.gamma, "full_order": design.full_order}
        )
    )
    tmp.replace(path / f"hinf-{key}.json")


# --- exports -----------------------------------------------------------------------------------------


def design_summary(design: TorqueFilterDesign) -> dict:
    """JSON-able summary: gamma, achieved norm, stability, Q continuous and discrete, poles, zeros."""
    qd = design.q_discrete
    num, den = np.asarray(design.q_num), np.asarray(design.q_den)
    zeros = np.roots(np.trim_zeros(num, "f")) if np.count_nonzero(num) > 1 else np.zeros(0)
    poles = np.roots(den) if den.size > 1 else np.zeros(0)
    return {
        "gamma": design.gamma,
        "achieved_norm": design.achieved_norm,
        "achieved_norm_pade": design.achieved_norm_pade,
        "stable": design.stable,
        "order": design.order,
        "full_order": design.full_order,
        "w1": design.weights.w1_kind if design.weights else None,
        "q_continuous": design.q_continuous,
        "q_discrete": {"num": list(qd.num), "den": list(qd.den), "dt": qd.dt},
        "poles": _complex_list(poles),
        "zeros": _complex_list(zeros),
        "discrete_poles": _complex_list(qd.poles),
        "mismatch": design.mismatch,
        "mismatch_below_hz": design.mismatch_below_hz,
        "h_delay_s": design.weights.delay_s if design.weights else None,
        "spec": design.spec,
    }


def _complex_list(values) -> list[dict]:
    return [{"re": float(np.real(v)), "im": float(np.imag(v))} for v in np.atleast_1d(values)]


def sos_json(design: TorqueFilterDesign) -> dict:
    """Second-order sections of Q(z) (scipy layout b0 b1 b2 a0 a1 a2 per row) as plain data."""
    qd = design.q_discrete
    return {
        "dt": qd.dt,
        "form": "sos, b0 b1 b2 1 a1 a2 per section, cascade, direct form II transposed",
        "sections": qd.sos().tolist(),
    }


def c_header(design: TorqueFilterDesign, name: str = "jtf_q") -> str:
    """A C header with the SOS coefficients of Q(z) and a cascade runner firmware can include."""
    ident = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in name) or "jtf_q"
    if ident[0].isdigit():
        ident = "_" + ident
    upper = ident.upper()
    sos = design.q_discrete.sos()
    lines = [
        f"/* {ident}: H-infinity joint torque feedback filter Q(z), generated by jtfsim. */",
        f"/* gamma = {design.gamma:.6g}, achieved norm (exact delay) = {design.achieved_norm:.6g}. */",
        f"/* Sample period {design.q_discrete.dt:.9g} s; sections b0 b1 b2 a1 a2 (a0 = 1). */",
        f"#ifndef {upper}_H",
        f"#define {upper}_H",
        "",
        f"#define {upper}_DT {design.q_discrete.dt:.17g}",
        f"#define {upper}_NSECTIONS {len(sos)}",
        "",
        f"static const double {ident}_sos[{upper}_NSECTIONS][5] = {{",
    ]
    for row in sos:
        coeffs = ", ".join(f"{c:.17g}" for c in (row[0], row[1], row[2], row[4], row[5]))
        lines.append(f"    {{{coeffs}}},")
    lines += [
        "};",
        "",
        "/* state: 2 doubles per section, zero-initialised; returns the filter output. */",
        f"static inline double {ident}_step(double state[{upper}_NSECTIONS][2], double x)",
        "{",
        f"    for (int i = 0; i < {upper}_NSECTIONS; ++i) {{",
        f"        const double *c = {ident}_sos[i];",
        "        double y = c[0] * x + state[i][0];",
        "        state[i][0] = c[1] * x - c[3] * y + state[i][1];",
        "        state[i][1] = c[2] * x - c[4] * y;",
        "        x = y;",
        "    }",
        "    return x;",
        "}",
        "",
        f"#endif /* {upper}_H */",
        "",
    ]
    return "\n".join(lines)
