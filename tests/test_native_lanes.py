"""The lockstep engine's compiled lane periods and effect channels (numba) against the serial engine, bit for bit.

With per-step plant effects, each lockstep lane's control period runs in one native call (its
effect torques and mj_step on the lane's own model) and its logged channels in one kernel per
tick; the serial engine is the reference, compared through the bytes of every column (signed
zeros included) and the metrics.
"""

from types import SimpleNamespace

import numpy as np
import pytest
from conftest import SCENARIOS

from jtfsim import assembly, scenario
from jtfsim.plant.rotor_effects import CoggingEffect, FrictionEffect, RippleEffect
from jtfsim.sim import compiled_effects, lockstep, single
from jtfsim.sim.effect_steps import channel_values

pytest.importorskip("numba")

FRICTION = {"type": "friction", "coulomb": 1.0, "static": 1.5, "stribeck_velocity": 0.05}


def same_bits(a, b, name):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape and a.tobytes() == b.tobytes(), name


def test_the_channel_kernel_logs_each_effects_own_value_bit_for_bit():
    # friction at rest logs -0.0 (-F_s * 0.0) and ripple at tau_a = 0 a signed zero: a summed
    # 0.0 + x would turn them into +0.0, which the bytes show
    friction = FrictionEffect(SimpleNamespace(coulomb=1.0, static=1.5, stribeck_velocity=0.05, regularisation_velocity=0.001))
    ripple = RippleEffect(SimpleNamespace(harmonics=[SimpleNamespace(periods_per_rev=32, fraction=0.01, phase_rad=0.0)]))
    cogging = CoggingEffect(SimpleNamespace(harmonics=[
        SimpleNamespace(periods_per_rev=n, amplitude=a, phase_rad=p) for n, a, p in ((8, 0.5, 0.0), (24, 0.1, 1.0))
    ]))
    rng = np.random.default_rng(3)
    n = 4000
    theta, omega, tau_a = rng.uniform(-20, 20, n), rng.normal(0, 0.05, n), rng.normal(0, 30, n)
    omega[::7], tau_a[::5] = 0.0, 0.0
    per_lane = [[cogging, ripple, friction]] * n
    outputs = [np.zeros(n) for _ in range(3)]
    compiled_effects.log_kernel(per_lane)(theta, omega, tau_a, outputs)
    expected = np.array([channel_values(e, th, om, ta) for e, th, om, ta in zip(per_lane, theta, omega, tau_a, strict=True)])
    assert np.signbit(expected[:, 2]).any() and np.signbit(expected[:, 1]).any() and (expected[:, 1:] == 0).any()
    for c in range(3):
        same_bits(outputs[c], expected[:, c], c)


def _bytes_equal(alone, together):
    assert together.timeseries.keys() == alone.timeseries.keys()
    for name, column in alone.timeseries.items():
        same_bits(together.timeseries[name], column, name)
    assert together.metrics == alone.metrics


def _count_native_calls(monkeypatch):
    calls = []
    call = compiled_effects.LanePeriods.__call__

    def counted(self, ids, steps):
        calls.append(ids.size)
        return call(self, ids, steps)

    monkeypatch.setattr(compiled_effects.LanePeriods, "__call__", counted)
    return calls


def test_a_chain_with_friction_and_a_pick_up_equals_its_single_runs(monkeypatch):
    # two lanes of a two-link chain, friction on both joints' rotors, one picking its payload up
    # mid-run (its own model edited), one ending early on the error bound
    base = scenario.load(SCENARIOS / "arm2_vertical_unity.yaml", ["duration_s=0.3"])
    cases = [
        base.with_values({"plant.effects": [FRICTION], "mechanism.payload.pick_up_s": 0.1, "mechanism.payload.mass": 1.5}),
        base.with_values({"plant.effects": [FRICTION], "stability.max_error_rad": 1e-3}),
    ]
    compiled = [assembly.assemble(s) for s in cases]
    calls = _count_native_calls(monkeypatch)
    together = lockstep.run_batch(compiled, nthread=1)
    assert calls and max(calls) == 2  # the lanes ran natively
    alone = [single.run(c) for c in compiled]
    assert alone[1].metrics.final_time_s < 0.3 < alone[0].metrics.final_time_s + 1e-9
    for a, t in zip(alone, together, strict=True):
        _bytes_equal(a, t)
    assert not np.array_equal(alone[0].timeseries["u_2"], single.run(assembly.assemble(cases[0].with_values(
        {"mechanism.payload.pick_up_s": None, "mechanism.payload.mass": 0.0}))).timeseries["u_2"])


def test_a_diverging_lane_reports_mujocos_warning_in_both_engines(monkeypatch):
    # a 1e12 N m step on the link (past validation, as in tests/test_numerical.py): MuJoCo flags
    # the acceleration, counted in the lane's own MjData
    base = scenario.load(SCENARIOS / "ripple_unity.yaml", ["duration_s=0.2"])
    huge = base.model_copy(update={"disturbance": base.disturbance.model_copy(update={"amplitude": 1e12, "time_s": 0.05})})
    compiled = [assembly.assemble(s) for s in (base, huge)]
    calls = _count_native_calls(monkeypatch)
    together = lockstep.run_batch(compiled, nthread=1)
    assert calls
    alone = [single.run(c) for c in compiled]
    assert "MuJoCo:" in alone[1].metrics.divergence and alone[1].metrics.verdict == "non_finite"
    for a, t in zip(alone, together, strict=True):
        _bytes_equal(a, t)
