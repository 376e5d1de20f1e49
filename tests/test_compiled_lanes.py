"""The compiled vector controller (numba) against its numpy path and the scalar controller, bit for bit."""

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from jtfsim.controller import compiled_lanes
from jtfsim.controller.filters import DiscreteFilter
from jtfsim.controller.joint import JointController, VectorController
from jtfsim.controller.pid import PidGains

pytest.importorskip("numba")


def lanes(monkeypatch, python: bool, gains, filters, limits):
    monkeypatch.setenv("JTFSIM_PYTHON_LAWS", "1" if python else "0")
    controller = VectorController(gains, filters, limits)
    assert (controller._kernel is None) == python
    return controller


def test_the_kernel_equals_the_numpy_lanes_and_the_scalar_controller(monkeypatch):
    # lanes with constant Q (none, unity, a gain), first- to fourth-order Q cascades of different
    # lengths (padded), limits hit from both sides (anti-windup), a preset lane and a NaN input
    rng = np.random.default_rng(11)
    dt = 1e-3
    n = 12
    gains = [PidGains(kp=float(rng.uniform(50, 400)), ki=float(rng.uniform(0, 200)), kd=float(rng.uniform(0, 5)),
                      derivative_filter_hz=100.0, dt=dt, p_weight=float(rng.uniform(0.5, 1)), d_weight=float(rng.uniform(0, 1)))
             for _ in range(n)]
    low_pass = DiscreteFilter((0.2, 0.2), (1.0, -0.6), dt)
    second = DiscreteFilter((0.05, 0.1, 0.05), (1.0, -1.3, 0.5), dt)
    fourth = DiscreteFilter(tuple(np.convolve([0.05, 0.1, 0.05], [0.3, 0.1, 0.02])), tuple(np.convolve([1.0, -1.3, 0.5], [1.0, -0.4, 0.1])), dt)
    choices = [DiscreteFilter((0.0,), (1.0,), dt), DiscreteFilter((1.0,), (1.0,), dt), DiscreteFilter((0.7,), (1.0,), dt),
               low_pass, second, fourth]
    filters = [choices[i % len(choices)] for i in range(n)]
    limits = [float(rng.uniform(5, 40)) for _ in range(n)]
    # a lane whose command is its sensor torque (no PID, unity Q): exactly on its limit at times
    gains[-1] = PidGains(kp=0.0, ki=0.0, kd=0.0, derivative_filter_hz=100.0, dt=dt)
    filters[-1] = DiscreteFilter((1.0,), (1.0,), dt)
    compiled, numpy_lanes = (lanes(monkeypatch, python, gains, filters, limits) for python in (False, True))
    scalars = [JointController(g, f, lim) for g, f, lim in zip(gains, filters, limits, strict=True)]
    for c in (compiled, numpy_lanes):
        c.preset(3, 0.1, 0.05, 0.4, -0.2)
    scalars[3].preset(0.1, 0.05, 0.4, -0.2)
    saturated = exactly_on_limit = 0
    for k in range(400):
        r = np.full(n, 0.3 * np.sin(0.02 * k))
        theta = rng.normal(0, 0.2, n)
        tau = rng.normal(0, 30, n)
        if k == 200:
            tau[5] = np.nan
        if k % 3 == 0:
            tau[-1] = limits[-1] * (-1) ** k  # u == +-limit: on the limit, the output unclipped
        u = compiled.update(r, theta, tau)
        assert_array_equal(u, numpy_lanes.update(r, theta, tau))
        assert_array_equal(compiled.at_limit, numpy_lanes.at_limit)
        assert_array_equal(compiled.integral, numpy_lanes.integral)
        if k < 200:  # the scalar controller on every lane until the NaN
            assert_array_equal(u, [s.update(*x) for s, x in zip(scalars, zip(r, theta, tau, strict=True), strict=True)])
        saturated += int(compiled.at_limit.sum())
        exactly_on_limit += int(compiled.at_limit[-1] and abs(u[-1]) == limits[-1])
    assert np.isnan(compiled.update(r, theta, tau)[5])
    assert 0 < saturated < 400 * n  # the limits were hit, not always
    assert exactly_on_limit > 0


def test_forcing_the_numpy_path(monkeypatch):
    monkeypatch.setenv("JTFSIM_PYTHON_LAWS", "1")
    assert compiled_lanes.kernel() is None
    monkeypatch.setenv("JTFSIM_PYTHON_LAWS", "0")
    assert compiled_lanes.kernel() is not None
