"""Hostile user laws through the Python API: every one ends in a verdict or a one-line error
naming the law, never a raw exception from jtfsim's internals, and a law failing in one lane
of `simulate_many` costs that lane only."""

import threading

import numpy as np
import pytest
from numpy.testing import assert_array_equal

import jtfsim
from jtfsim.errors import JtfsimError
from jtfsim.sim.result import CaseFailure, RunResult

KP = 200.0


def _p_unity(duration_s=0.2, **values):
    s = jtfsim.load_scenario("dynamic_load_0.7_unity")
    return s.with_values({"duration_s": duration_s, "controller.pid": {"kp": KP, "ki": 0, "kd": 0}, **values})


class Constant:
    """A law that commands one value (whatever it is) at every tick."""

    def __init__(self, value):
        self.value = value

    def update(self, m):
        return self.value


class Proportional:
    def update(self, m):
        return KP * (m.r - m.theta) + m.tau_s


@pytest.mark.parametrize("value", [np.inf, -np.inf, 1e300, -1e300, 10**400, np.array([np.inf])])
def test_an_infinite_or_unrepresentable_command_is_non_finite_not_clipped(value):
    r = jtfsim.simulate(_p_unity(), law=Constant(value))
    # the first command already overflowed: nothing the law never asked for is logged
    assert r.metrics.verdict == "non_finite"
    assert r.metrics.divergence.startswith("non-finite command")
    assert r["u"].size == 0
    many = jtfsim.simulate_many([_p_unity()], law=Constant(value))
    assert many[0].metrics.verdict == "non_finite"


def test_a_large_but_representable_command_is_still_saturation():
    # 1e150 N m squares to 1e300, still a float: a (very) high-gain law saturates, it did not overflow
    r = jtfsim.simulate(_p_unity(), law=Constant(1e150))
    assert r.metrics.verdict != "non_finite"
    assert np.all(r["u"] == r.scenario.actuator.torque_limit)


class Generator:
    def update(self, m):
        yield 1.0


class Locked(Proportional):
    def __init__(self):
        self.lock = threading.Lock()


class HoldsAModule(Proportional):
    def __init__(self):
        self.module = np


class OpenFile(Proportional):
    def __init__(self, path):
        self.file = open(path, "w")  # noqa: SIM115 - the hostile law keeps it open


class CopyRaises(Proportional):
    def __deepcopy__(self, memo):
        raise RuntimeError("not today")


class CopyNone(Proportional):
    def __deepcopy__(self, memo):
        return None


class ResetFive(Proportional):
    reset = 5


class RealisationString(Proportional):
    realisation = "abc"


class ResetRaises(Proportional):
    def reset(self):
        raise KeyError("state")


HOSTILE_RETURNS = ["abc", "1.5", 1 + 1j, {}, object(), None, True, [1.0, 2.0], np.array(["x"]), b"1"]


@pytest.mark.parametrize("value", HOSTILE_RETURNS, ids=lambda v: type(v).__name__)
def test_a_command_that_is_not_a_torque_is_one_line_naming_the_law(value):
    with pytest.raises(JtfsimError, match=r"^law Constant: update\(m\) return") as err:
        jtfsim.simulate(_p_unity(), law=Constant(value))
    assert "\n" not in str(err.value)


def _hostile_objects(tmp_path):
    return {
        "Generator": (Generator(), "not a torque"),
        "Locked": (Locked(), "cannot be deep-copied"),
        "HoldsAModule": (HoldsAModule(), "cannot be deep-copied"),
        "OpenFile": (OpenFile(tmp_path / "f.txt"), "cannot be deep-copied"),
        "CopyRaises": (CopyRaises(), "cannot be deep-copied"),
        "CopyNone": (CopyNone(), "deepcopy returned NoneType"),
        "ResetFive": (ResetFive(), "reset is int, not a method"),
        "RealisationString": (RealisationString(), "realisation is str, not a method"),
        "ResetRaises": (ResetRaises(), r"reset\(\) raised KeyError"),
        "Proportional": (Proportional, "is a class; pass an instance of it, Proportional()"),
    }


@pytest.mark.parametrize(
    "name",
    ["Generator", "Locked", "HoldsAModule", "OpenFile", "CopyRaises", "CopyNone", "ResetFive",
     "RealisationString", "ResetRaises", "Proportional"],
)
def test_hostile_law_objects_are_refused_in_one_line_naming_the_law(name, tmp_path):
    law, rule = _hostile_objects(tmp_path)[name]
    for call in (lambda: jtfsim.simulate(_p_unity(), law=law), lambda: jtfsim.simulate_many([_p_unity()], law=law)):
        with pytest.raises(JtfsimError, match=rule) as err:
            call()
        assert name in str(err.value) and "\n" not in str(err.value)


class FailsBeyond(Proportional):
    """Raises once the reference passes a level: only the lanes driven that far fail."""

    def update(self, m):
        if m.r[0] > 0.15:
            raise ZeroDivisionError("reference beyond my table")
        return super().update(m)


def test_a_law_raising_in_one_lane_costs_that_lane_only():
    base = jtfsim.load_scenario({"duration_s": 0.1, "controller": {"torque_feedback": "unity"}})
    # the reference a sin(2 pi 2 t) passes 0.15 rad only for a = 0.2: first at tick 68, where
    # sin(4 pi 0.068) = 0.76 (tick 67: 0.74)
    assert 0.2 * np.sin(4 * np.pi * 0.067) < 0.15 < 0.2 * np.sin(4 * np.pi * 0.068)
    cases = [base.with_values({"reference": {"type": "sine", "amplitude": a, "frequency_hz": 2.0}}) for a in (0.1, 0.2, 0.05, 0.12)]
    out = jtfsim.simulate_many(cases, law=FailsBeyond(), errors="return")
    failure = out[1]
    assert isinstance(failure, CaseFailure)
    assert failure.error.startswith("law FailsBeyond: update(m) raised ZeroDivisionError at t = 0.068 s")
    assert "\n" not in failure.error and failure.scenario == cases[1]
    for i in (0, 2, 3):  # the good lanes finish
        assert isinstance(out[i], RunResult) and out[i].metrics.final_time_s == pytest.approx(0.1)
    alone = jtfsim.simulate(cases[3], law=FailsBeyond())  # exactly as alone (every lane: tests/test_laws.py)
    for channel in ("theta", "u", "tau_s"):
        assert_array_equal(out[3][channel], alone[channel])
    with pytest.raises(JtfsimError, match="law FailsBeyond: update"):
        jtfsim.simulate_many(cases, law=FailsBeyond())
