"""The slowest mode identified from a log (jtfsim.sim.modes) and the verdict it gives: against
closed-form processes whose poles are known, and against the sampled linear loop of stable and
unstable variants of the joint and the arm (tests/verdict_cases.py)."""

import dataclasses
import math

import numpy as np
import pytest
from scipy import signal
from verdict_cases import CASES, linear_slowest, scenario

import jtfsim
from jtfsim import scenario as scenarios
from jtfsim.sim import modes
from jtfsim.sim.monitor import Ending, Monitor

RATE = 1000.0
WITHIN = 0.20  # the identified slowest decay against the linear slowest pole


def _mode(growth_per_s: float, frequency_hz: float, seconds: float, seed: int) -> np.ndarray:
    """White noise through the resonator with poles exp((growth +- j 2 pi f) / RATE): an AR(2)."""
    z = np.exp((growth_per_s + 2j * math.pi * frequency_hz) / RATE)
    rng = np.random.default_rng(seed)
    return signal.lfilter([1.0], [1.0, -2 * z.real, abs(z) ** 2], rng.standard_normal(round(seconds * RATE)))


def _forcing(t: np.ndarray, scale: float) -> np.ndarray:
    """A 0.5 Hz sine and its odd harmonics (the reference and gravity's distortion of it)."""
    return scale * sum(np.sin(2 * math.pi * 0.5 * k * t + k) / k**2 for k in (1, 3, 5, 7))


def _log(free: np.ndarray, forced: np.ndarray) -> dict:
    """A run's channels whose tracking error is `free` + `forced` (the sensor torque 50 x as much)."""
    t = np.arange(free.size) / RATE
    zero = np.zeros_like(t)
    error = free + forced
    return {"t": t, "reference": zero, "theta": -error, "tau_s": 50 * error, "u": zero, "tau_d": zero}


NOISY = Monitor.for_scenario(
    scenarios.from_dict({"disturbance": {"type": "noise", "rms": 1.0, "bandwidth_hz": 100}})
)
QUIET = Monitor.for_scenario(scenarios.from_dict({}))


def _metrics(monitor: Monitor, ts: dict):
    return monitor.metrics(ts, Ending("", ts["t"].size))


def _statistical_bound(growth: float, seconds: float) -> float:
    """2.5 standard deviations of the best a record of `seconds` can do: the Cramer-Rao scale
    sqrt(2 |growth| / T) of a first-order process's decay rate (the stretch after the fade-in
    and the settling second)."""
    return 2.5 * math.sqrt(2 * abs(growth) / (seconds - 2.0))


def _noise_driven(growth: float, frequency: float, seed: int):
    # the forcing is 30 x the noise-driven part: left in, its poles sit on the unit circle
    free = _mode(growth, frequency, 12.0, seed)
    t = np.arange(free.size) / RATE
    return _metrics(NOISY, _log(free, _forcing(t, 30 * free.std())))


@pytest.mark.parametrize(("growth", "frequency"), [(-6.0, 15.0), (-6.0, 0.8), (-2.0, 12.0)])
def test_a_noise_driven_decay_is_found_under_a_periodic_forcing(growth, frequency):
    m = _noise_driven(growth, frequency, seed=4)
    slowest = m.slowest_mode
    assert m.verdict == "stable"
    assert slowest.method == "stochastic"
    assert abs(slowest.growth_rate_per_s - growth) <= _statistical_bound(growth, 12.0)
    assert slowest.frequency_hz == pytest.approx(frequency, abs=1.0)


def test_a_slow_mode_under_a_loud_fast_one_and_white_noise():
    # as on the joint: a 300 Hz mode and white sensor noise carry most of the variance, and an
    # AR model of the full band alone misses the slow mode's decay (-7.8 /s on average here);
    # over six seeds the mean's standard deviation is about 0.4 /s, so 20 % is three of them
    found = []
    for seed in range(6):
        slow = _mode(-6.0, 15.0, 12.0, seed)
        fast = _mode(-40.0, 300.0, 12.0, seed + 100)
        white = np.random.default_rng(seed + 200).standard_normal(slow.size)
        free = slow / slow.std() + 3 * fast / fast.std() + white
        t = np.arange(free.size) / RATE
        found.append(_metrics(NOISY, _log(free, _forcing(t, 30 * free.std()))).slowest_mode.growth_rate_per_s)
    assert np.mean(found) == pytest.approx(-6.0, rel=WITHIN)


