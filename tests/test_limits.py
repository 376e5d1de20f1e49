"""The size limits: estimates that do not under-estimate, refusals that name the limit, and the override."""

import tracemalloc

import pytest

from jtfsim import assembly, limits, scenario
from jtfsim.errors import JtfsimError
from jtfsim.sim import lockstep, single

# every per-tick array a run can make: disturbance noise, sensor noise, encoder quantisation
BUSY = {
    "duration_s": 4.0,
    "disturbance": {"type": "noise"},
    "controller": {"sensor_noise_rms": 0.1, "encoder_resolution_rad": 1e-6},
}


def peak_bytes(fn) -> int:
    """Peak traced allocation while fn runs (numpy's buffers included)."""
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_the_run_estimate_covers_a_single_run():
    s = scenario.from_dict(BUSY)
    compiled = assembly.assemble(s)
    measured = peak_bytes(lambda: single.run(compiled))
    # the estimate must not be below what a run takes (it may be above, by the margin in limits.py)
    assert measured <= limits.run_bytes(s), (measured, limits.run_bytes(s))


def test_the_run_estimate_covers_a_run_with_logged_effects():
    # the current loop logs tau_delivered at every tick beside the run's channels
    s = scenario.from_dict({**BUSY, "actuator": {"unmodelled": {"bandwidth_hz": 500.0, "damping": 0.7}}})
    # the process's first current loop imports its compiled kernel (14 MB once, measured): not the run's
    single.run(assembly.assemble(s.with_values({"duration_s": 0.01})))
    compiled = assembly.assemble(s)
    measured = peak_bytes(lambda: single.run(compiled))
    assert measured <= limits.run_bytes(s), (measured, limits.run_bytes(s))
    assert limits.run_bytes(s) > limits.run_bytes(scenario.from_dict(BUSY))


def test_the_lane_estimate_covers_a_lockstep_batch():
    lanes = 8
    setups = [assembly.assemble(scenario.from_dict({**BUSY, "seed": i})) for i in range(lanes)]
    measured = peak_bytes(lambda: lockstep.run_batch(setups, nthread=1, keep_timeseries=False))
    assert measured <= limits.run_bytes(setups[0].scenario, lanes=lanes), measured


def test_refusals_name_the_field_and_the_override():
    long_run = scenario.from_dict({"duration_s": 1e9})
    with pytest.raises(JtfsimError, match=r"^duration_s: .* estimated .* the limit is .*--allow-large"):
        limits.check_scenario(long_run)
    limits.check_scenario(long_run, limits.Limits.of(allow_large=True))
    order = scenario.from_dict({"controller": {"torque_feedback": {"hinf": {"order": 41}}}})
    with pytest.raises(JtfsimError, match=r"hinf.order: 41 is above the limit 40"):
        limits.check_scenario(order)
    with pytest.raises(JtfsimError, match=r"sweep: 2e\+04 cases; the limit is 20000"):
        limits.check_cases(20_001)
    limits.check_cases(10**9, limits.Limits.of(allow_large=True))
    with pytest.raises(JtfsimError, match=r"--grid-points 2001"):
        limits.check_grid_points(2001)


def test_lockstep_batches_shrink_to_stay_within_the_run_limit():
    six_s = scenario.from_dict({"duration_s": 6.0})
    long = scenario.from_dict({"duration_s": 600.0})  # three lanes of it fit in the limit
    assert limits.lanes_within([six_s], limits.DEFAULT, 128) == 128
    fit = limits.lanes_within([six_s, long], limits.DEFAULT, 128)
    assert 1 <= fit < 128 and fit * limits.run_bytes(long, lanes=1) <= limits.DEFAULT.run_bytes
    assert limits.lanes_within([long], limits.Limits.of(allow_large=True), 128) == 128


def test_the_run_limits_length_in_the_docs_is_the_estimates():
    # docs/usage.md: "2 GiB (about N min at 1 kHz)" and "reaches 2 GiB at M min": the estimate's own
    # crossing, from the per-tick cost the docs state (log and the verdict's fit, 9 channels)
    import re

    from conftest import ROOT

    text = (ROOT / "docs" / "usage.md").read_text()
    about = float(re.search(r"2 GiB \(about (\d+(?:\.\d+)?) min at 1 kHz\)", text).group(1))
    exact = float(re.search(r"reaches 2 GiB at (\d+\.\d+) min of a 1 kHz run", text).group(1))
    per_tick = 9 * limits.BYTES_PER_TICK_CHANNEL + limits.VERDICT_MARGIN * 2 * 41 * 8  # doubles, 2 channels, 41 lags
    assert exact == pytest.approx(2 * limits.GIB / per_tick / 60e3, abs=0.005)
    assert round(exact) == about
    run = scenario.from_dict({"controller": {"rate_hz": 1000.0}})
    assert limits.logged_channels(run) == 9
    below, above = (run.with_values({"duration_s": 60 * (exact + d)}) for d in (-0.01, 0.01))
    assert limits.run_bytes(below) <= limits.DEFAULT.run_bytes < limits.run_bytes(above)
