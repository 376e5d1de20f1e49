"""Frequency responses on a whole grid at once, against point-by-point evaluation; SB10AD's entry."""

import control
import numpy as np
import pytest
from conftest import SCENARIOS
from slycot import sb10ad

from jtfsim import scenario
from jtfsim.hinf import design, frequency, synthesis
from jtfsim.hinf.frequency import frequency_response, response

SHIPPED = sorted(p for p in SCENARIOS.glob("*hinf*.yaml") if not p.name.startswith("sweep"))
GRID_HZ = np.geomspace(1e-4, 1e6, 6000)  # the verification grid of jtfsim.hinf.synthesis


def point_by_point(sys, frequency_hz) -> np.ndarray:
    """python-control's own evaluation: one SLICOT TB05AD call per frequency."""
    s = 2j * np.pi * np.asarray(frequency_hz, float)
    return np.array([np.asarray(sys(x)).reshape(sys.noutputs, sys.ninputs) for x in s]).transpose(1, 2, 0)


def relative_error(got, ref) -> float:
    return float(np.max(np.abs(got - ref) / np.abs(ref)))


def test_matches_direct_solves_on_a_random_mimo_system():
    # G(s) = C (sI - A)^{-1} B + D by a dense solve per point, for a well-conditioned stable system
    rng = np.random.default_rng(3)
    n, m, p = 9, 2, 3
    a = rng.standard_normal((n, n)) - 4 * np.eye(n)
    b, c, d = rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))
    s = 2j * np.pi * np.geomspace(1e-2, 1e3, 500)
    direct = np.stack([c @ np.linalg.solve(x * np.eye(n) - a, b) + d for x in s], axis=-1)
    got = frequency_response(a, b, c, d, s)
    assert got.shape == (p, m, s.size)
    # dense LU and Hessenberg elimination agree to round-off (measured ~1e-15) on this system
    assert relative_error(got, direct) < 1e-12


def test_static_gain_and_transfer_functions():
    s = 2j * np.pi * np.array([0.1, 1.0, 10.0])
    assert np.array_equal(
        frequency_response(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.5]], s),
        np.full((1, 1, 3), 2.5 + 0j),
    )
    # (s + 2)/(s^2 + 3 s + 5) in closed form
    tf = control.tf([1.0, 2.0], [1.0, 3.0, 5.0])
    f = np.array([[0.1, 1.0], [10.0, 100.0]])
    x = 2j * np.pi * f
    assert np.allclose(response(tf, f), (x + 2) / (x**2 + 3 * x + 5), rtol=1e-13)


def test_sampled_systems_are_evaluated_on_the_unit_circle():
    # (z - 0.5)/(z^2 - 1.2 z + 0.52) at z = exp(j 2 pi f dt), in closed form
    dt = 1e-3
    tf = control.tf([1.0, -0.5], [1.0, -1.2, 0.52], dt)
    f = np.geomspace(0.1, 499.0, 50)
    z = np.exp(2j * np.pi * f * dt)
    assert np.allclose(response(tf, f), (z - 0.5) / (z**2 - 1.2 * z + 0.52), rtol=1e-12)


@pytest.fixture(scope="module", params=SHIPPED, ids=[p.stem for p in SHIPPED])
def shipped(request):
    """A shipped H-infinity scenario's weights and synthesis (an arm's: its elbow joint's, the
    joint a Q designs for; the arm itself is no one-joint plant)."""
    scen = scenario.load(request.param)
    if scen.chain is not None:
        scen = scen.joint(2)
    with one_blas_thread():
        weights, syn = design.solve(scen)
    return scen, weights, syn


def one_blas_thread():
    """What `design.synthesise` runs under (threads only slow SLICOT down on these sizes)."""
    return design._blas().limit(limits=1, user_api="blas")


def test_matches_point_by_point_on_every_shipped_design(shipped):
    _, weights, syn = shipped
    num, den = control.tf(syn.q).num[0][0], control.tf(syn.q).den[0][0]
    systems = {
        **{f"w1 row {i}": w for i, w in enumerate(weights.w1)},
        "w2": weights.w2,
        **{f"robust row {i}": w for i, w in enumerate(weights.robust)},
        "H (Padé)": weights.h,
        "Q (balanced)": syn.q,
        "Q (from its coefficients)": control.ss(control.tf(num, den)),
    }
    for name, sys in systems.items():
        got = frequency_response(sys.A, sys.B, sys.C, sys.D, 2j * np.pi * GRID_HZ)
        # the bound asked of the vectorised evaluation; measured agreement is ~1e-14
        assert relative_error(got, point_by_point(sys, GRID_HZ)) < 1e-10, name