@pytest.mark.slow  # 40 identifications (about 5 s)
@pytest.mark.parametrize(("growth", "frequency"), [(-6.0, 15.0), (-2.0, 12.0)])
def test_the_interval_covers_the_pole_over_seeds(growth, frequency):
    # measured: 17 and 19 of 20 intervals hold the pole, 15 and 14 estimates within 20 %
    found = [_noise_driven(growth, frequency, seed).slowest_mode for seed in range(20)]
    assert sum(s.low_per_s < growth < s.high_per_s for s in found) >= 16
    assert sum(abs(s.growth_rate_per_s / growth - 1) <= WITHIN for s in found) >= 13
    assert all(s.high_per_s < 0 for s in found)


def _ar1(growth_per_s: float, seconds: float, seed: int) -> np.ndarray:
    """White noise through the real pole exp(growth / RATE): an AR(1)."""
    rng = np.random.default_rng(seed)
    return signal.lfilter([1.0], [1.0, -math.exp(growth_per_s / RATE)], rng.standard_normal(round(seconds * RATE)))


def test_an_integrators_mode_is_found_in_the_laws_integral():
    # as a PID loop's integrator mode: the integral of the error is a real mode at -6 /s with a
    # 5 Hz mode at -20 /s a fifth of it, so the error (its rate) shows the slow mode 1/|s| weaker,
    # below the 5 Hz one (measured: the channels alone give -22 to -6556 /s over these seeds). With the law's integral, measured over 8 seeds: mean
    # -6.86 /s (its standard deviation about 0.7 /s), 7 of 8 intervals hold the pole
    integrating = dataclasses.replace(NOISY, integrates_error=True)
    found, alone = [], []
    for seed in range(8):
        x = _ar1(-6.0, 12.0, seed)
        fast = _mode(-20.0, 5.0, 12.0, seed + 50)
        x = x / x.std() + 0.2 * fast / fast.std()
        error = np.diff(x, prepend=x[0]) * RATE
        t = np.arange(error.size) / RATE
        ts = _log(error, _forcing(t, 30 * error.std()))
        found.append(_metrics(integrating, ts).slowest_mode)
        alone.append(_metrics(NOISY, ts).slowest_mode)
    assert np.mean([s.growth_rate_per_s for s in found]) == pytest.approx(-6.0, rel=WITHIN)
    assert sum(s.low_per_s < -6.0 < s.high_per_s for s in found) >= 6
    assert all(s.high_per_s < 0 for s in found)
    assert sum(s.growth_rate_per_s < -12.0 for s in alone) >= 5  # what the integral is for


def test_a_noise_driven_growth_is_unstable():
    free = _mode(0.5, 13.0, 12.0, seed=5)
    m = _metrics(NOISY, _log(free, 0 * free))
    assert m.verdict == "unstable" and m.slowest_mode.low_per_s > 0
    assert abs(m.slowest_mode.growth_rate_per_s - 0.5) <= _statistical_bound(0.5, 12.0)


def test_a_slow_decay_near_the_boundary_is_still_stable():
    # -1 /s over 12 s: the interval is about +-0.7 /s wide (sqrt(2 |growth| / T) is its scale),
    # so it lies below zero, and a three times wider one would not
    free = _mode(-1.0, 13.0, 12.0, seed=6)
    m = _metrics(NOISY, _log(free, 0 * free))
    assert m.verdict == "stable", m.stability_note
    assert m.slowest_mode.high_per_s < 0 < m.slowest_mode.high_per_s + 2 * (m.slowest_mode.high_per_s - m.slowest_mode.low_per_s)


def _free_response(growth: float, frequency: float, seconds: float) -> np.ndarray:
    t = np.arange(round(seconds * RATE)) / RATE
    start = 1.0  # the free response of a transient that began before the log's stretch
    return 1e-3 * np.exp(growth * (t - start)) * np.sin(2 * math.pi * frequency * t)


@pytest.mark.parametrize(("growth", "frequency"), [(-6.0, 15.6), (-6.8, 0.14), (-0.5, 13.8)])
def test_a_deterministic_free_response_gives_its_decay(growth, frequency):
    free = _free_response(growth, frequency, 10.0)
    t = np.arange(free.size) / RATE
    m = _metrics(QUIET, _log(free, _forcing(t, 0.3)))  # the forcing 300 x the free response's start
    assert m.verdict == "stable"
    assert m.slowest_mode.method == "transient"
    assert m.slowest_mode.growth_rate_per_s == pytest.approx(growth, rel=0.01)  # the exponential is exact


def test_a_deterministic_growth_is_unstable():
    free = _free_response(0.3, 13.3, 10.0)
    t = np.arange(free.size) / RATE
    m = _metrics(QUIET, _log(free, _forcing(t, 0.3)))
    assert m.verdict == "unstable"
    assert m.slowest_mode.growth_rate_per_s == pytest.approx(0.3, rel=0.01)


def test_a_log_that_cannot_tell_is_undetermined_and_says_why():
    # a mode decaying at -0.05 /s over 4 s: its interval holds zero
    free = _mode(-0.05, 13.0, 4.0, seed=7)
    m = _metrics(NOISY, _log(free, 0 * free))
    assert m.verdict == "undetermined" and m.stable is None
    assert "holds zero" in m.stability_note


def test_the_common_period_is_whole_ticks_or_none():
    assert modes.common_period((0.5,), 1000.0) == 2000
    assert modes.common_period((0.5, 2.0), 1000.0) == 2000
    assert modes.common_period((1.5,), 1000.0) == 2000  # three cycles of 666.7 ticks
    assert modes.common_period((math.pi,), 1000.0) is None  # no whole number of ticks
    assert modes.common_period((), 1000.0) == round(modes.CONSTANT_LAG_S * 1000.0)


# the sampled-linear-loop cases: cheap ones in the default run, the rest with --runslow
DEFAULT_CASES = ["unity 1.1, sine (just past it)"]
# where only the interval is asked to hold the pole: a decay this close to zero from 11 s of
# noise (the interval's half-width, about 0.4 /s, is more than 20 % of the pole)
INTERVAL_ONLY = {"unity 1.0, noise (near the boundary)"}
# where only the verdict is compared: the arm with its elbow swinging, whose loop changes with
# the configuration (the linear loop is the start's; measured -5.6 to -9.4 /s against -6.8,
# depending on the H-inf design's last digits)
VERDICT_ONLY = {"arm horizontal hinf, elbow swinging"}


def _check_case(name: str) -> None:
    s = scenario(name)
    growth, frequency = linear_slowest(s)
    m = jtfsim.simulate(s).metrics
    assert m.verdict == ("stable" if growth < 0 else "unstable"), (name, growth, m.stability_note)
    if growth >= 0:
        return
    slowest = m.slowest_mode
    assert slowest.high_per_s < 0
    if name in VERDICT_ONLY:
        return
    if name in INTERVAL_ONLY:
        assert slowest.low_per_s < growth < slowest.high_per_s
        return
    assert slowest.growth_rate_per_s == pytest.approx(growth, rel=WITHIN), (name, frequency, slowest)


@pytest.mark.parametrize("name", DEFAULT_CASES)
def test_the_verdict_matches_the_sampled_linear_loop(name):
    _check_case(name)


@pytest.mark.slow  # 18 runs of 10-12 s and their linear loops (about 50 s)
@pytest.mark.parametrize("name", [n for n in CASES if n not in DEFAULT_CASES])
def test_the_verdict_matches_the_sampled_linear_loop_on_every_variant(name):
    _check_case(name)


def test_both_engines_identify_the_same_slowest_mode():
    runs = [scenario("unity 0.7, noise").with_values({"duration_s": 4.0, "seed": seed}) for seed in (1, 2)]
    together = jtfsim.simulate_many(runs)  # the lockstep engine
    alone = jtfsim.simulate(runs[0]).metrics
    assert alone.slowest_mode is not None and alone.slowest_mode.method == "stochastic"
    assert together[0].metrics == alone


@pytest.mark.slow  # two 12 s runs and a lockstep pair (about 6 s)
def test_both_engines_agree_where_the_laws_integral_decides():
    runs = [scenario("hinf 1.9, noise").with_values({"seed": seed}) for seed in (0, 1)]
    together = jtfsim.simulate_many(runs)
    alone = jtfsim.simulate(runs[0]).metrics
    assert alone.slowest_mode.method == "stochastic integral"
    assert together[0].metrics == alone


def test_only_the_built_in_laws_integral_is_used():
    # the verdict may use what the controller holds: a built-in PID's integral (ki > 0), not one
    # a law without an integrator never forms (it would be a random walk), nor a user's law's
    from jtfsim import assembly
    from jtfsim.sim.per_joint import integrates_error

    def integrates(values, law=None):
        setup = assembly.assemble(scenarios.from_dict(values))
        setup = setup.with_law(law) if law is not None else setup
        return integrates_error(setup, setup.joints[0])

    class Hold:
        def update(self, m):
            return 0.0

    assert integrates({})
    assert not integrates({"controller": {"pid": {"kp": 200.0, "ki": 0.0, "kd": 0.0}}})
    assert not integrates({"controller": {"law": "impedance", "impedance": {"stiffness": 2000.0, "damping": 5.0}}})
    assert not integrates({}, Hold())