def test_closed_loop_norm_agrees_with_point_by_point(shipped):
    # The full-order controller of a near-optimal design has spurious poles near 1e10 rad/s, so
    # its closed loop's response is fixed only to about 1e-5 relative by any double-precision
    # evaluation (point by point too, both checked against 60-digit arithmetic). Its grid norm,
    # what the verification uses, agrees far more closely (measured <= 5e-7); the bound is
    # 200 times below the verification's own tolerance GAMMA_RTOL.
    _, _, syn = shipped
    with one_blas_thread():
        _, cl, _, _ = synthesis.hinfsyn(
            *(np.asarray(x) for x in (syn.plant.A, syn.plant.B, syn.plant.C, syn.plant.D))
        )
    ref = point_by_point(cl, GRID_HZ)[:, 0, :]
    pointwise_norm = float(np.max(np.linalg.norm(ref, axis=0)))
    assert synthesis._grid_norm(cl) == pytest.approx(pointwise_norm, rel=synthesis.GAMMA_RTOL / 200)


def test_hinfsyn_entry_gives_control_hinfsyn_bit_for_bit(shipped):
    # hinfsyn enters SB10AD's bisection where control.hinfsyn's start at 1e100 would arrive after
    # its halving steps: same controller, closed loop, gamma and rcond, to the last bit
    scen, _, syn = shipped
    a, b, c, d = (np.asarray(x) for x in (syn.plant.A, syn.plant.B, syn.plant.C, syn.plant.D))
    entry = synthesis.hinfsyn_entry(a, b, c, d)
    assert entry < 1e10  # the shortcut is taken: D11 = 0 for the shipped weights
    with one_blas_thread():
        k, cl, gamma, rcond = synthesis.hinfsyn(a, b, c, d)
        k0, cl0, gamma0, rcond0 = control.hinfsyn(syn.plant, 1, 1)
    assert gamma == gamma0
    for x, y in zip(
        (k.A, k.B, k.C, k.D, cl.A, cl.B, cl.C, cl.D, rcond),
        (k0.A, k0.B, k0.C, k0.D, cl0.A, cl0.B, cl0.C, cl0.D, rcond0),
        strict=True,
    ):
        assert np.array_equal(np.asarray(x), np.asarray(y))


def test_hinfsyn_entry_is_the_full_start_when_d11_is_not_zero():
    # a biproper W1 gives D11 != 0: SB10AD's lower bound is then positive and its steps are not halvings
    w1 = control.ss(control.tf([1.0, 10.0], [1.0, 1.0]))
    h = control.ss(control.tf(*control.pade(0.001, 3)) * control.tf([1], [0.0015, 1]))
    w2 = control.ss(control.tf([0.05 / 1000, 0.05], [0.05 / 3000, 1]))
    p = synthesis.generalized_plant([w1], h, w2)
    assert synthesis.hinfsyn_entry(p.A, p.B, p.C, p.D) == synthesis.HINFSYN_START
    n, m, q = p.nstates, p.ninputs, p.noutputs
    with one_blas_thread():
        gamma = synthesis.hinfsyn(p.A, p.B, p.C, p.D)[2]
        assert gamma == sb10ad(n, m, q, 1, 1, 1e100, p.A, p.B, p.C, p.D)[0]


def pointwise_frequency_response(a, b, c, d, s):
    """The evaluation the design used before vectorising: python-control, point by point."""
    sys = control.ss(a, b, c, d)
    return np.stack([np.asarray(sys(x)).reshape(sys.noutputs, sys.ninputs) for x in np.ravel(s)], axis=-1)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("path", "overrides"),
    [(p, []) for p in SHIPPED]
    + [(SCENARIOS / "dynamic_load_0.7_hinf.yaml", ["controller.torque_feedback.hinf.w2.crossover_hz=200"])],
    ids=[p.stem for p in SHIPPED] + ["load-w2-200Hz"],
)
def test_designs_equal_those_of_point_by_point_evaluation(path, overrides, monkeypatch):
    # the same design with every response evaluated point by point and SB10AD started at 1e100
    scen = scenario.load(path, overrides)
    if scen.chain is not None:
        scen = scen.joint(2)
    fast = design.synthesise(scen)
    monkeypatch.setattr(frequency, "frequency_response", pointwise_frequency_response)
    monkeypatch.setattr(synthesis, "frequency_response", pointwise_frequency_response)
    monkeypatch.setattr(
        synthesis, "hinfsyn", lambda a, b, c, d: control.hinfsyn(control.ss(a, b, c, d), 1, 1)
    )
    slow = design.synthesise(scen)
    # the bound asked of the vectorised design (identical gamma and Q to 1e-9); measured: equal
    assert fast.gamma == pytest.approx(slow.gamma, rel=1e-9)
    for got, ref in ((fast.q_num, slow.q_num), (fast.q_den, slow.q_den)):
        assert len(got) == len(ref)
        assert np.allclose(got, ref, rtol=1e-9, atol=0)