def test_a_log_that_never_moves_has_no_free_mode_and_says_so():
    # a still run (a robot without gravity, holding its start): every channel exactly zero
    still = [np.zeros(20_000)] * 3
    assert modes.transient(still, 10_000.0) == "the free response is zero: nothing to measure"


def test_a_light_growing_mode_under_a_large_slow_one_is_found():
    # as a Kalman law's loop pressed into a 1.51e6 N m/rad wall: a 0.5 Hz mode decaying at -0.93 /s
    # carries nearly all of the free response, a 267 Hz one growing at +0.24 /s 3e-4 of it, and
    # faster decaying ones less (its singular values lie below the largest drop, the others'
    # continue below it); every mode above round-off is fitted for it
    t = np.arange(round(4.0 * RATE)) / RATE

    def mode(amplitude, growth, frequency, phase):
        return amplitude * np.exp(growth * t) * np.sin(2 * math.pi * frequency * t + phase)

    free = (mode(1e-3, -0.93, 0.5, 1.0) + mode(3e-7, 0.24, 267.0, 0.0) + mode(3e-8, -10.0, 35.0, 0.3)
            + mode(3e-9, -20.0, 120.0, 0.7) + mode(3e-10, -30.0, 400.0, 0.2))
    m = _metrics(QUIET, _log(free, 0 * free))
    assert m.verdict == "unstable", m.stability_note
    assert m.slowest_mode.frequency_hz == pytest.approx(267.0, abs=0.1)
    assert m.slowest_mode.growth_rate_per_s == pytest.approx(0.24, rel=0.01)  # the exponentials are exact


@pytest.mark.parametrize(("amplitude", "ramp_s", "decay_per_s"), [(2e-6, 3.5, 3.0), (1e-6, 3.0, 10.0)])
def test_a_light_burst_whose_halves_disagree_does_not_displace_the_slowest_mode(amplitude, ramp_s, decay_per_s):
    # a 0.5 Hz mode decaying at -0.93 /s and a light 267 Hz burst, its amplitude ramped up over
    # `ramp_s` then decaying at `decay_per_s` > 0.93 (no exponential: each half of the span fits it
    # another growth). The slowest component is the 0.5 Hz mode, in closed form; the burst's fitted
    # growth is taken only where its halves agree it grows. Measured: 0.5 Hz to 2e-7, -0.93 to 2e-4 /s
    t = np.arange(round(4.0 * RATE)) / RATE
    envelope = np.where(t < ramp_s, t / ramp_s, np.exp(-decay_per_s * (t - ramp_s)))
    free = 1e-3 * np.exp(-0.93 * t) * np.sin(2 * math.pi * 0.5 * t + 1.0) + amplitude * envelope * np.sin(2 * math.pi * 267.0 * t)
    found = modes.transient([free], RATE)
    assert found.frequency_hz == pytest.approx(0.5, abs=1e-3), found
    assert found.low_per_s >= -0.931 and found.high_per_s <= -0.929, found


def test_a_multisine_is_a_periodic_forcing_of_its_period():
    # a 0.75 s multisine (lines 1.33-50 Hz) 30 x a 13 Hz mode decaying at -3 /s, no noise: its period
    # removes the forcing exactly (a 1 s lag would leave every line in), so the decay is exact
    from jtfsim.scenario.multisine import multisine

    spec = {"type": "multisine", "rms": 1e-3, "f_min_hz": 1.0, "f_max_hz": 50.0, "period_s": 0.75}
    monitor = Monitor.for_scenario(scenarios.from_dict({"reference": spec}))
    t = np.arange(round(6.0 * RATE)) / RATE
    x = 1e-3 * np.exp(-3.0 * t) * np.sin(2 * math.pi * 13.0 * t) + 30 * multisine(t, 1e-3, 1.0, 50.0, 0.75)
    zero = np.zeros_like(t)
    m = monitor.metrics({"t": t, "reference": zero, "theta": -x, "tau_s": 50 * x, "u": zero, "tau_d": zero}, Ending("", t.size))
    assert m.verdict == "stable", m.stability_note
    assert m.slowest_mode.growth_rate_per_s == pytest.approx(-3.0, rel=0.01)
